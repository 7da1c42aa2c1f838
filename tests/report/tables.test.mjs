// Unit tests of the report's arithmetic and drawing helpers against known values.
// node --test tests/report/tables.test.mjs
import { test } from 'node:test';
import assert from 'node:assert/strict';
import {
  behaviourOf, orderConfigs, quantile, rateSummary, toCsv, wilson,
} from '../../experiments/report/lib/tables.mjs';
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
