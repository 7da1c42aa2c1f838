#!/usr/bin/env node
// The runner's "report" stage: node experiments/report/render.mjs ANALYSIS_DIR OUT_DIR
// Reads the analysis tables (schema in README.md), writes OUT_DIR/index.html
// (self-contained) and OUT_DIR/tables/*.csv|*.json. Inputs are checked whole
// before the first byte is written; each file goes to a temporary name and is
// renamed, index.html last, so a failed run never leaves a partial page.
import { mkdirSync, renameSync, writeFileSync, rmSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath, pathToFileURL } from 'node:url';
import { InputError, loadAnalysis } from './lib/input.mjs';
import {
  aggregateRows, claimRows, frechetSeeds, learningSummary, frechetSummary, rateSeeds, orderConfigs, orderOf, PAPER_CONFIGS, rateRowsFlat, rateSummary, SOCIAL_METRICS, socialRowsFlat, socialSummary, toCsv,
} from './lib/tables.mjs';
import { extentM, legendSvg, rowBounds, trajectoryCell } from './lib/trajectories.mjs';
import { configColourMap, personaColourMap } from './lib/colours.mjs';
import { EPISODE_COLUMNS, episodeRows, heatmapSvg, MATRIX_COLUMNS, matrixRows, personaOverlays, REFERENCE_COLUMNS, referenceRows } from './lib/personas.mjs';
import { page } from './lib/page.mjs';

// Columns of the tables, for those that came out empty: a CSV always names its columns.
const EMPTY_COLUMNS = {
  frechet: ['scenario', 'config', 'episode', 't_star', 'f_t_star_m', 'frechet_m', 'discrete_frechet_m', 'direction'],
  frechet_summary: ['scenario', 'config', 'episodes', 'reversed', 't_star_median', 't_star_q1', 't_star_q3',
    'f_t_star_median_m', 'f_t_star_q1_m', 'f_t_star_q3_m', 'f_t_star_mean_m', 'frechet_median_m', 'discrete_frechet_median_m'],
  social: ['config', 'scenario', 'human_mode', 'episodes', ...SOCIAL_METRICS],
  social_summary: ['config', 'rows', 'episodes', ...SOCIAL_METRICS],
  claims: ['id', 'claim', 'paper', 'claim_verdict', 'test', 'compare', 'aggregate', 'verdict', 'statement', 'value',
    'value_ci_lo', 'value_ci_hi', 'boundary', 'claimed_side', 'probability_of_improvement', 'probability_of_improvement_ci_lo',
    'probability_of_improvement_ci_hi', 'unit', 'seeds', 'episodes', 'fewest_seeds', 'reason', 'summary'],
  aggregates: ['metric', 'population', 'config', 'unit', 'seeds', 'episodes', 'mean', 'mean_ci_lo', 'mean_ci_hi',
    'iqm', 'iqm_ci_lo', 'iqm_ci_hi', 't_star', 't_star_ci_lo', 't_star_ci_hi'],
  learning_curves: ['config', 'seed', 'step', 'split', 'episodes', 'success', 'collision', 'timeout', 'mean_speed_mps', 'mean_return'],
  persona_matrix: MATRIX_COLUMNS,
  persona_references: REFERENCE_COLUMNS,
  persona_episodes: EPISODE_COLUMNS,
  learning_summary: ['config', 'split', 'validation', 'seeds', 'step', 'episodes', 'success_mean', 'success_min', 'success_max',
    'collision_mean', 'timeout_mean', 'mean_speed_mps'],
};

class SetupError extends Error {}

const slug = (s) => String(s).toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '');

// Every trajectory cell is drawn at one scale (pixels per metre) for the whole
// grid: the widest row extent gets CELL_MAX_W_PX, the tallest at most CELL_MAX_H_PX,
// so that six columns fit a 1600 px window. Wider grids scroll, never shrink.
const CELL_MAX_W_PX = 216;
const CELL_MAX_H_PX = 300;
const COLUMNS_PER_TABLE = 6;

// The paper's configurations in one table, the others (ablations) in the next;
// each split into tables of at most COLUMNS_PER_TABLE columns.
function columnGroups(configs) {
  const groups = [];
  for (const part of [configs.filter((c) => PAPER_CONFIGS.includes(c)), configs.filter((c) => !PAPER_CONFIGS.includes(c))]) {
    for (let k = 0; k < part.length; k += COLUMNS_PER_TABLE) groups.push(part.slice(k, k + COLUMNS_PER_TABLE));
  }
  return groups;
}

