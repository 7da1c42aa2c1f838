#!/usr/bin/env node
// Loads a rendered report in headless Chromium and fails on any console error,
// page error, failed or non-local resource load, a missing figure, or a figure
// without drawn marks; checks the figures' content against the analysis input
// and that text is drawn with a real font. Writes a full-page screenshot.
// node tests/report/check-page.mjs ANALYSIS_DIR REPORT_DIR SCREENSHOT.png [CHROMIUM]
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const [analysisDir, reportDir, screenshot, executable = process.env.PERNAV_CHROMIUM ?? '/usr/bin/chromium'] = process.argv.slice(2);
if (!screenshot) {
  process.stderr.write('usage: node check-page.mjs ANALYSIS_DIR REPORT_DIR SCREENSHOT.png [CHROMIUM]\n');
  process.exit(2);
}
const input = (f) => JSON.parse(readFileSync(join(analysisDir, f), 'utf8'));
const run = input('run.json');
const rates = input('rates.json');
const frechet = input('frechet.json');
const traj = input('trajectories.json');
const claimsDoc = input('claims.json');
// The old claims.json is a list; the claims module's results are {statistics, claims}.
const claims = claimsDoc.claims;
const aggregates = input('aggregates.json');
const social = input('social.json');
const learning = input('learning_curves.json');
const seeded = rates.some((r) => r.seed !== undefined);
// The persona cross-evaluation, when the run has one.
const personas = existsSync(join(analysisDir, 'persona_matrix.json'))
  ? { matrix: input('persona_matrix.json'), claims: input('persona_claims.json') } : null;
// How each verdict of the claims module is drawn: class and text.
const BADGES = { supported: ['supported', '✔ supported'], contradicted: ['contradicted', '✘ contradicted'],
  inconclusive: ['inconclusive', '? inconclusive'], 'not evaluated': ['not-evaluated', '– not evaluated'] };


const failures = [];
const fail = (msg) => failures.push(msg);
const expect = (cond, msg) => { if (!cond) fail(msg); };

const slug = (s) => String(s).toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '');
const indexUrl = pathToFileURL(resolve(reportDir, 'index.html')).href;

