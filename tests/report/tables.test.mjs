// Unit tests of the report's arithmetic and drawing helpers against known values.
// node --test tests/report/tables.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  aggregateRows, behaviourOf, claimRows, frechetSeeds, learningPlateaus, learningSummary, orderConfigs, quantile, rateSeeds,
  rateSummary, toCsv, wilson,
} from '../../experiments/report/lib/tables.mjs';
import { claimVerdictOf, verdictOf } from '../../experiments/report/lib/input.mjs';
import { rowBounds, trajectoryCell } from '../../experiments/report/lib/trajectories.mjs';
import { configColourMap } from '../../experiments/report/lib/colours.mjs';

const close = (a, b, tol, what) => assert.ok(Math.abs(a - b) <= tol, `${what}: ${a} vs ${b}`);

test('Wilson 95 % interval matches published values', () => {
  // Newcombe (1998), Table I: 8/10 -> 0.4902-0.9433; 0/10 -> 0-0.2775; 10/10 -> 0.7225-1.
  const [lo, hi] = wilson(8, 10);
  close(lo, 0.4902, 1e-4, '8/10 lower'); close(hi, 0.9433, 1e-4, '8/10 upper');
  const [lo0, hi0] = wilson(0, 10);
  assert.equal(lo0, 0); close(hi0, 0.2775, 1e-4, '0/10 upper');
  const [lo1, hi1] = wilson(10, 10);
  close(lo1, 0.7225, 1e-4, '10/10 lower'); assert.equal(hi1, 1);
  // Newcombe's 81/263 example: 0.2553-0.3662.
  const [a, b] = wilson(81, 263);
  close(a, 0.2553, 1e-4, '81/263 lower'); close(b, 0.3662, 1e-4, '81/263 upper');
});

test('quantiles interpolate linearly (type 7)', () => {
  const s = [1, 2, 3, 4];
  assert.equal(quantile(s, 0.5), 2.5);
  assert.equal(quantile(s, 0.25), 1.75);
  assert.equal(quantile(s, 1), 4);
  assert.equal(quantile([], 0.5), null);
});

test('behaviour groups and configuration order follow the paper', () => {
  assert.deepEqual([1, 2, 3, 4, 5, 'random', 'demo'].map(behaviourOf), ['random', 'random', 'random', 'random', 'demo', 'random', 'demo']);
  assert.deepEqual(orderConfigs(['X-2', 'VAE-NG', 'A-1', 'VAE-HA', 'LSTM-HP', 'VAE-HA']), ['VAE-HA', 'LSTM-HP', 'VAE-NG', 'A-1', 'X-2']);
});

test('pooling recovers counts and recomputes the interval on the pool', () => {
  const row = (mode, s, c, t, n) => ({
    config: 'VAE-HA', human_mode: mode, scene: 's', scenario: null, episodes: n,
    success: s / n, collision: c / n, timeout: t / n, collisions_by_kind: { wall: c, furniture: 0, human: 0 },
  });
  const out = rateSummary([row(1, 40, 8, 2, 50), row(5, 45, 3, 2, 50)]);
  assert.deepEqual(out.map((r) => r.behaviour), ['all', 'random', 'demo']);
  const all = out[0];
  assert.equal(all.episodes, 100);
  assert.equal(all.success_count, 85);
  assert.equal(all.collisions_wall, 11);
  assert.deepEqual([all.success_ci_lo, all.success_ci_hi], wilson(85, 100));
  assert.equal(out[2].success, 0.9);
});

test('CSV quotes what needs quoting and leaves null empty', () => {
  const csv = toCsv([{ a: 'x,y', b: 'say "hi"', c: null, d: 0.1 }]);
  assert.equal(csv, 'a,b,c,d\r\n"x,y","say ""hi""",,0.1\r\n');
});

