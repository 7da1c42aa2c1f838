// Aggregates the analysis rows into the report's tables. Pure functions of the
// input: the order of rows is fixed by sorting, never by object iteration of
// data-dependent keys, so the same input gives byte-identical tables.

// The paper's configurations in the paper's order; others follow by name.
export const PAPER_CONFIGS = ['VAE-HA', 'VAE-HU', 'VAE-ND', 'LSTM-HP', 'VAE-FOV-120', 'VAE-NG'];

export function orderConfigs(names) {
  const unique = [...new Set(names)];
  const known = PAPER_CONFIGS.filter((c) => unique.includes(c));
  const other = unique.filter((c) => !PAPER_CONFIGS.includes(c)).sort();
  return [...known, ...other];
}

// Scenarios keep the order in which the analysis lists them (first appearance).
export function orderOf(values) {
  return [...new Set(values)];
}

// Fig. 6 groups human modes 1-4 as "random behaviour" and mode 5 as "demo behaviour".
export function behaviourOf(mode) {
  if (mode === 'random' || (Number.isInteger(mode) && mode >= 1 && mode <= 4)) return 'random';
  return 'demo';
}

export const BEHAVIOUR_GROUPS = [
  { key: 'all', label: 'All human modes' },
  { key: 'random', label: 'Random behaviour (modes 1-4)' },
  { key: 'demo', label: 'Demo behaviour (mode 5)' },
];

// Wilson score interval, 95 % (z = 1.959964), for k successes of n.
export function wilson(k, n, z = 1.959963984540054) {
  if (n === 0) return [0, 1];
  const p = k / n;
  const z2 = z * z;
  const denom = 1 + z2 / n;
  const centre = (p + z2 / (2 * n)) / denom;
  const half = (z * Math.sqrt(p * (1 - p) / n + z2 / (4 * n * n))) / denom;
  // At k = 0 and k = n the bounds are exactly 0 and 1; the formula leaves round-off there.
  return [k === 0 ? 0 : Math.max(0, centre - half), k === n ? 1 : Math.min(1, centre + half)];
}

// Pools rate rows by configuration and behaviour group; counts are recovered
// from rate x episodes (rounded), and the interval recomputed on the pool.
export function rateSummary(rates) {
  const configs = orderConfigs(rates.map((r) => r.config));
  const out = [];
  for (const config of configs) {
    for (const group of BEHAVIOUR_GROUPS) {
      const rows = rates.filter((r) => r.config === config && (group.key === 'all' || behaviourOf(r.human_mode) === group.key));
      if (rows.length === 0) continue;
      const n = rows.reduce((a, r) => a + r.episodes, 0);
      const count = (f) => rows.reduce((a, r) => a + Math.round(r[f] * r.episodes), 0);
      const kinds = {};
      for (const r of rows) {
        for (const kind of Object.keys(r.collisions_by_kind).sort()) kinds[kind] = (kinds[kind] ?? 0) + r.collisions_by_kind[kind];
      }
      const row = { config, behaviour: group.key, behaviour_label: group.label, rows: rows.length, episodes: n };
      for (const f of ['success', 'collision', 'timeout']) {
        const k = count(f);
        const [lo, hi] = wilson(k, n);
        row[`${f}_count`] = k;
        row[f] = k / n;
        row[`${f}_ci_lo`] = lo;
        row[`${f}_ci_hi`] = hi;
      }
      row.collisions_wall = kinds.wall ?? 0;
      row.collisions_furniture = kinds.furniture ?? 0;
      row.collisions_human = kinds.human ?? 0;
      row.collisions_other = Object.keys(kinds).filter((x) => !['wall', 'furniture', 'human'].includes(x))
        .reduce((a, x) => a + kinds[x], 0);
      out.push(row);
    }
  }
  return out;
}

