// Fig. 6 and Fig. 7 as Vega-Lite specs, compiled to Vega and rendered to SVG
// strings on the server (renderer 'none': no canvas, no browser). Without the
// optional canvas package Vega estimates text widths; the layouts below leave
// room for that estimate.
import * as vega from 'vega';
import * as vl from 'vega-lite';
import { BEHAVIOUR_GROUPS } from './tables.mjs';

export const FONT = 'DejaVu Sans, Liberation Sans, Arial, sans-serif';
export const OUTCOME_COLOURS = { success: '#3a923a', collision: '#d62728', timeout: '#f2a93b' };

const baseConfig = {
  font: FONT,
  view: { stroke: null },
  // labelLimit 0: configuration names are drawn whole, never cut with an ellipsis.
  axis: { labelFontSize: 11, titleFontSize: 11, labelColor: '#222', titleColor: '#222', labelLimit: 0 },
  header: { labelFontSize: 12, labelColor: '#222', labelLimit: 0 },
  legend: { labelFontSize: 11 },
  background: 'white',
};

async function toSvg(vlSpec) {
  const { spec } = vl.compile(vlSpec);
  const view = new vega.View(vega.parse(spec), { renderer: 'none', logLevel: vega.Warn });
  try {
    return await view.toSVG();
  } finally {
    view.finalize();
  }
}

// Stacked success / collision / timeout bars; whiskers are the Wilson
// intervals of success (at the success|collision boundary) and of timeout
// (at the collision|timeout boundary). Collision intervals are in the table.
// Every layer names the shared x axis alike, or Vega-Lite joins the field names into the title.
const X_TITLE = 'share of evaluation episodes';

// colours: the page's configuration -> colour map; a square of it stands before each name.
// seeds: rateSeeds()'s rows, drawn as open dots (one per training seed) at the
// success|collision and collision|timeout boundaries; empty draws none.
export async function ratesChart(summary, configs, colours, seeds = []) {
  const values = [];
  const seedList = [...new Set(seeds.map((s) => s.seed))].sort((a, b) => a - b);
  // Seeds side by side across the bar's height, so that equal rates stay visible apart.
  const seedOffset = (seed) => (seedList.length < 2 ? 0 : -1 + (2 * seedList.indexOf(seed)) / (seedList.length - 1));
  for (const s of seeds) {
    const group = BEHAVIOUR_GROUPS.find((g) => g.key === s.behaviour).label;
    values.push({ kind: 'seed', group, config: s.config, seed: s.seed, x: s.success, offset: seedOffset(s.seed), what: 'success' });
    values.push({ kind: 'seed', group, config: s.config, seed: s.seed, x: 1 - s.timeout, offset: seedOffset(s.seed), what: 'timeout' });
  }
  for (const r of summary) {
    const group = BEHAVIOUR_GROUPS.find((g) => g.key === r.behaviour).label;
    values.push({ kind: 'swatch', group, config: r.config, x: 0, swatch: colours.get(r.config) });
    let start = 0;
    for (const outcome of ['success', 'collision', 'timeout']) {
      const end = outcome === 'timeout' ? 1 : start + r[outcome];
      values.push({ kind: 'bar', group, config: r.config, outcome, start, end, rate: r[outcome] });
      start = end;
    }
    // Inside a wide success bar, or on the collision bar after it: white; on the timeout bar: black.
    const inside = r.success >= 0.16;
    values.push({
      kind: 'label', group, config: r.config, x: inside ? 0 : r.success,
      text: `${(100 * r.success).toFixed(0)} %`, colour: inside || r.collision >= 0.12 ? 'white' : '#111',
    });
    values.push({ kind: 'ci', group, config: r.config, lo: r.success_ci_lo, hi: r.success_ci_hi });
    values.push({ kind: 'ci', group, config: r.config, lo: 1 - r.timeout_ci_hi, hi: 1 - r.timeout_ci_lo });
  }
  // One chart per behaviour group, each with only the configurations it has:
  // a vconcat of plain layers, since independent y scales in a filtered facet are unreliable.
  const groups = BEHAVIOUR_GROUPS.map((g) => g.label).filter((l) => values.some((v) => v.group === l));
  // Vega's own estimate of a label's width without a canvas (0.8 em a character), plus the padding.
  const nameExtentPx = Math.ceil(0.8 * 11 * Math.max(...configs.map((c) => c.length))) + 16;
  const panel = (group, index) => {
    const of = (kind) => ({ values: values.filter((v) => v.group === group && v.kind === kind) });
    const present = new Set(values.filter((v) => v.group === group).map((v) => v.config));
    const y = {
      field: 'config', type: 'nominal', sort: configs.filter((c) => present.has(c)), title: null,
      // One extent for every panel's names, so that the panels' bars line up.
      axis: { ticks: false, labelPadding: 16, minExtent: nameExtentPx },
    };
    return {
      title: { text: group, anchor: 'start', fontSize: 12, fontWeight: 'bold', offset: 6 },
      width: 520,
      height: { step: 20 },
      layer: [
        {
          data: of('bar'),
          mark: { type: 'bar', stroke: 'white', strokeWidth: 0.5 },
          encoding: {
            y,
            x: {
              field: 'start', type: 'quantitative', scale: { domain: [0, 1], nice: false },
              title: X_TITLE, axis: { format: '.0%', grid: false, tickCount: 5 },
            },
            x2: { field: 'end' },
            color: {
              field: 'outcome', type: 'nominal', title: null,
              scale: { domain: Object.keys(OUTCOME_COLOURS), range: Object.values(OUTCOME_COLOURS) },
              legend: { orient: 'top', direction: 'horizontal', symbolType: 'square' },
            },
          },
        },
        {
          data: of('ci'),
          mark: { type: 'errorbar', ticks: { size: 8 }, thickness: 1.2, color: '#111' },
          encoding: { y, x: { field: 'lo', type: 'quantitative', title: X_TITLE }, x2: { field: 'hi' } },
        },
        ...(seeds.length ? [{
          data: of('seed'),
          // Names are unique in a Vega spec: panels sharing one would share their marks' data.
          name: `seed_dots_${index}`,
          mark: { type: 'point', shape: 'circle', size: 22, filled: true, fill: 'white', stroke: '#111', strokeWidth: 1, opacity: 1 },
          encoding: {
            y, x: { field: 'x', type: 'quantitative', title: X_TITLE },
            yOffset: { field: 'offset', type: 'quantitative', scale: { domain: [-1.6, 1.6] } },
            tooltip: [{ field: 'seed', title: 'training seed' }, { field: 'what' }],
          },
        }] : []),
        {
          data: of('swatch'),
          mark: { type: 'square', size: 64, xOffset: -8, opacity: 1 },
          encoding: {
            y, x: { field: 'x', type: 'quantitative', title: X_TITLE },
            color: { field: 'swatch', type: 'nominal', scale: null },
          },
        },
        {
          data: of('label'),
          mark: { type: 'text', align: 'left', dx: 4, fontSize: 11, fontWeight: 'bold' },
          encoding: {
            y, x: { field: 'x', type: 'quantitative', title: X_TITLE }, text: { field: 'text' },
            color: { field: 'colour', type: 'nominal', scale: null },
          },
        },
      ],
    };
  };
  const spec = {
    $schema: 'https://vega.github.io/schema/vega-lite/v6.json',
    vconcat: groups.map(panel),
    spacing: 16,
    resolve: { scale: { y: 'independent', color: 'shared' }, legend: { color: 'shared' } },
    config: baseConfig,
  };
  return toSvg(spec);
}