const profile = mkdtempSync(join(tmpdir(), 'pernav-report-chromium-'));
const browser = await chromium.launchPersistentContext(profile, {
  executablePath: executable,
  headless: true,
  chromiumSandbox: false,
  args: ['--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking',
    '--disable-component-update', '--disable-sync'],
  viewport: { width: 1600, height: 1000 },
});
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  page.on('console', (m) => { if (m.type() === 'error' || m.type() === 'warning') fail(`console ${m.type()}: ${m.text()}`); });
  page.on('pageerror', (e) => fail(`page error: ${e.message}`));
  page.on('requestfailed', (r) => fail(`failed load: ${r.url()} (${r.failure()?.errorText})`));
  page.on('request', (r) => { if (r.url() !== indexUrl) fail(`unexpected load at view time: ${r.url()}`); });
  const response = await page.goto(indexUrl, { waitUntil: 'load' });
  expect(response === null || response.ok(), `index.html did not load: ${response?.status()}`);

  // The page must stand alone: no script, nothing remote.
  const counts = await page.evaluate(() => ({
    scripts: document.querySelectorAll('script').length,
    remote: [...document.querySelectorAll('[src],[href]')].map((e) => e.getAttribute('src') ?? e.getAttribute('href'))
      .filter((u) => /^(https?:)?\/\//.test(u)),
    links: [...document.querySelectorAll('a[href]')].map((a) => a.getAttribute('href')).filter((h) => !h.startsWith('#')),
  }));
  expect(counts.scripts === 0, `page has ${counts.scripts} script elements`);
  expect(counts.remote.length === 0, `page refers to remote resources: ${counts.remote.join(', ')}`);
  for (const href of counts.links) expect(existsSync(join(reportDir, href)), `link ${href} points to a missing file`);
  for (const t of ['rates', 'rates_summary', 'frechet', 'frechet_summary', 'social', 'social_summary', 'claims', 'aggregates']) {
    expect(counts.links.includes(`tables/${t}.csv`) && counts.links.includes(`tables/${t}.json`), `no links to tables/${t}.csv and .json`);
  }

  const header = await page.textContent('#run-facts').catch(() => null);
  expect(header !== null, 'no run facts header #run-facts');
  for (const v of [run.manifest, run.manifest_hash, String(run.seed), run.code_version,
    `${run.jobs_ran} jobs ran, ${run.jobs_reused} reused`]) {
    expect(header?.includes(v), `run facts header lacks ${JSON.stringify(v)}`);
  }
  // The stage table and the summed job time say what run.json's stages say: the duration is read back
  // from its text, so a wrong sum or unit fails here, not only a missing row.
  const seconds = (text) => {
    const m = /^(?:(\d+) h )?(?:(\d+) min )?([\d.]+) s$/.exec(text.trim());
    return m ? 3600 * Number(m[1] ?? 0) + 60 * Number(m[2] ?? 0) + Number(m[3]) : NaN;
  };
  const facts = await page.$$eval('#run-facts table.facts tr', (trs) =>
    Object.fromEntries(trs.map((tr) => [tr.querySelector('th').textContent, tr.querySelector('td').textContent])));
  const summedS = run.stages.reduce((a, s) => a + s.wall_s, 0);
  const shownSummedS = seconds((facts['summed job time'] ?? '').split(' (')[0]);
  expect(Math.abs(shownSummedS - summedS) <= 0.5,
    `summed job time reads ${JSON.stringify(facts['summed job time'])}, run.json's stages sum to ${summedS.toFixed(1)} s`);
  const stageRows = await page.$$eval('#run-facts table.stages tr', (trs) =>
    trs.slice(1).map((tr) => [...tr.querySelectorAll('td')].map((td) => td.textContent)));
  expect(stageRows.length === run.stages.length, `stage table has ${stageRows.length} rows, run.json ${run.stages.length} stages`);
  run.stages.forEach((s, i) => {
    const [stage, jobs, wall] = stageRows[i] ?? [];
    expect(stage === s.stage && Number(jobs) === s.jobs && Math.abs(seconds(wall ?? '') - s.wall_s) <= 0.5,
      `stage row ${i} is ${JSON.stringify(stageRows[i])}, run.json has ${JSON.stringify(s)}`);
  });
  // The search's page (report.search_page) is linked where run.json names one that exists, and nowhere else.
  const searchLinks = await page.$$eval('#search-page a', (as) => as.map((a) => a.getAttribute('href')));
  const wantedLinks = run.search_page?.exists ? [run.search_page.href] : [];
  expect(JSON.stringify(searchLinks) === JSON.stringify(wantedLinks),
    `the search page's links are ${JSON.stringify(searchLinks)}, run.json names ${JSON.stringify(wantedLinks)}`);
  // Every departure from the paper's training is named in the header, with its value and the paper's.
  const departureRows = await page.$$eval('#departures table.departures tr', (trs) =>
    trs.slice(1).map((tr) => [...tr.querySelectorAll('td')].map((td) => td.textContent)));
  expect(departureRows.length === run.departures.length,
    `#departures lists ${departureRows.length} settings, run.json ${run.departures.length}`);
  run.departures.forEach((d, i) => {
    const row = departureRows[i] ?? [];
    expect(row[0] === d.key && row[1] === d.value && row[2] === d.paper,
      `#departures row ${i} is ${JSON.stringify(row.slice(0, 3))}, run.json has ${JSON.stringify([d.key, d.value, d.paper])}`);
  });

  // Fig. 5/8: one cell per (scenario, config), each with its parts drawn, at equal aspect.
  // One round trip for every cell: under load each evaluate costs a scheduling slice.
  const cellIds = traj.scenarios.map((e) => `traj-${slug(e.scenario)}-${slug(e.config)}`);
  const cellData = await page.evaluate((ids) => ids.map((id) => {
    const svg = document.getElementById(id);
    if (!svg) return null;
    const n = (sel) => svg.querySelectorAll(sel).length;
    const box = svg.getBoundingClientRect();
    return {
      robot: n('path.robot'), inView: n('.in-view'), walls: n('path.wall'), furniture: n('path.furniture'),
      furnitureNames: [...svg.querySelectorAll('text.furniture-name')].map((t) => t.textContent),
      demo: n('path.demonstration'), start: n('circle.start'), goal: n('polygon.goal'),
      humanStatic: n('circle.human-static'), humanWalking: n('g.human-walking'),
      collisions: n('.end-collision'), timeouts: n('.end-timeout'),
      extent: svg.getAttribute('data-extent-m'), w: box.width, h: box.height,
    };
  }), cellIds);
  for (const [k, e] of traj.scenarios.entries()) {
    const id = cellIds[k];
    const cell = cellData[k];
    if (!cell) { fail(`missing trajectory plot #${id}`); continue; }
    const longEnough = e.episodes.filter((ep) => ep.robot.length >= 2).length;
    expect(cell.robot === longEnough, `#${id}: ${cell.robot} robot paths drawn, expected ${longEnough}`);
    expect(cell.walls === e.scene.walls.length, `#${id}: ${cell.walls} walls drawn, expected ${e.scene.walls.length}`);
    expect(cell.furniture === e.scene.furniture.length, `#${id}: ${cell.furniture} furniture pieces, expected ${e.scene.furniture.length}`);
    expect(JSON.stringify(cell.furnitureNames) === JSON.stringify(e.scene.furniture.map((f) => f.name)), `#${id}: furniture names ${cell.furnitureNames}`);
    expect(cell.demo === 1, `#${id}: no demonstration drawn`);
    expect(cell.start >= 1 && cell.goal >= 1, `#${id}: start or goal marker missing`);
    const anyInView = e.episodes.some((ep) => ep.human_in_view.some(Boolean));
    expect(anyInView === (cell.inView > 0), `#${id}: in-view shading ${cell.inView} but human in view: ${anyInView}`);
    const staticHuman = e.human_demo.length > 0 && e.human_demo.every((p) => p[0] === e.human_demo[0][0] && p[1] === e.human_demo[0][1]);
    if (e.human_demo.length > 0) {
      expect(staticHuman ? cell.humanStatic >= 1 : cell.humanWalking >= 1, `#${id}: human not drawn as ${staticHuman ? 'circle' : 'dashed path'}`);
    }
    expect(cell.collisions === e.episodes.filter((ep) => ep.outcome === 'collision').length, `#${id}: ${cell.collisions} collision markers`);
    expect(cell.timeouts === e.episodes.filter((ep) => ep.outcome === 'timeout').length, `#${id}: ${cell.timeouts} timeout markers`);
    const [wm, hm] = (cell.extent ?? '0 0').split(' ').map(Number);
    const ratio = (cell.w / cell.h) / (wm / hm);
    expect(Math.abs(ratio - 1) < 0.01, `#${id}: aspect ${cell.w}x${cell.h} px for ${wm}x${hm} m is not equal (ratio ${ratio})`);
  }

  // Vega figures: each must exist and have drawn marks.
  const vegaMarks = (id) => page.evaluate((id) => {
    const fig = document.getElementById(id);
    const svg = fig?.querySelector('svg');
    if (!svg) return null;
    const items = (cls) => [...svg.querySelectorAll(`g.${cls} > *`)];
    // Seed dots are symbols of their own mark (name seed_dots); the episode dots and swatches are the others.
    return {
      rect: items('mark-rect').length, symbol: items('mark-symbol:not([class*="seed_dots"])').length,
      seedDots: items('mark-symbol[class*="seed_dots"]').length, text: items('mark-text').map((t) => t.textContent),
      rule: items('mark-rule').length, box: svg.getBoundingClientRect().width,
    };
  }, id);

  // Fig. 6: three segments per pooled (config, behaviour) row, and the pooled success printed.
  const groups = (mode) => ['all', (mode === 'random' || (mode >= 1 && mode <= 4)) ? 'random' : 'demo'];
  const pooled = new Map();
  const perSeed = new Set();
  for (const r of rates) {
    for (const g of groups(r.human_mode)) {
      const key = `${r.config}/${g}`;
      const p = pooled.get(key) ?? { n: 0, k: 0 };
      p.n += r.episodes; p.k += Math.round(r.success * r.episodes);
      pooled.set(key, p);
      if (seeded) perSeed.add(`${key}/${r.seed}`);
    }
  }
  const fig6 = await vegaMarks('fig-rates');
  if (!fig6) fail('missing figure #fig-rates');
  else {
    // Bars are the mark-rect items beyond the legend's; the legend has no rect marks in Vega's SVG.
    expect(fig6.rect >= 3 * pooled.size, `#fig-rates: ${fig6.rect} bar segments, expected ${3 * pooled.size}`);
    expect(fig6.rule >= 2 * pooled.size, `#fig-rates: ${fig6.rule} interval rules, expected ${2 * pooled.size}`);
    const labels = [...pooled.values()].map((p) => `${(100 * p.k / p.n).toFixed(0)} %`).sort();
    const drawn = fig6.text.filter((t) => t.endsWith(' %')).sort();
    expect(JSON.stringify(drawn) === JSON.stringify(labels), `#fig-rates: success labels ${drawn.join(' ')} but expected ${labels.join(' ')}`);
    // Per training seed a dot at the success|collision and one at the collision|timeout boundary of each bar.
    expect(fig6.seedDots === 2 * perSeed.size, `#fig-rates: ${fig6.seedDots} per-seed dots, expected ${2 * perSeed.size} (2 per configuration, behaviour and seed)`);
  }
  // Fig. 7: one dot per episode, and box plots.
  for (const id of ['fig-tstar', 'fig-ftstar']) {
    const m = await vegaMarks(id);
    if (!m) { fail(`missing figure #${id}`); continue; }
    // Every episode once in its scenario's panel and once in the all-scenarios panel.
    const scenarioCount = new Set(frechet.map((r) => r.scenario)).size;
    const dots = scenarioCount > 1 ? 2 * frechet.length : frechet.length;
    expect(m.symbol === dots, `#${id}: ${m.symbol} episode dots, expected ${dots}`);
    // One dot per (scenario, configuration, training seed), and per (configuration, seed) in the all-scenarios panel.
    const seedDots = seeded ? new Set(frechet.map((r) => `${r.scenario}/${r.config}/${r.seed}`)).size
      + (scenarioCount > 1 ? new Set(frechet.map((r) => `${r.config}/${r.seed}`)).size : 0) : 0;
    expect(m.seedDots === seedDots, `#${id}: ${m.seedDots} per-seed dots, expected ${seedDots}`);
    const cells = new Set(frechet.map((r) => `${r.scenario}/${r.config}`)).size;
    expect(m.rect >= cells, `#${id}: ${m.rect} boxes, expected at least ${cells}`);
  }

  await checkLearning(page);

  // Tables.
  const rows = await page.evaluate(() => Object.fromEntries(
    ['table-rates', 'table-rates-all', 'table-social-all', 'table-claims', 'table-frechet']
      .map((id) => [id, document.querySelectorAll(`#${id} tr`).length])));
  expect(rows['table-rates'] === pooled.size + 1, `table-rates: ${rows['table-rates']} rows`);
  expect(rows['table-rates-all'] === rates.length + 1, `table-rates-all: ${rows['table-rates-all']} rows`);
  expect(rows['table-social-all'] === social.length + 1, `table-social-all: ${rows['table-social-all']} rows`);
  const fCells = new Set(frechet.map((r) => `${r.scenario}/${r.config}`)).size + new Set(frechet.map((r) => r.config)).size;
  expect(rows['table-frechet'] === fCells + 1, `table-frechet: ${rows['table-frechet']} rows`);
  await checkClaims(page);
  await checkPersonas(page);
  await checkAggregates(page);

  // Fonts: the text of the header, a table and a Vega axis label is drawn with a real font face.
  const cdp = await browser.newCDPSession(page);
  await cdp.send('DOM.enable');
  await cdp.send('CSS.enable');
  const { root } = await cdp.send('DOM.getDocument', { depth: -1 });
  for (const selector of ['#run-facts h1', '#table-claims .verdict', '#table-aggregates td.tstar', '#fig-rates svg g.mark-text text', '#fig-tstar svg .role-axis-label text', 'svg.traj text.furniture-name']) {
    const { nodeId } = await cdp.send('DOM.querySelector', { nodeId: root.nodeId, selector });
    if (!nodeId) { fail(`font check: no node ${selector}`); continue; }
    const { fonts } = await cdp.send('CSS.getPlatformFontsForNode', { nodeId });
    const glyphs = fonts.reduce((a, f) => a + f.glyphCount, 0);
    // The page asks for DejaVu Sans, then Liberation Sans, then Arial: one of them must draw the text.
    expect(glyphs > 0 && fonts.every((f) => /^(DejaVu Sans|Liberation Sans|Arial)/.test(f.familyName)),
      `font check ${selector}: ${JSON.stringify(fonts)}`);
  }

  // Tofu: every character the page shows must draw differently from the
  // missing-glyph box. Canvas uses the same font fallback as the page's text;
  // an Egyptian hieroglyph (no font here has one) proves the probe can fail.
  const tofu = await page.evaluate(() => {
    const chars = [...new Set([...document.body.textContent].filter((c) => c.trim()))];
    const canvas = document.createElement('canvas');
    canvas.width = 48; canvas.height = 48;
    const ctx = canvas.getContext('2d', { willReadFrequently: true });
    ctx.font = '28px "DejaVu Sans", "Liberation Sans", Arial, sans-serif';
    const draw = (c) => { ctx.clearRect(0, 0, 48, 48); ctx.fillText(c, 6, 34); return ctx.getImageData(0, 0, 48, 48).data.join(','); };
    const box = new Set(['\u{10FFFD}', '\u{E000}'].map(draw));
    return { chars: chars.length, missing: chars.filter((c) => box.has(draw(c))), probe: box.has(draw('\u{13000}')) };
  });
  expect(tofu.probe, 'tofu probe: a character without a font did not draw as the missing-glyph box; the check is blind');
  expect(tofu.missing.length === 0, `characters drawn as missing-glyph boxes: ${tofu.missing.map((c) => `U+${c.codePointAt(0).toString(16).toUpperCase()}`).join(' ')}`);
  expect(tofu.chars > 40, `only ${tofu.chars} distinct characters on the page`);

  await page.screenshot({ path: screenshot, fullPage: true });
} finally {
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}