function trajectoryGrid(doc) {
  const entries = doc.scenarios;
  if (entries.length === 0) return { configs: [], tables: [] };
  const scenarios = orderOf(entries.map((e) => e.scenario));
  const configs = orderConfigs(entries.map((e) => e.config));
  // Rows over the same scene share one extent too, so their floor plans line up.
  const sceneOf = (scenario) => entries.find((e) => e.scenario === scenario).scene.name;
  const rows = scenarios.map((scenario) => {
    const inRow = entries.filter((e) => e.scenario === scenario);
    const sameScene = entries.filter((e) => sceneOf(e.scenario) === sceneOf(scenario));
    return { scenario, title: inRow[0].title, inRow, bounds: rowBounds(sameScene) };
  });
  const extents = rows.map((r) => extentM(r.bounds));
  const pxPerM = Math.min(CELL_MAX_W_PX / Math.max(...extents.map((e) => e.wM)),
    CELL_MAX_H_PX / Math.max(...extents.map((e) => e.hM)));
  const tables = columnGroups(configs).map((columns) => ({
    configs: columns,
    rows: rows.filter((r) => r.inRow.some((e) => columns.includes(e.config))).map((r) => ({
      scenario: r.scenario,
      title: r.title,
      cells: columns.map((config) => {
        const e = r.inRow.find((x) => x.config === config);
        return e ? trajectoryCell(e, { id: `traj-${slug(r.scenario)}-${slug(config)}`, bounds: r.bounds, pxPerM }) : null;
      }),
    })),
  }));
  // Columns as wide as the widest cell, so a long name wraps instead of widening its column.
  const cellPx = Math.ceil(pxPerM * Math.max(...extents.map((e) => e.wM)));
  return { configs, pxPerM, cellPx, tables };
}