export function rateRowsFlat(rates) {
  return rates.map((r) => ({
    config: r.config, ...(r.seed === undefined ? {} : { seed: r.seed }), human_mode: r.human_mode, behaviour: behaviourOf(r.human_mode), scene: r.scene,
    scenario: r.scenario, episodes: r.episodes,
    success: r.success, success_ci_lo: r.success_ci[0], success_ci_hi: r.success_ci[1],
    collision: r.collision, collision_ci_lo: r.collision_ci[0], collision_ci_hi: r.collision_ci[1],
    timeout: r.timeout, timeout_ci_lo: r.timeout_ci[0], timeout_ci_hi: r.timeout_ci[1],
    collisions_wall: r.collisions_by_kind.wall, collisions_furniture: r.collisions_by_kind.furniture,
    collisions_human: r.collisions_by_kind.human,
  }));
}

// Linear-interpolation quantile of sorted values (type 7, as R and numpy default).
export function quantile(sorted, q) {
  if (sorted.length === 0) return null;
  const h = (sorted.length - 1) * q;
  const lo = Math.floor(h);
  const hi = Math.ceil(h);
  return sorted[lo] + (h - lo) * (sorted[hi] - sorted[lo]);
}

function describe(values) {
  const s = [...values].sort((a, b) => a - b);
  const mean = s.reduce((a, v) => a + v, 0) / (s.length || 1);
  return { median: quantile(s, 0.5), q1: quantile(s, 0.25), q3: quantile(s, 0.75), mean: s.length ? mean : null };
}

export function frechetSummary(rows) {
  const scenarios = orderOf(rows.map((r) => r.scenario));
  const configs = orderConfigs(rows.map((r) => r.config));
  const out = [];
  const add = (scenario, config, sel) => {
    if (sel.length === 0) return;
    const t = describe(sel.map((r) => r.t_star));
    const f = describe(sel.map((r) => r.f_t_star_m));
    const full = describe(sel.map((r) => r.frechet_m));
    const disc = describe(sel.map((r) => r.discrete_frechet_m));
    out.push({
      scenario, config, episodes: sel.length,
      reversed: sel.filter((r) => r.direction === 'reversed').length,
      t_star_median: t.median, t_star_q1: t.q1, t_star_q3: t.q3,
      f_t_star_median_m: f.median, f_t_star_q1_m: f.q1, f_t_star_q3_m: f.q3, f_t_star_mean_m: f.mean,
      frechet_median_m: full.median, discrete_frechet_median_m: disc.median,
    });
  };
  for (const scenario of scenarios) {
    for (const config of configs) add(scenario, config, rows.filter((r) => r.scenario === scenario && r.config === config));
  }
  for (const config of configs) add('(all scenarios)', config, rows.filter((r) => r.config === config));
  return out;
}

// Pools social rows per configuration, each row weighted by its episode count
// (rows carry means only, so a pooled mean of a nullable metric is weighted by
// the episodes of the rows that have it: approximate where rows differ in success).
export const SOCIAL_METRICS = [
  'path_length_m', 'time_to_goal_s', 'min_human_distance_m', 'intimate_share', 'personal_share',
  'path_irregularity', 'mean_jerk',
];

export function socialSummary(rows) {
  const configs = orderConfigs(rows.map((r) => r.config));
  return configs.map((config) => {
    const sel = rows.filter((r) => r.config === config);
    const row = { config, rows: sel.length, episodes: sel.reduce((a, r) => a + r.episodes, 0) };
    for (const m of SOCIAL_METRICS) {
      const have = sel.filter((r) => r[m] !== null);
      const w = have.reduce((a, r) => a + r.episodes, 0);
      row[m] = w > 0 ? have.reduce((a, r) => a + r[m] * r.episodes, 0) / w : null;
    }
    return row;
  });
}

export function socialRowsFlat(rows) {
  return rows.map((r) => {
    const o = { config: r.config, scenario: r.scenario, human_mode: r.human_mode, episodes: r.episodes };
    for (const m of SOCIAL_METRICS) o[m] = r[m];
    return o;
  });
}