// A deterministic jitter in [-1, 1] from the episode index (golden-ratio sequence).
function jitter(k) {
  const u = (k * 0.6180339887498949) % 1;
  return 2 * u - 1;
}

// Box plots with the episodes drawn as points, one panel per scenario and one for all.
// seeds: frechetSeeds()'s rows (scenario null: over all scenarios), drawn as
// open diamonds, one per training seed; empty draws none.
export async function distributionChart(rows, { field, title, domain, scenarios, configs, colours, seeds = [] }) {
  const values = rows.map((r) => ({ kind: 'episode', scenario: r.scenario, config: r.config, value: r[field], jitter: jitter(r.episode + 1 + 1000 * (r.seed ?? 0)) }));
  // Fig. 7d pools all scenarios per configuration: a last panel does the same.
  const ALL = 'all scenarios';
  const panels = scenarios.length > 1 ? [...scenarios, ALL] : scenarios;
  if (scenarios.length > 1) values.push(...values.map((v) => ({ ...v, scenario: ALL })));
  const seedList = [...new Set(seeds.map((s) => s.seed))].sort((a, b) => a - b);
  for (const s of seeds) {
    if (s.scenario === null && scenarios.length < 2) continue;
    // Within the box's width (14 of 24 px), so that a seed's diamond stays over its own configuration.
    const offset = seedList.length < 2 ? 0 : -1.2 + (2.4 * seedList.indexOf(s.seed)) / (seedList.length - 1);
    values.push({ kind: 'seed', scenario: s.scenario ?? ALL, config: s.config, value: s.value, jitter: offset, seed: s.seed });
  }
  const x = {
    field: 'config', type: 'nominal', sort: configs, title: null,
    axis: { labelAngle: -50, labelFontSize: 10 },
  };
  const yScale = domain ? { domain, nice: false } : { zero: true };
  const spec = {
    $schema: 'https://vega.github.io/schema/vega-lite/v6.json',
    data: { values },
    facet: { column: { field: 'scenario', type: 'nominal', sort: panels, title: null, header: { labelFontSize: 11 } } },
    spacing: 10,
    spec: {
      width: { step: 24 },
      height: 190,
      layer: [
        {
          transform: [{ filter: "datum.kind === 'episode'" }],
          mark: { type: 'boxplot', extent: 1.5, size: 14, outliers: false, median: { color: '#111' }, rule: { color: '#555' } },
          encoding: {
            x,
            y: { field: 'value', type: 'quantitative', title, scale: yScale },
            color: { field: 'config', type: 'nominal', scale: { domain: configs, range: configs.map((c) => colours.get(c)) }, legend: null },
          },
        },
        {
          transform: [{ filter: "datum.kind === 'episode'" }],
          mark: { type: 'circle', size: 10, opacity: 0.55, color: '#222' },
          encoding: {
            x,
            xOffset: { field: 'jitter', type: 'quantitative', scale: { domain: [-3.2, 3.2] } },
            y: { field: 'value', type: 'quantitative' },
          },
        },
        ...(seeds.length ? [{
          name: 'seed_dots',
          transform: [{ filter: "datum.kind === 'seed'" }],
          mark: { type: 'point', shape: 'diamond', size: 46, filled: true, fill: 'white', stroke: '#111', strokeWidth: 1.2, opacity: 1 },
          encoding: {
            x,
            xOffset: { field: 'jitter', type: 'quantitative', scale: { domain: [-3.2, 3.2] } },
            y: { field: 'value', type: 'quantitative' },
            tooltip: [{ field: 'seed', title: 'training seed' }, { field: 'value', format: '.3f' }],
          },
        }] : []),
      ],
    },
    config: baseConfig,
  };
  return toSvg(spec);
}

