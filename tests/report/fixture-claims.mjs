// The fixture's claims.json and aggregates.json, decided from its own episodes
// by the statistics experiments/claims/README.md states (seed units averaged
// within strata, seeds resampled whole; episodes resampled within strata below
// two seeds; percentile intervals; probability of improvement per stratum), and
// written with the fields of experiments/claims/src/output.cpp and aggregates.cpp.
// A test double of the data, not of the renderer: the renderer reads these as it
// reads the analysis stage's files.

const RESAMPLES = 400;
const CONFIDENCE = 0.95;
const STATS_SEED = 1;

// Episodes: {config, seed, population: 'random'|'scenario', stratum, values: {metric: number}}.
export function episodeTable(rateRows, frechetRows) {
  const episodes = [];
  for (const r of rateRows) {
    const population = r.human_mode === 5 ? 'scenario' : 'random';
    const stratum = r.scenario ?? `human mode ${r.human_mode}`;
    const counts = { success: Math.round(r.success * r.episodes), timeout: Math.round(r.timeout * r.episodes) };
    const kinds = r.collisions_by_kind;
    const outcomes = [...Array(counts.success).fill(['success']), ...Array(counts.timeout).fill(['timeout'])];
    for (const kind of ['wall', 'furniture', 'human']) outcomes.push(...Array(kinds[kind]).fill(['collision', kind]));
    for (const [outcome, kind] of outcomes) {
      episodes.push({
        config: r.config, seed: r.seed, population, stratum,
        values: {
          success: +(outcome === 'success'), collision: +(outcome === 'collision'), timeout: +(outcome === 'timeout'),
          collision_human: +(kind === 'human'), collision_wall: +(kind === 'wall'), collision_furniture: +(kind === 'furniture'),
        },
      });
    }
  }
  for (const r of frechetRows) {
    episodes.push({
      config: r.config, seed: r.seed, population: 'scenario', stratum: r.scenario,
      values: { t_star: r.t_star, f_t_star_m: r.f_t_star_m, frechet_m: r.frechet_m, discrete_frechet_m: r.discrete_frechet_m },
    });
  }
  return episodes;
}

// The seeded stream of one figure or test (FNV-1a of its name, splitmix-like steps).
function rng(name) {
  let h = 0x811c9dc5;
  for (const ch of `${STATS_SEED}/${name}`) h = Math.imul(h ^ ch.codePointAt(0), 0x01000193) >>> 0;
  return () => {
    h = (h + 0x9e3779b9) >>> 0;
    let z = Math.imul(h ^ (h >>> 16), 0x85ebca6b) >>> 0;
    z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
    return ((z ^ (z >>> 16)) >>> 0) / 4294967296;
  };
}

const mean = (v) => v.reduce((a, x) => a + x, 0) / v.length;
function iqm(v) {
  const s = [...v].sort((a, b) => a - b);
  const k = Math.floor(s.length / 4);
  return mean(s.slice(k, s.length - k));
}
function quantile(sorted, q) {
  const h = (sorted.length - 1) * q, lo = Math.floor(h), hi = Math.ceil(h);
  return sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
}
const AGG = { mean, iqm };

// One configuration's cells: seed -> stratum -> values of the metric in the population.
function cellsOf(episodes, config, metric, population, where) {
  const cells = new Map();
  let before = 0;
  for (const e of episodes) {
    if (e.config !== config || !(metric in e.values) || (population !== 'all' && e.population !== population)) continue;
    before++;
    if (where && !where(e)) continue;
    if (!cells.has(e.seed)) cells.set(e.seed, new Map());
    const byStratum = cells.get(e.seed);
    if (!byStratum.has(e.stratum)) byStratum.set(e.stratum, []);
    byStratum.get(e.stratum).push(e.values[metric]);
  }
  const kept = [...cells.values()].flatMap((m) => [...m.values()]).reduce((a, v) => a + v.length, 0);
  return { config, metric, cells, seeds: cells.size, episodes: kept, before };
}