test('trajectory cells keep an equal aspect and shade only in-view runs', () => {
  const scene = {
    name: 'box', walls: [[[0, 0], [4, 0], [4, 2], [0, 2], [0, 0]]],
    furniture: [{ name: 'table & chair', polygon: [[1, 0.5], [2, 0.5], [2, 1], [1, 1]] }], rooms: [],
  };
  const entry = {
    scenario: 's', title: 't', config: 'VAE-HA', scene, demonstration: [[0.5, 1.5], [3.5, 1.5]], human_demo: [[3, 0.5]],
    episodes: [{
      robot: [[0.5, 1.5], [1, 1.5], [1.5, 1.5], [2, 1.5], [2.5, 1.5]], human: [[3, 0.5]],
      human_in_view: [false, true, true, false, false], start: [0.5, 1.5], goal: [3.5, 1.5], outcome: 'collision',
    }],
  };
  const svg = trajectoryCell(entry, { id: 'c', pxPerM: 50, padM: 0.1, bounds: rowBounds([entry]) });
  const w = Number(/ width="([\d.]+)"/.exec(svg)[1]);
  const h = Number(/ height="([\d.]+)"/.exec(svg)[1]);
  close(w / h, 4.2 / 2.2, 1e-3, 'aspect');
  assert.equal((svg.match(/class="in-view"/g) ?? []).length, 1, 'one in-view run');
  assert.equal((svg.match(/class="end-collision"/g) ?? []).length, 1);
  assert.ok(svg.includes('table &amp; chair'), 'names are escaped');
  assert.ok(svg.includes('class="human human-static"'));
});