export async function renderReport(analysisDir, outDir) {
  const a = loadAnalysis(analysisDir);
  // Vega loads only once the input is known good: a rejected input fails fast.
  let charts;
  try {
    charts = await import('./lib/charts.mjs');
  } catch (e) {
    if (e.code !== 'ERR_MODULE_NOT_FOUND') throw e;
    throw new SetupError(`${e.message.split('\n')[0]}: run \`npm ci\` in ${dirname(fileURLToPath(import.meta.url))}`);
  }
  const { distributionChart, learningChart, ratesChart } = charts;

  // One colour per configuration over every file, so each figure shows it alike.
  const colours = configColourMap(orderConfigs([a.rates, a.frechet, a.social, a.trajectories.scenarios, a.aggregates.rows, a.learningCurves]
    .flatMap((rows) => rows.map((r) => r.config)).concat(a.personas ? a.personas.matrix.rows : [])));
  const personaColours = personaColourMap(a.personas ? a.personas.matrix.columns : []);
  const rates = rateSummary(a.rates);
  const rateConfigs = orderConfigs(a.rates.map((r) => r.config));
  const fScenarios = orderOf(a.frechet.map((r) => r.scenario));
  const fConfigs = orderConfigs(a.frechet.map((r) => r.config));
  const tables = {
    run: { json: a.run, csv: toCsv(a.run.stages, ['stage', 'jobs', 'wall_s']) },
    rates: rateRowsFlat(a.rates),
    rates_summary: rates,
    // Projected on the schema's columns: extra fields of the analysis would make rows ragged.
    frechet: a.frechet.map((r) => Object.fromEntries(EMPTY_COLUMNS.frechet.map((c) => [c, r[c]]))),
    frechet_summary: frechetSummary(a.frechet),
    social: socialRowsFlat(a.social),
    social_summary: socialSummary(a.social),
    claims: claimRows(a.claims),
    aggregates: aggregateRows(a.aggregates),
    // Projected on the schema's columns, in the page's order.
    learning_curves: orderConfigs(a.learningCurves.map((r) => r.config)).flatMap((config) => a.learningCurves
      .filter((r) => r.config === config).sort((p, q) => p.seed - q.seed || p.split.localeCompare(q.split) || p.step - q.step)
      .map((r) => Object.fromEntries(EMPTY_COLUMNS.learning_curves.map((c) => [c, r[c]])))),
    learning_summary: learningSummary(a.learningCurves),
  };
  if (a.personas) {
    tables.persona_matrix = matrixRows(a.personas.matrix);
    tables.persona_references = referenceRows(a.personas.matrix);
    tables.persona_episodes = episodeRows(a.personas.matrix);
    tables.persona_claims = claimRows(a.personas.claims);
  }
  const distribution = (field, title, domain) => distributionChart(a.frechet, {
    field, title, domain, scenarios: fScenarios, configs: fConfigs, colours, seeds: frechetSeeds(a.frechet, field),
  });
  const html = page({
    run: a.run,
    claims: a.claims,
    aggregateRows: tables.aggregates,
    aggregateStats: a.aggregates.statistics,
    colours,
    personaColours,
    personas: a.personas ? {
      matrix: a.personas.matrix,
      claims: a.personas.claims,
      sideSvg: heatmapSvg(a.personas.matrix, 'side_agreement', colours),
      fSvg: heatmapSvg(a.personas.matrix, 'f_t_star_m', colours),
      overlays: personaOverlays(a.personas.matrix, a.trajectories, colours, personaColours),
    } : null,
    grid: trajectoryGrid(a.trajectories),
    legend: legendSvg(),
    ratesSvg: await ratesChart(rates, rateConfigs, colours, rateSeeds(a.rates)),
    rateSummary: rates,
    rateRows: tables.rates,
    // An analysis without Fréchet rows (no demonstration scenarios evaluated) gets a note, not an empty chart.
    tStarSvg: a.frechet.length ? await distribution('t_star', 't* (fraction of path)', [0, 1]) : null,
    fStarSvg: a.frechet.length ? await distribution('f_t_star_m', 'f(t*) / m') : null,
    frechetSummary: tables.frechet_summary,
    socialSummary: tables.social_summary,
    socialRows: tables.social,
    learningSvg: a.learningCurves.length
      ? await learningChart(tables.learning_summary, orderConfigs(a.learningCurves.map((r) => r.config)), colours) : null,
    learningSummary: tables.learning_summary,
  });

  const tablesDir = join(outDir, 'tables');
  mkdirSync(tablesDir, { recursive: true });
  const written = [];
  const writeAtomic = (path, text) => {
    const tmp = `${path}.tmp-${process.pid}`;
    try {
      writeFileSync(tmp, text);
      renameSync(tmp, path);
    } catch (e) {
      rmSync(tmp, { force: true });
      throw e;
    }
    written.push(path);
  };
  for (const name of Object.keys(tables).sort()) {
    const t = tables[name];
    if (name === 'run') {
      writeAtomic(join(tablesDir, 'run.json'), JSON.stringify(t.json, null, 2) + '\n');
      writeAtomic(join(tablesDir, 'run_stages.csv'), t.csv);
      continue;
    }
    const empty = EMPTY_COLUMNS[name];
    writeAtomic(join(tablesDir, `${name}.csv`), toCsv(t, t.length ? Object.keys(t[0]) : (empty ?? EMPTY_COLUMNS.claims)));
    writeAtomic(join(tablesDir, `${name}.json`), JSON.stringify(t, null, 1) + '\n');
  }
  writeAtomic(join(outDir, 'index.html'), html);
  return written;
}

async function main(argv) {
  if (argv.length !== 2 || argv.includes('--help') || argv.includes('-h')) {
    process.stderr.write('usage: node experiments/report/render.mjs ANALYSIS_DIR OUT_DIR\n'
      + '  reads run.json, rates.json, frechet.json, social.json, trajectories.json, claims.json, aggregates.json,\n'
      + '  learning_curves.json (and, with a persona cross-evaluation, persona_matrix.json, persona_claims.json) from ANALYSIS_DIR;\n'
      + '  writes OUT_DIR/index.html and OUT_DIR/tables/*.csv, *.json\n');
    return 2;
  }
  const [analysisDir, outDir] = argv.map((p) => resolve(p));
  try {
    const written = await renderReport(analysisDir, outDir);
    process.stdout.write(`report: wrote ${written.length} files, ${join(outDir, 'index.html')}\n`);
    return 0;
  } catch (e) {
    if (e instanceof InputError) {
      process.stderr.write(`report: error: ${e.message}\n`);
      return 1;
    }
    if (e instanceof SetupError) {
      process.stderr.write(`report: error: ${e.message}\n`);
      return 3;
    }
    throw e;
  }
}

if (import.meta.url === pathToFileURL(process.argv[1]).href) {
  process.exitCode = await main(process.argv.slice(2));
}