export const LEARNING_SPLITS = { random: 'random episodes (human modes 1–4)', scenario: 'demonstration scenarios (jittered starts)' };

// Validation success over training steps, one panel per split: per
// configuration (its page colour) the mean over training seeds as a line with
// a dot per validation, and the band from the lowest to the highest seed.
// summary: learningSummary()'s rows.
export async function learningChart(summary, configs, colours) {
  const values = summary.map((r) => ({ ...r, panel: LEARNING_SPLITS[r.split] }));
  const panels = Object.keys(LEARNING_SPLITS).filter((s) => summary.some((r) => r.split === s)).map((s) => LEARNING_SPLITS[s]);
  const present = configs.filter((c) => summary.some((r) => r.config === c));
  const color = {
    field: 'config', type: 'nominal', title: null, sort: present,
    scale: { domain: present, range: present.map((c) => colours.get(c)) },
    // One legend for both layers (the band's opacity would fade its symbols otherwise).
    legend: { orient: 'top', direction: 'horizontal', symbolType: 'stroke', symbolStrokeWidth: 3, symbolOpacity: 1, labelLimit: 0 },
  };
  const x = { field: 'step', type: 'quantitative', title: 'training steps', axis: { format: '~s', grid: false, tickCount: 5 } };
  const spec = {
    $schema: 'https://vega.github.io/schema/vega-lite/v6.json',
    data: { values },
    facet: { column: { field: 'panel', type: 'nominal', sort: panels, title: null, header: { labelFontSize: 11 } } },
    spacing: 16,
    spec: {
      width: 300,
      height: 190,
      layer: [
        {
          name: 'learning_band',
          mark: { type: 'area', opacity: 0.18, line: false },
          encoding: {
            x, y: { field: 'success_min', type: 'quantitative', scale: { domain: [0, 1], nice: false } },
            y2: { field: 'success_max' }, color,
          },
        },
        {
          name: 'learning_line',
          mark: { type: 'line', strokeWidth: 2, point: { filled: true, size: 28 } },
          encoding: {
            x,
            y: { field: 'success_mean', type: 'quantitative', title: 'validation success', axis: { format: '.0%', tickCount: 5 } },
            color,
            tooltip: [{ field: 'config' }, { field: 'step' }, { field: 'seeds', title: 'training seeds' },
              { field: 'success_mean', title: 'mean', format: '.2f' }, { field: 'success_min', title: 'min', format: '.2f' },
              { field: 'success_max', title: 'max', format: '.2f' }],
          },
        },
      ],
    },
    config: baseConfig,
  };
  return toSvg(spec);
}