test('every configuration gets its own colour, also beyond the palette', () => {
  const names = Array.from({ length: 60 }, (_, k) => `C-${k}`);
  const map = configColourMap(names);
  assert.equal(map.size, 60);
  assert.equal(new Set(map.values()).size, 60, 'colours repeat');
  for (const c of map.values()) assert.match(c, /^#[0-9a-f]{6}$/);
  // A repeated name keeps its first colour; the order of first appearance decides.
  const again = configColourMap(['VAE-HA', 'VAE-HU', 'VAE-HA']);
  assert.equal(again.size, 2);
  assert.equal(again.get('VAE-HA'), map.get('C-0'));
});

test('verdicts from an interval and a boundary, strictly on a side (experiments/claims/README.md)', () => {
  assert.equal(verdictOf(0.01, 0.2, 0, 'above'), 'supported');
  assert.equal(verdictOf(-0.2, -0.01, 0, 'above'), 'contradicted');
  assert.equal(verdictOf(0, 0.2, 0, 'above'), 'inconclusive'); // touching the boundary
  assert.equal(verdictOf(-0.2, -0.01, 0, 'below'), 'supported');
  assert.equal(verdictOf(0.01, 0.2, 0, 'below'), 'contradicted');
  assert.equal(verdictOf(-0.1, 0.1, 0, 'below'), 'inconclusive');
  assert.equal(verdictOf(-0.04, 0.01, -0.05, 'above'), 'supported'); // "not worse by more than 0.05"
  assert.equal(claimVerdictOf(['supported', 'supported']), 'supported');
  assert.equal(claimVerdictOf(['supported', 'inconclusive']), 'inconclusive');
  assert.equal(claimVerdictOf(['not evaluated', 'supported']), 'not evaluated');
  assert.equal(claimVerdictOf(['not evaluated', 'contradicted']), 'contradicted');
});

const seedRow = (config, seed, mode, success, n = 10) => ({
  config, seed, human_mode: mode, scene: 's', scenario: null, episodes: n, success, collision: 1 - success, timeout: 0,
  collisions_by_kind: { wall: Math.round((1 - success) * n), furniture: 0, human: 0 },
});

test('per-seed rates pool each seed\'s rows by behaviour group; none without seeds', () => {
  const rows = [seedRow('VAE-HA', 1, 1, 0.5), seedRow('VAE-HA', 1, 2, 0.7), seedRow('VAE-HA', 2, 1, 0.9), seedRow('VAE-HA', 2, 5, 0.1)];
  const s = rateSeeds(rows);
  const get = (behaviour, seed) => s.find((r) => r.behaviour === behaviour && r.seed === seed);
  close(get('all', 1).success, 0.6, 1e-12, 'seed 1, all');
  close(get('random', 2).success, 0.9, 1e-12, 'seed 2, random');
  close(get('all', 2).success, 0.5, 1e-12, 'seed 2, all');
  assert.equal(get('demo', 1), undefined);
  assert.equal(s.length, 5);
  assert.deepEqual(rateSeeds(rows.map(({ seed, ...r }) => r)), []);
});

test('per-seed Fréchet figures: mean per scenario, over all scenarios the mean of those', () => {
  const f = (scenario, seed, v) => ({ scenario, config: 'VAE-HA', seed, episode: 0, t_star: v });
  const rows = [f('a', 1, 0.2), f('a', 1, 0.4), f('b', 1, 0.9), f('a', 2, 0.5)];
  const s = frechetSeeds(rows, 't_star');
  close(s.find((r) => r.scenario === 'a' && r.seed === 1).value, 0.3, 1e-12, 'a, seed 1');
  close(s.find((r) => r.scenario === null && r.seed === 1).value, 0.6, 1e-12, 'all, seed 1 (not the episode mean 0.5)');
  assert.equal(s.filter((r) => r.seed === 2).length, 2);
});

test('claims table: one row per test, not-evaluated tests without figures; aggregates keep t* beside f(t*)', () => {
  const iv = (point, lo, hi) => ({ point, ci: [lo, hi] });
  const claims = { claims: [{ id: 'x', claim: 'c', paper: 'p', verdict: 'inconclusive', tests: [
    { compare: 'less', aggregate: 'mean', verdict: 'supported', summary: 's', statement: 'st', value: iv(-0.1, -0.2, -0.05), boundary: 0,
      claimed_side: 'below', unit: 'episode', seeds: 2, episodes: 40, fewest_seeds: 1, probability_of_improvement: iv(0.7, 0.6, 0.8), figures: [] },
    { compare: 'at_least', aggregate: 'mean', verdict: 'not evaluated', summary: 'not evaluated: r', reason: 'r' }] }] };
  const rows = claimRows(claims);
  assert.equal(rows.length, 2);
  assert.deepEqual([rows[0].value_ci_lo, rows[0].probability_of_improvement_ci_hi, rows[0].unit], [-0.2, 0.8, 'episode']);
  assert.deepEqual([rows[1].verdict, rows[1].value, rows[1].reason], ['not evaluated', null, 'r']);
  const agg = aggregateRows({ rows: [
    { config: 'VAE-ND', population: 'scenario', metric: 'f_t_star_m', unit: 'seed', seeds: 3, episodes: 9, mean: iv(0.3, 0.2, 0.4), iqm: iv(0.3, 0.2, 0.4), t_star: iv(0.8, 0.7, 0.9) },
    { config: 'VAE-HA', population: 'scenario', metric: 'success', unit: 'seed', seeds: 3, episodes: 9, mean: iv(0.9, 0.8, 1), iqm: iv(0.9, 0.8, 1), t_star: null },
  ] });
  assert.deepEqual(agg.map((r) => r.metric), ['success', 'f_t_star_m']);
  assert.deepEqual([agg[1].t_star, agg[1].t_star_ci_lo], [0.8, 0.7]);
});

test('a learning curve has flattened when the last 20 % of training adds less than 0.03 success', () => {
  const row = (config, seed, step, success) => ({
    config, seed, step, split: 'random', episodes: 10, success, collision: 1 - success, timeout: 0, mean_speed_mps: 0.3, mean_return: 0,
  });
  // Validations every 6000 steps to 60,000 (the nearest to 48,000 starts the last 20 %); two seeds.
  const steps = [6000, 12000, 18000, 24000, 30000, 36000, 42000, 48000, 54000, 60000];
  const rising = steps.flatMap((s, k) => [row('VAE-HA', 0, s + 7, 0.05 * k), row('VAE-HA', 1, s + 13, 0.05 * k + 0.1)]);
  const flat = steps.flatMap((s, k) => [row('VAE-ND', 0, s, k >= 7 ? 0.4 + 0.01 * (k - 7) : 0.05 * k)]);
  const plateaus = learningPlateaus(learningSummary([...rising, ...flat]));
  assert.equal(plateaus.length, 2);
  const ha = plateaus.find((p) => p.config === 'VAE-HA');
  assert.equal(ha.from_step, 48010);   // the mean of the two seeds' steps
  assert.equal(ha.last_step, 60010);
  close(ha.gain, 0.1, 1e-9, 'VAE-HA gain from 0.4 to 0.5');
  assert.equal(ha.flattened, false);
  const nd = plateaus.find((p) => p.config === 'VAE-ND');
  close(nd.gain, 0.02, 1e-9, 'VAE-ND gain from 0.40 to 0.42');
  assert.equal(nd.flattened, true);
  // Four validations (quick.toml): the last quarter; a single validation has no plateau.
  const quick = [5000, 10000, 15000, 20000].map((s, k) => row('VAE-HU', 0, s, [0.1, 0.4, 0.69, 0.75][k]));
  const [q] = learningPlateaus(learningSummary([...quick, row('LSTM-HP', 0, 20000, 0.3)]));
  assert.equal(q.from_step, 15000);
  close(q.gain, 0.06, 1e-9, 'quick gain');
  assert.equal(q.flattened, false);
});