// Learning curves: per (configuration, split) a line and a band in the
// configuration's colour, a dot per pooled validation, a table row; a note
// when no training validated.
async function checkLearning(page) {
  const drawn = await page.evaluate(() => {
    const svg = document.querySelector('#fig-learning svg');
    const swatches = [...document.querySelectorAll('#table-learning tr')].slice(1).map((tr) => ({
      config: tr.querySelector('td')?.textContent.trim(), colour: tr.querySelector('.swatch')?.style.background,
      split: tr.querySelectorAll('td')[1]?.textContent.trim(),
      gain: tr.querySelectorAll('td')[9]?.textContent.trim(), curve: tr.querySelectorAll('td')[10]?.textContent.trim(),
    }));
    if (!svg) return { figure: false, note: document.getElementById('no-learning') !== null, swatches };
    const marks = (sel) => [...svg.querySelectorAll(`${sel} > path`)];
    return {
      figure: true,
      lines: marks('g.mark-line.learning_line_marks').map((p) => p.getAttribute('stroke')),
      bands: marks('g.mark-area.learning_band_marks').length,
      dots: svg.querySelectorAll('g.mark-symbol.role-mark > path').length,
      swatches,
    };
  });
  if (learning.length === 0) {
    expect(!drawn.figure && drawn.note, 'learning_curves.json is empty but the page has no #no-learning note (or draws #fig-learning)');
    return;
  }
  if (!drawn.figure) { fail('missing figure #fig-learning'); return; }
  const series = new Map();
  for (const r of learning) {
    const key = `${r.config}/${r.split}`;
    const perSeed = series.get(key) ?? new Map();
    perSeed.set(r.seed, (perSeed.get(r.seed) ?? 0) + 1);
    series.set(key, perSeed);
  }
  const points = [...series.values()].reduce((a, perSeed) => a + Math.max(...perSeed.values()), 0);
  expect(drawn.lines.length === series.size, `#fig-learning: ${drawn.lines.length} lines, expected ${series.size} (one per configuration and split)`);
  expect(drawn.bands === series.size, `#fig-learning: ${drawn.bands} seed bands, expected ${series.size}`);
  expect(drawn.dots === points, `#fig-learning: ${drawn.dots} validation dots, expected ${points}`);
  expect(drawn.swatches.length === series.size, `table-learning: ${drawn.swatches.length} rows, expected ${series.size}`);
  checkPlateaus(drawn.swatches);
  // The lines take the configurations' page colours (the swatches of the table beside them).
  const hex = (c) => {
    const m = /rgb\((\d+), (\d+), (\d+)\)/.exec(c ?? '');
    return m ? '#' + m.slice(1).map((v) => Number(v).toString(16).padStart(2, '0')).join('') : (c ?? '').toLowerCase();
  };
  const want = [...new Set(drawn.swatches.map((s) => hex(s.colour)))].sort();
  const got = [...new Set(drawn.lines.map(hex))].sort();
  expect(JSON.stringify(want) === JSON.stringify(got), `#fig-learning: line colours ${got.join(' ')}, the configurations' ${want.join(' ')}`);
}