// A draw of one configuration's units: seeds whole (seed units), or episodes within strata.
// `picked`: the seeds already drawn for this configuration, so two metrics of one run are paired.
function draw(c, byEpisode, next, picked = null) {
  const seeds = [...c.cells.keys()];
  if (!byEpisode) {
    const chosen = picked ?? seeds.map(() => seeds[Math.floor(next() * seeds.length)]);
    return chosen.filter((s) => c.cells.has(s)).map((s) => c.cells.get(s));
  }
  const out = new Map();
  for (const byStratum of c.cells.values()) {
    for (const [stratum, v] of byStratum) out.set(stratum, [...(out.get(stratum) ?? []), ...v]);
  }
  return [new Map([...out].map(([k, v]) => [k, v.map(() => v[Math.floor(next() * v.length)])]))];
}
const original = (c, byEpisode) => (byEpisode
  ? [new Map([...c.cells.values()].flatMap((m) => [...m]).reduce((acc, [k, v]) => acc.set(k, [...(acc.get(k) ?? []), ...v]), new Map()))]
  : [...c.cells.values()]);
// Units of a drawn set: (seed, stratum) means, or every episode.
function units(drawn, byEpisode) {
  return drawn.flatMap((m) => [...m.values()].flatMap((v) => (byEpisode ? v : [mean(v)])));
}
// Units per stratum, for the probability of improvement.
function unitsByStratum(drawn, byEpisode) {
  const out = new Map();
  for (const m of drawn) for (const [k, v] of m) out.set(k, [...(out.get(k) ?? []), ...(byEpisode ? v : [mean(v)])]);
  return out;
}

function improvement(a, b, above) {
  const sa = unitsByStratum(a.drawn, a.byEpisode), sb = unitsByStratum(b.drawn, b.byEpisode);
  let shared = [...sa.keys()].filter((k) => sb.has(k));
  const pools = shared.length ? shared.map((k) => [sa.get(k), sb.get(k)]) : [[[...sa.values()].flat(), [...sb.values()].flat()]];
  // Pairs counted through the sorted other side (episode units make thousands of them).
  const shares = pools.map(([x, y]) => {
    const ys = [...y].sort((p, q) => p - q);
    const below = (v) => { let lo = 0, hi = ys.length; while (lo < hi) { const m = (lo + hi) >> 1; if (ys[m] < v) lo = m + 1; else hi = m; } return lo; };
    const upTo = (v) => { let lo = 0, hi = ys.length; while (lo < hi) { const m = (lo + hi) >> 1; if (ys[m] <= v) lo = m + 1; else hi = m; } return lo; };
    let wins = 0;
    for (const u of x) {
      const less = below(u), ties = upTo(u) - less;
      wins += (above ? less : ys.length - less - ties) + 0.5 * ties;
    }
    return wins / (x.length * y.length);
  });
  return mean(shares);
}

const interval = (point, reps) => {
  const s = reps.filter(Number.isFinite).sort((a, b) => a - b);
  const tail = (1 - CONFIDENCE) / 2;
  return { point, ci: [quantile(s, tail), quantile(s, 1 - tail)] };
};
const fmt = (v) => v.toFixed(3);