// Per training seed, the pooled success and timeout rates of each configuration
// and behaviour group (Fig. 6's dots); empty when the rows carry no seed.
export function rateSeeds(rates) {
  const out = [];
  if (!rates.some((r) => r.seed !== undefined)) return out;
  const seeds = [...new Set(rates.map((r) => r.seed))].sort((a, b) => a - b);
  for (const config of orderConfigs(rates.map((r) => r.config))) {
    for (const group of BEHAVIOUR_GROUPS) {
      for (const seed of seeds) {
        const rows = rates.filter((r) => r.config === config && r.seed === seed
          && (group.key === 'all' || behaviourOf(r.human_mode) === group.key));
        const n = rows.reduce((a, r) => a + r.episodes, 0);
        if (n === 0) continue;
        const rate = (f) => rows.reduce((a, r) => a + Math.round(r[f] * r.episodes), 0) / n;
        out.push({ config, behaviour: group.key, seed, episodes: n, success: rate('success'), collision: rate('collision'), timeout: rate('timeout') });
      }
    }
  }
  return out;
}

// Per training seed, the mean of a Fréchet field over its episodes of each
// (scenario, configuration), and over all scenarios as the mean of those
// (Fig. 7's seed dots; the claims module's unit: episodes averaged within a seed first).
export function frechetSeeds(rows, field) {
  if (!rows.some((r) => r.seed !== undefined)) return [];
  const mean = (v) => v.reduce((a, x) => a + x, 0) / v.length;
  const out = [];
  const seeds = [...new Set(rows.map((r) => r.seed))].sort((a, b) => a - b);
  for (const config of orderConfigs(rows.map((r) => r.config))) {
    for (const seed of seeds) {
      const own = [];
      for (const scenario of orderOf(rows.map((r) => r.scenario))) {
        const sel = rows.filter((r) => r.config === config && r.seed === seed && r.scenario === scenario);
        if (sel.length === 0) continue;
        own.push({ scenario, config, seed, episodes: sel.length, value: mean(sel.map((r) => r[field])) });
      }
      out.push(...own);
      if (own.length) out.push({ scenario: null, config, seed, episodes: own.reduce((a, r) => a + r.episodes, 0), value: mean(own.map((r) => r.value)) });
    }
  }
  return out;
}

// tables/claims: one row per test of a claim (a claim is the conjunction of its tests).
export function claimRows(claims) {
  const rows = [];
  for (const c of claims.claims) {
    c.tests.forEach((t, k) => {
      const poi = t.probability_of_improvement ?? null;
      rows.push({
        id: c.id, claim: c.claim, paper: c.paper, claim_verdict: c.verdict, test: k + 1, compare: t.compare,
        aggregate: t.aggregate, verdict: t.verdict, statement: t.statement ?? null,
        value: t.value?.point ?? null, value_ci_lo: t.value?.ci[0] ?? null, value_ci_hi: t.value?.ci[1] ?? null,
        boundary: t.boundary ?? null, claimed_side: t.claimed_side ?? null,
        probability_of_improvement: poi?.point ?? null, probability_of_improvement_ci_lo: poi?.ci[0] ?? null,
        probability_of_improvement_ci_hi: poi?.ci[1] ?? null,
        unit: t.unit ?? null, seeds: t.seeds ?? null, episodes: t.episodes ?? null, fewest_seeds: t.fewest_seeds ?? null,
        reason: t.reason ?? null, summary: t.summary,
      });
    });
  }
  return rows;
}

// The aggregate table's metrics in the page's order; the rest follow by name.
export const AGGREGATE_METRICS = ['success', 'collision', 'timeout', 'collision_human', 'collision_wall', 'collision_furniture',
  't_star', 'f_t_star_m', 'frechet_m', 'discrete_frechet_m'];

// tables/aggregates: aggregates.json's rows flat, in the page's order.
export function aggregateRows(doc) {
  if (doc === null) return [];
  const configs = orderConfigs(doc.rows.map((r) => r.config));
  const metrics = [...AGGREGATE_METRICS, ...[...new Set(doc.rows.map((r) => r.metric))].filter((m) => !AGGREGATE_METRICS.includes(m)).sort()];
  const rank = (r) => [metrics.indexOf(r.metric), r.population === 'random' ? 0 : 1, configs.indexOf(r.config)];
  const sorted = [...doc.rows].sort((a, b) => {
    const x = rank(a), y = rank(b);
    return x[0] - y[0] || x[1] - y[1] || x[2] - y[2];
  });
  return sorted.map((r) => ({
    metric: r.metric, population: r.population, config: r.config, unit: r.unit, seeds: r.seeds, episodes: r.episodes,
    mean: r.mean.point, mean_ci_lo: r.mean.ci[0], mean_ci_hi: r.mean.ci[1],
    iqm: r.iqm.point, iqm_ci_lo: r.iqm.ci[0], iqm_ci_hi: r.iqm.ci[1],
    t_star: r.t_star?.point ?? null, t_star_ci_lo: r.t_star?.ci[0] ?? null, t_star_ci_hi: r.t_star?.ci[1] ?? null,
  }));
}