// The flattening column, recomputed from learning_curves.json: the k-th validations of the seeds pooled (mean
// success, mean step); the last 20 % starts at the pooled validation nearest to 80 % of the last one's step;
// "flattened" when it adds less than 0.03.
function checkPlateaus(rows) {
  const bySeries = new Map();
  for (const r of learning) {
    const key = `${r.config}/${r.split}`;
    if (!bySeries.has(key)) bySeries.set(key, new Map());
    const seeds = bySeries.get(key);
    if (!seeds.has(r.seed)) seeds.set(r.seed, []);
    seeds.get(r.seed).push(r);
  }
  for (const row of rows) {
    const seeds = [...(bySeries.get(`${row.config}/${row.split}`) ?? new Map()).values()].map((l) => l.sort((a, b) => a.step - b.step));
    const n = Math.max(0, ...seeds.map((l) => l.length));
    const pooled = [...Array(n).keys()].map((k) => {
      const at = seeds.filter((l) => l.length > k).map((l) => l[k]);
      return { step: at.reduce((a, r) => a + r.step, 0) / at.length, success: at.reduce((a, r) => a + r.success, 0) / at.length };
    });
    if (pooled.length < 2) {
      expect(row.curve === 'one validation', `table-learning ${row.config}/${row.split}: "${row.curve}" for a single validation`);
      continue;
    }
    const last = pooled[pooled.length - 1];
    let from = pooled[0];
    for (const p of pooled.slice(0, -1)) if (Math.abs(p.step - 0.8 * last.step) < Math.abs(from.step - 0.8 * last.step)) from = p;
    const gain = last.success - from.success;
    const shown = Number((row.gain ?? '').replace('−', '-').split(' pts')[0]);
    expect(Math.abs(shown - 100 * gain) < 0.051, `table-learning ${row.config}/${row.split}: last 20 % adds "${row.gain}", recomputed ${(100 * gain).toFixed(2)} pts`);
    expect(row.gain.includes(`from step ${Math.round(from.step)}`), `table-learning ${row.config}/${row.split}: "${row.gain}" should start from step ${Math.round(from.step)}`);
    const want = gain < 0.03 ? 'flattened' : 'still rising';
    expect(row.curve === want, `table-learning ${row.config}/${row.split}: curve "${row.curve}", recomputed "${want}" (gain ${gain.toFixed(4)})`);
  }
}