// One test of a claim: {id, compare, metric, population, where, a: [configs], b: [configs], best, margin, threshold}.
function evaluateTest(episodes, id, index, t) {
  const whereFn = t.where ? (e) => e.values.t_star >= t.where : null;
  const side = (names, metric) => names.map((n) => cellsOf(episodes, n, metric, t.population, whereFn));
  const a = side(t.a, t.metric), b = side(t.b ?? [], t.bMetric ?? t.metric);
  const base = { compare: t.compare, aggregate: 'mean' };
  const missing = [...a, ...b].filter((c) => c.episodes === 0).map((c) => c.config);
  if (missing.length) {
    const reason = `no ${t.metric} episodes of ${missing.join(', ')} in the population`;
    return { ...base, verdict: 'not evaluated', summary: `not evaluated: ${reason}`, reason };
  }
  const fewest = Math.min(...[...a, ...b].map((c) => c.seeds));
  const byEpisode = fewest < 2;
  const rule = {
    best_of_set: { above: t.best === 'highest', boundary: 0 },
    greater: { above: true, boundary: 0 }, less: { above: false, boundary: 0 },
    not_worse: { above: t.better === 'higher', boundary: t.better === 'higher' ? -t.margin : t.margin },
    at_least: { above: true, boundary: t.threshold }, at_most: { above: false, boundary: t.threshold },
  }[t.compare];
  // a's extreme against b's: best_of_set takes the best of each side, the others the side's worst case.
  const aHigh = t.compare === 'best_of_set' ? rule.above : !rule.above;
  const bHigh = t.compare === 'best_of_set' ? rule.above : rule.above;
  const pick = (vals, high) => (high ? Math.max(...vals) : Math.min(...vals));
  const stat = (drawnA, drawnB) => {
    const va = drawnA.map((d) => mean(units(d, byEpisode)));
    const vb = drawnB.map((d) => mean(units(d, byEpisode)));
    const value = pick(va, aHigh) - (vb.length ? pick(vb, bHigh) : 0);
    const ia = va.indexOf(pick(va, aHigh)), ib = vb.length ? vb.indexOf(pick(vb, bHigh)) : -1;
    return { va, vb, value, ia, ib };
  };
  const point = stat(a.map((c) => original(c, byEpisode)), b.map((c) => original(c, byEpisode)));
  const pair = [point.ia, point.ib];
  const poiOf = (drawnA, drawnB) => (pair[1] < 0 ? null
    : improvement({ drawn: drawnA[pair[0]], byEpisode }, { drawn: drawnB[pair[1]], byEpisode }, rule.above));
  const next = rng(`claims-bootstrap/${id}/${index}`);
  const reps = { value: [], poi: [], a: a.map(() => []), b: b.map(() => []) };
  // A configuration on both sides shares its draw (a paired difference).
  for (let k = 0; k < RESAMPLES; k++) {
    const picks = new Map();
    const drawOf = (c) => {
      if (byEpisode) return draw(c, true, next);
      if (!picks.has(c.config)) {
        const seeds = [...c.cells.keys()];
        picks.set(c.config, seeds.map(() => seeds[Math.floor(next() * seeds.length)]));
      }
      return draw(c, false, next, picks.get(c.config));
    };
    const da = a.map(drawOf), db = b.map(drawOf);
    const s = stat(da, db);
    reps.value.push(s.value);
    reps.poi.push(poiOf(da, db));
    s.va.forEach((v, i) => reps.a[i].push(v));
    s.vb.forEach((v, i) => reps.b[i].push(v));
  }
  const value = interval(point.value, reps.value);
  const [lo, hi] = value.ci;
  const verdict = rule.above ? (lo > rule.boundary ? 'supported' : hi < rule.boundary ? 'contradicted' : 'inconclusive')
    : (hi < rule.boundary ? 'supported' : lo > rule.boundary ? 'contradicted' : 'inconclusive');
  const poiPoint = poiOf(a.map((c) => original(c, byEpisode)), b.map((c) => original(c, byEpisode)));
  const poi = poiPoint === null ? null : interval(poiPoint, reps.poi);
  const term = (cs, high) => (cs.length === 1 ? cs[0].config : `${high ? 'max' : 'min'}(${cs.map((c) => c.config).join(', ')})`);
  const statement = `mean ${t.metric}${t.where ? ` (t_star >= ${t.where})` : ''}: ${term(a, aHigh)}${b.length ? ` - ${term(b, bHigh)}` : ''}${t.bMetric ? ` (${t.bMetric})` : ''}`;
  const seeds = [...a, ...b].reduce((x, c) => x + c.seeds, 0);
  const nEpisodes = [...a, ...b].reduce((x, c) => x + c.episodes, 0);
  let summary = `${statement} = ${fmt(value.point)} [${fmt(lo)}, ${fmt(hi)}], claimed ${rule.above ? '> ' : '< '}${fmt(rule.boundary)}`;
  if (poi) summary += `; P(improvement) ${fmt(poi.point)}`;
  summary += `; ${seeds} training runs (fewest seeds of a configuration: ${fewest}), ${nEpisodes} episodes`;
  if (byEpisode) summary += ' (one seed: interval over episodes)';
  else if (fewest < 10) summary += ` (${fewest} seeds: the interval is narrower than its confidence says)`;
  const figure = (c, i, side) => ({
    operand: c.config, metric: c.metric, seeds: c.seeds, episodes: c.episodes, episodes_before_where: c.before,
    mean: interval(point[side][i], reps[side === 'va' ? 'a' : 'b'][i]),
    iqm: figureIqm(c, byEpisode, `${id}/${index}/${c.config}`),
    t_star: c.metric === 'f_t_star_m' ? figureTStar(episodes, c, t, whereFn, byEpisode) : null,
  });
  return {
    ...base, verdict, summary, statement, value, boundary: rule.boundary, claimed_side: rule.above ? 'above' : 'below',
    unit: byEpisode ? 'episode' : 'seed', seeds, episodes: nEpisodes, fewest_seeds: fewest, probability_of_improvement: poi,
    figures: [...a.map((c, i) => figure(c, i, 'va')), ...b.map((c, i) => figure(c, i, 'vb'))],
  };
}