// RFC 4180 CSV; numbers in JavaScript's shortest round-trip form, null as empty.
export function toCsv(rows, columns = rows.length ? Object.keys(rows[0]) : []) {
  const cell = (v) => {
    if (v === null || v === undefined) return '';
    const s = String(v);
    return /[",\r\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s;
  };
  return [columns.join(','), ...rows.map((r) => columns.map((c) => cell(r[c])).join(','))].join('\r\n') + '\r\n';
}

// Learning curves per (config, split): the k-th validation of every training
// seed pooled into one point (the seeds validate after the training episode
// that passes each multiple of train.eval_every, so their steps differ by less
// than an episode; `step` is their mean). Success: mean over the seeds and
// the band from the lowest to the highest seed. Sorted by config (page
// order), split, step.
export function learningSummary(rows) {
  const series = new Map();
  for (const r of rows) {
    const key = JSON.stringify([r.config, r.split, r.seed]);
    if (!series.has(key)) series.set(key, []);
    series.get(key).push(r);
  }
  const points = new Map();
  for (const list of series.values()) {
    list.sort((a, b) => a.step - b.step);
    list.forEach((r, k) => {
      const key = JSON.stringify([r.config, r.split, k]);
      if (!points.has(key)) points.set(key, { config: r.config, split: r.split, index: k, rows: [] });
      points.get(key).rows.push(r);
    });
  }
  // Fixed decimals: the tables are compared byte for byte.
  const mean = (xs) => Math.round(1e4 * (xs.reduce((a, x) => a + x, 0) / xs.length)) / 1e4;
  const order = orderConfigs(rows.map((r) => r.config));
  const splitOrder = ['random', 'scenario'];
  return [...points.values()].map((p) => {
    const success = p.rows.map((r) => r.success);
    return {
      config: p.config, split: p.split, validation: p.index + 1, seeds: p.rows.length,
      step: Math.round(mean(p.rows.map((r) => r.step))),
      episodes: p.rows.reduce((a, r) => a + r.episodes, 0),
      success_mean: mean(success), success_min: Math.min(...success), success_max: Math.max(...success),
      collision_mean: mean(p.rows.map((r) => r.collision)), timeout_mean: mean(p.rows.map((r) => r.timeout)),
      mean_speed_mps: mean(p.rows.map((r) => r.mean_speed_mps)),
    };
  }).sort((a, b) => order.indexOf(a.config) - order.indexOf(b.config)
    || splitOrder.indexOf(a.split) - splitOrder.indexOf(b.split) || a.validation - b.validation);
}

// Has a learning curve flattened? Issue 14's criterion: the last 20 % of
// training adds less than PLATEAU_GAIN to the mean validation success. The
// curve is sampled every train.eval_every steps, so "the last 20 %" starts at
// the validation nearest to 80 % of the last one's step (a quarter of
// training when there are four validations): `from_step` says which.
export const PLATEAU_GAIN = 0.03;
export function learningPlateaus(summary) {
  const series = new Map();
  for (const r of summary) {
    const key = JSON.stringify([r.config, r.split]);
    if (!series.has(key)) series.set(key, []);
    series.get(key).push(r);
  }
  return [...series.values()].filter((points) => points.length >= 2).map((points) => {
    const last = points[points.length - 1];
    const target = 0.8 * last.step;
    const from = points.slice(0, -1).reduce((best, p) => (Math.abs(p.step - target) < Math.abs(best.step - target) ? p : best));
    const gain = Math.round(1e4 * (last.success_mean - from.success_mean)) / 1e4;
    return { config: last.config, split: last.split, from_step: from.step, last_step: last.step, gain, flattened: gain < PLATEAU_GAIN };
  });
}