// The claims module's verdicts: per claim a badge of its verdict's class, symbol and text, each verdict its
// own colour and border; per test its figure, interval, P(improvement), seeds and episodes, and the one-seed note.
async function checkClaims(page) {
  const drawn = await page.evaluate(() => [...document.querySelectorAll('#table-claims tr[data-claim]')].map((tr) => ({
    id: tr.dataset.claim, first: tr.classList.contains('claim-first'), text: tr.textContent,
    badges: [...tr.querySelectorAll('.verdict')].map((v) => ({ cls: v.className, text: v.textContent, verdict: v.dataset.verdict })),
    oneSeed: tr.querySelectorAll('.one-seed').length,
  })));
  const tests = claims.flatMap((c) => c.tests.map((t, k) => ({ c, t, k })));
  expect(drawn.length === tests.length, `table-claims: ${drawn.length} test rows, expected ${tests.length} (one per test of a claim)`);
  const fixed = (v) => (v < 0 ? `−${Math.abs(v).toFixed(3)}` : `+${v.toFixed(3)}`);
  tests.forEach(({ c, t, k }, i) => {
    const row = drawn[i];
    if (!row) return;
    const where = `claim ${c.id}, test ${k + 1}`;
    expect(row.id === c.id && row.first === (k === 0), `${where}: row out of order (${row.id})`);
    const own = row.badges.filter((b) => b.cls.includes('verdict'));
    // The claim's verdict on its first row, and each test's own when the claim has several.
    const want = [...(k === 0 ? [c.verdict] : []), ...(c.tests.length > 1 ? [t.verdict] : [])];
    expect(JSON.stringify(own.map((b) => b.verdict)) === JSON.stringify(want), `${where}: verdicts drawn ${JSON.stringify(own.map((b) => b.verdict))}, expected ${JSON.stringify(want)}`);
    for (const [j, v] of want.entries()) {
      const b = own[j];
      if (!b) continue;
      expect(b.cls === `verdict ${BADGES[v][0]}` && b.text === BADGES[v][1], `${where}: verdict ${v} drawn as "${b.cls}|${b.text}"`);
    }
    if (t.verdict === 'not evaluated') {
      expect(row.text.includes(t.reason), `${where}: not evaluated without its reason`);
      return;
    }
    for (const part of [t.statement, fixed(t.value.point), fixed(t.value.ci[0]), fixed(t.value.ci[1]), `${t.seeds} training runs, ${t.episodes} episodes`]) {
      expect(row.text.includes(part), `${where}: ${JSON.stringify(part)} not shown`);
    }
    if (t.probability_of_improvement) expect(row.text.includes(t.probability_of_improvement.point.toFixed(2)), `${where}: P(improvement) not shown`);
    expect(row.oneSeed === (t.unit === 'episode' ? 1 : 0), `${where}: unit ${t.unit} but ${row.oneSeed} one-seed notes`);
  });
  // The four verdicts differ in colour and border, wherever they are drawn (the counts line has all four).
  const styles = await page.evaluate((classes) => classes.map((c) => {
    const el = document.querySelector(`#sec-claims .verdict.${c}`);
    if (!el) return null;
    const s = getComputedStyle(el);
    return `${s.backgroundColor}/${s.borderTopStyle}/${s.borderTopColor}`;
  }), Object.values(BADGES).map((b) => b[0]));
  expect(styles.every((x) => x !== null), `verdict badges missing: ${JSON.stringify(styles)}`);
  expect(new Set(styles).size === 4, `the four verdicts are not drawn distinctly: ${JSON.stringify(styles)}`);
}