function figureIqm(c, byEpisode, name) {
  const next = rng(`claims-iqm/${name}`);
  const reps = [];
  for (let k = 0; k < RESAMPLES; k++) reps.push(iqm(units(draw(c, byEpisode, next), byEpisode)));
  return interval(iqm(units(original(c, byEpisode), byEpisode)), reps);
}

function figureTStar(episodes, c, t, whereFn, byEpisode) {
  const s = cellsOf(episodes, c.config, 't_star', t.population, whereFn);
  const next = rng(`claims-tstar/${c.config}`);
  const reps = [];
  for (let k = 0; k < RESAMPLES; k++) reps.push(mean(units(draw(s, byEpisode, next), byEpisode)));
  return interval(mean(units(original(s, byEpisode), byEpisode)), reps);
}

const DVAE = ['VAE-HA', 'VAE-HU', 'VAE-NG'];
const PAPER = ['VAE-HA', 'VAE-HU', 'VAE-ND', 'LSTM-HP', 'VAE-FOV-120', 'VAE-NG'];
const others = (set) => PAPER.filter((c) => !set.includes(c));
// Claims shaped after experiments/claims/paper.toml, and one whose configuration the run lacks.
const CLAIMS = [
  { id: 'best_success', claim: 'The highest success rate belongs to a demonstration-aware VAE controller (VAE-HA, -HU or -NG)', paper: 'the demonstration-aware VAE architectures (VAE-HA, -HU, -NG) are most capable of avoiding collisions',
    tests: [{ compare: 'best_of_set', metric: 'success', population: 'random', a: DVAE, b: others(DVAE), best: 'highest' }] },
  { id: 'nd_less_success', claim: 'VAE-ND succeeds less often than the demonstration-based VAE controllers', paper: 'both the VAE-ND without demonstration access and the LSTM-HP controller perform worse',
    tests: [{ compare: 'less', metric: 'success', population: 'random', a: ['VAE-ND'], b: DVAE }] },
  { id: 'ha_smallest_f', claim: 'VAE-HA has the smallest deviation-aware Fréchet distance f(t*) (episodes with t* >= 0.5)', paper: 'over all four navigation scenarios, VAE-HA exhibits the smallest deviation-aware Fréchet distance',
    tests: [{ compare: 'best_of_set', metric: 'f_t_star_m', population: 'scenario', where: 0.5, a: ['VAE-HA'], b: others(['VAE-HA']), best: 'lowest' }] },
  { id: 'lstm_largest_f', claim: 'LSTM-HP reflects the preference worst: the largest f(t*) (episodes with t* >= 0.5)', paper: 'Fig. 7: best and worst preference reflection are VAE-HA and LSTM-HP',
    tests: [{ compare: 'best_of_set', metric: 'f_t_star_m', population: 'scenario', where: 0.5, a: ['LSTM-HP'], b: others(['LSTM-HP']), best: 'highest' }] },
  { id: 'ng_not_worse', claim: "Removing d_G (VAE-NG) does not deteriorate the performance: its success is not below VAE-HA's by more than 0.05", paper: 'removing the goal distance (VAE-NG) interestingly does not deteriorate the performance',
    tests: [{ compare: 'not_worse', metric: 'success', population: 'random', a: ['VAE-NG'], b: ['VAE-HA'], better: 'higher', margin: 0.05 }] },
  { id: 'hu_like_ha', claim: "VAE-HU collides no more often than VAE-HA", paper: 'only little difference between VAE-HA and VAE-HU',
    tests: [{ compare: 'not_worse', metric: 'collision', population: 'random', a: ['VAE-HU'], b: ['VAE-HA'], better: 'lower', margin: 0 }] },
  { id: 'collisions_over_timeouts', claim: 'Collisions are more frequent than timeouts (VAE-HA)', paper: 'generally, we observe more collision than timeout events',
    tests: [{ compare: 'greater', metric: 'collision', bMetric: 'timeout', population: 'all', a: ['VAE-HA'], b: ['VAE-HA'] }] },
  { id: 'gives_way', claim: 'With the human walking towards it, the robot mostly gives way: under half of the episodes collide with the human, over half reach the goal', paper: 'in most cases, the robot intuitively gives way to the approaching human',
    tests: [{ compare: 'at_most', metric: 'collision_human', population: 'scenario', a: ['VAE-HA/opposite_human'], threshold: 0.5 },
      { compare: 'at_least', metric: 'success', population: 'scenario', a: ['VAE-HA/opposite_human'], threshold: 0.5 }] },
  { id: 'xl_best', claim: 'VAE-XL succeeds more often than VAE-HA', paper: 'a configuration this run did not train',
    tests: [{ compare: 'greater', metric: 'success', population: 'random', a: ['VAE-XL'], b: ['VAE-HA'] }] },
];