// The aggregate table: one row per aggregates.json row; t* beside every f(t*); the one-seed note on episode units.
async function checkAggregates(page) {
  // Each figure is a run of cells from its "seeds, episodes" cell: mean, IQM and, for f(t*), t*.
  const got = await page.evaluate(() => [...document.querySelectorAll('#sec-aggregates td.behind')].map((td) => {
    const mean = td.nextElementSibling, iqm = mean?.nextElementSibling, next = iqm?.nextElementSibling;
    return {
      key: td.dataset.key, unit: td.dataset.unit, text: td.textContent, oneSeed: td.querySelectorAll('.one-seed').length,
      mean: mean?.textContent, iqm: iqm?.textContent, tStar: next?.classList.contains('tstar') ? next.textContent : null,
    };
  }));
  expect(got.length === aggregates.rows.length, `aggregate table: ${got.length} figures, expected ${aggregates.rows.length}`);
  const byKey = new Map(got.map((g) => [g.key, g]));
  for (const r of aggregates.rows) {
    const key = `${r.config}/${r.population}/${r.metric}`;
    const g = byKey.get(key);
    if (!g) { fail(`aggregate ${key} not shown`); continue; }
    expect(g.unit === r.unit && g.oneSeed === (r.unit === 'episode' ? 1 : 0), `aggregate ${key}: unit ${r.unit} drawn as ${g.unit}, ${g.oneSeed} one-seed notes`);
    expect(g.text.includes(String(r.episodes)), `aggregate ${key}: episodes ${r.episodes} not shown`);
    const show = (i) => (i.point === null ? '–' : `${i.point.toFixed(3)} [${i.ci[0].toFixed(3)}, ${i.ci[1].toFixed(3)}]`);
    expect(g.mean === show(r.mean) && g.iqm === show(r.iqm), `aggregate ${key}: mean "${g.mean}", IQM "${g.iqm}", expected "${show(r.mean)}", "${show(r.iqm)}"`);
    if (r.metric === 'f_t_star_m') expect(g.tStar !== null && /\d/.test(g.tStar), `aggregate ${key}: f(t*) without t* beside it`);
  }
}

// The persona section: both heatmaps with a cell per (row, column) showing the pooled figure, the row's own
// persona framed and no other; a table per scenario; the persona claims' verdicts; an overlay per scenario with
// references, every persona's demonstrations and every row's robot paths, all cells at one scale with equal aspect.
async function checkPersonas(page) {
  const got = await page.evaluate(() => ({
    section: document.getElementById('sec-personas') !== null,
    maps: Object.fromEntries(['fig-persona-side', 'fig-persona-ftstar'].map((id) => [id, [...document.querySelectorAll(`#${id} g.hm-cell`)].map((g) => ({
      row: g.dataset.row, column: g.dataset.column, value: g.dataset.value, diagonal: g.dataset.diagonal, framed: g.querySelector('rect.diagonal') !== null,
      text: g.textContent }))])),
    tables: [...document.querySelectorAll('#sec-personas table.personas')].map((t) => ({ scenario: t.dataset.scenario, text: t.textContent })),
    claims: [...document.querySelectorAll('#table-persona-claims tr[data-claim]')].map((tr) => ({ id: tr.dataset.claim,
      verdicts: [...tr.querySelectorAll('.verdict')].map((v) => `${v.className}|${v.textContent}`) })),
    overlays: [...document.querySelectorAll('#fig-persona-trajectories svg.persona-traj')].map((svg) => {
      const box = svg.getBoundingClientRect();
      return { scenario: svg.dataset.scenario, demos: [...svg.querySelectorAll('path.persona-demo')].map((p) => p.dataset.persona),
        robots: [...svg.querySelectorAll('path.robot')].map((p) => p.dataset.config), pxPerM: svg.dataset.pxPerM,
        extent: svg.dataset.extentM, w: box.width, h: box.height };
    }),
  }));
  if (!personas) {
    expect(!got.section, 'a persona section without persona_matrix.json');
    return;
  }
  const m = personas.matrix;
  expect(got.section, 'persona section missing');
  const own = (row) => (row === 'VAE-HA' ? 'paper' : row.startsWith('VAE-HA-') ? row.slice(7) : null);
  for (const [id, metric] of [['fig-persona-side', 'side_agreement'], ['fig-persona-ftstar', 'f_t_star_m']]) {
    const cells = got.maps[id];
    expect(cells.length === m.rows.length * m.columns.length, `${id}: ${cells.length} cells, expected ${m.rows.length} x ${m.columns.length}`);
    for (const g of cells) {
      const c = m.cells.find((x) => x.row === g.row && x.column === g.column && x.scenario === null && x.metric === metric);
      const where = `${id} ${g.row} vs ${g.column}`;
      if (!c) { fail(`${where}: drawn without a pooled cell`); continue; }
      expect(Math.abs(Number(g.value) - c.mean.point) < 1e-6, `${where}: value ${g.value}, the file says ${c.mean.point}`);
      const shown = metric === 'side_agreement' ? `${(100 * c.mean.point).toFixed(1)} %` : `${c.mean.point.toFixed(3)} m`;
      expect(g.text.includes(shown), `${where}: "${g.text}" does not print ${shown}`);
      const lo = metric === 'side_agreement' ? (100 * c.mean.ci[0]).toFixed(1) : c.mean.ci[0].toFixed(3);
      expect(g.text.includes(`[${lo}, `), `${where}: "${g.text}" does not print the interval from ${lo}`);
      const diagonal = own(g.row) === g.column;
      expect(g.framed === diagonal && g.diagonal === String(diagonal), `${where}: framed ${g.framed}, but ${diagonal ? 'it is' : 'it is not'} the row's own persona`);
    }
  }
  expect(JSON.stringify(got.tables.map((t) => t.scenario)) === JSON.stringify(m.scenarios), `persona tables for ${got.tables.map((t) => t.scenario)}, expected ${m.scenarios}`);
  for (const t of got.tables) {
    for (const r of m.references.filter((x) => x.scenario === t.scenario)) {
      const word = r.side === 'not_passed' ? 'not passed' : r.side;
      expect(t.text.includes(`${word} ×`), `persona table ${t.scenario}: demonstrated side ${word} (${r.persona}) not shown`);
    }
    for (const row of m.rows) expect(t.text.includes(row), `persona table ${t.scenario}: row ${row} missing`);
  }
  const BADGE = { supported: 'verdict supported|✔ supported', contradicted: 'verdict contradicted|✘ contradicted',
    inconclusive: 'verdict inconclusive|? inconclusive', 'not evaluated': 'verdict not-evaluated|– not evaluated' };
  const tests = personas.claims.claims.flatMap((c) => c.tests.map((t, k) => ({ c, t, k })));
  expect(got.claims.length === tests.length, `table-persona-claims: ${got.claims.length} rows, expected ${tests.length}`);
  tests.forEach(({ c, t, k }, i) => {
    const want = [...(k === 0 ? [BADGE[c.verdict]] : []), ...(c.tests.length > 1 ? [BADGE[t.verdict]] : [])];
    expect(JSON.stringify(got.claims[i]?.verdicts) === JSON.stringify(want), `persona claim ${c.id}: drawn ${JSON.stringify(got.claims[i]?.verdicts)}, expected ${JSON.stringify(want)}`);
  });
  const withRefs = m.scenarios.filter((sc) => m.references.some((r) => r.scenario === sc));
  expect(JSON.stringify(got.overlays.map((o) => o.scenario)) === JSON.stringify(withRefs), `persona overlays for ${got.overlays.map((o) => o.scenario)}, expected ${withRefs}`);
  for (const o of got.overlays) {
    const refs = m.references.filter((r) => r.scenario === o.scenario).map((r) => r.persona).sort();
    expect(JSON.stringify([...o.demos].sort()) === JSON.stringify(refs), `persona overlay ${o.scenario}: demonstrations of ${o.demos}, expected ${refs}`);
    const robots = traj.scenarios.filter((e) => e.scenario === o.scenario && m.rows.includes(e.config))
      .flatMap((e) => e.episodes.filter((ep) => ep.robot.length >= 2).map(() => e.config)).sort();
    expect(JSON.stringify([...o.robots].sort()) === JSON.stringify(robots), `persona overlay ${o.scenario}: ${o.robots.length} robot paths, expected ${robots.length}`);
    expect(o.pxPerM === got.overlays[0].pxPerM, `persona overlay ${o.scenario}: ${o.pxPerM} px/m, the first ${got.overlays[0].pxPerM}`);
    const [wM, hM] = o.extent.split(' ').map(Number);
    expect(Math.abs(o.w / wM - o.h / hM) < 0.02 * (o.w / wM), `persona overlay ${o.scenario}: unequal aspect (${(o.w / wM).toFixed(2)} vs ${(o.h / hM).toFixed(2)} px/m)`);
  }
}

if (failures.length) {
  for (const f of failures) process.stderr.write(`check-page: FAIL ${f}\n`);
  process.stderr.write(`check-page: ${failures.length} failures\n`);
  process.exit(1);
}
process.stdout.write(`check-page: index.html passed every check; screenshot ${screenshot}\n`);