function claimVerdict(verdicts) {
  if (verdicts.includes('contradicted')) return 'contradicted';
  if (verdicts.includes('not evaluated')) return 'not evaluated';
  return verdicts.every((v) => v === 'supported') ? 'supported' : 'inconclusive';
}

export function claimsResults(episodes) {
  const claims = CLAIMS.map((c) => {
    const tests = c.tests.map((t, i) => evaluateTest(episodes, c.id, i, t));
    const verdict = claimVerdict(tests.map((t) => t.verdict));
    return {
      id: c.id, claim: c.claim, paper: c.paper, verdict, ours: tests.map((t) => t.summary).join(' | '),
      holds: verdict === 'supported' ? true : verdict === 'contradicted' ? false : null, tests,
    };
  });
  return {
    statistics: { claims_file: 'claims/fixture.toml', resamples: RESAMPLES, confidence: CONFIDENCE, seed: STATS_SEED,
      method: 'stratified bootstrap over training seeds (episodes with one seed), percentile interval' },
    claims,
  };
}

const AGGREGATE_METRICS = ['success', 'collision', 'timeout', 'collision_human', 't_star', 'f_t_star_m'];

export function aggregates(episodes) {
  const configs = [...new Set(episodes.map((e) => e.config))];
  const rows = [];
  for (const config of configs) {
    for (const population of ['random', 'scenario']) {
      for (const metric of AGGREGATE_METRICS) {
        const c = cellsOf(episodes, config, metric, population, null);
        if (c.episodes === 0) continue;
        const byEpisode = c.seeds < 2;
        const key = `${config}/${population}/${metric}`;
        const next = rng(`claims-aggregate/${key}`);
        const reps = [];
        for (let k = 0; k < RESAMPLES; k++) reps.push(mean(units(draw(c, byEpisode, next), byEpisode)));
        const t = { population };
        rows.push({
          config, population, metric, unit: byEpisode ? 'episode' : 'seed', seeds: c.seeds, episodes: c.episodes,
          mean: interval(mean(units(original(c, byEpisode), byEpisode)), reps),
          iqm: figureIqm(c, byEpisode, key),
          t_star: metric === 'f_t_star_m' ? figureTStar(episodes, c, t, null, byEpisode) : null,
        });
      }
    }
  }
  return { statistics: { resamples: RESAMPLES, confidence: CONFIDENCE, seed: STATS_SEED }, rows };
}
