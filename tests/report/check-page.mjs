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
const claims = input('claims.json');
const social = input('social.json');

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
  for (const t of ['rates', 'rates_summary', 'frechet', 'frechet_summary', 'social', 'social_summary', 'claims']) {
    expect(counts.links.includes(`tables/${t}.csv`) && counts.links.includes(`tables/${t}.json`), `no links to tables/${t}.csv and .json`);
  }

  const header = await page.textContent('#run-facts').catch(() => null);
  expect(header !== null, 'no run facts header #run-facts');
  for (const v of [run.manifest, run.manifest_hash, String(run.seed), run.code_version]) {
    expect(header?.includes(v), `run facts header lacks ${JSON.stringify(v)}`);
  }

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
    return {
      rect: items('mark-rect').length, symbol: items('mark-symbol').length, text: items('mark-text').map((t) => t.textContent),
      rule: items('mark-rule').length, box: svg.getBoundingClientRect().width,
    };
  }, id);

  // Fig. 6: three segments per pooled (config, behaviour) row, and the pooled success printed.
  const groups = (mode) => ['all', (mode === 'random' || (mode >= 1 && mode <= 4)) ? 'random' : 'demo'];
  const pooled = new Map();
  for (const r of rates) {
    for (const g of groups(r.human_mode)) {
      const key = `${r.config}/${g}`;
      const p = pooled.get(key) ?? { n: 0, k: 0 };
      p.n += r.episodes; p.k += Math.round(r.success * r.episodes);
      pooled.set(key, p);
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
  }
  // Fig. 7: one dot per episode, and box plots.
  for (const id of ['fig-tstar', 'fig-ftstar']) {
    const m = await vegaMarks(id);
    if (!m) { fail(`missing figure #${id}`); continue; }
    // Every episode once in its scenario's panel and once in the all-scenarios panel.
    const scenarioCount = new Set(frechet.map((r) => r.scenario)).size;
    const dots = scenarioCount > 1 ? 2 * frechet.length : frechet.length;
    expect(m.symbol === dots, `#${id}: ${m.symbol} episode dots, expected ${dots}`);
    const cells = new Set(frechet.map((r) => `${r.scenario}/${r.config}`)).size;
    expect(m.rect >= cells, `#${id}: ${m.rect} boxes, expected at least ${cells}`);
  }

  // Tables.
  const rows = await page.evaluate(() => Object.fromEntries(
    ['table-rates', 'table-rates-all', 'table-social-all', 'table-claims', 'table-frechet']
      .map((id) => [id, document.querySelectorAll(`#${id} tr`).length])));
  expect(rows['table-rates'] === pooled.size + 1, `table-rates: ${rows['table-rates']} rows`);
  expect(rows['table-rates-all'] === rates.length + 1, `table-rates-all: ${rows['table-rates-all']} rows`);
  expect(rows['table-social-all'] === social.length + 1, `table-social-all: ${rows['table-social-all']} rows`);
  expect(rows['table-claims'] === claims.length + 1, `table-claims: ${rows['table-claims']} rows`);
  const fCells = new Set(frechet.map((r) => `${r.scenario}/${r.config}`)).size + new Set(frechet.map((r) => r.config)).size;
  expect(rows['table-frechet'] === fCells + 1, `table-frechet: ${rows['table-frechet']} rows`);
  const verdicts = await page.evaluate(() => [...document.querySelectorAll('#table-claims .verdict')].map((v) => `${v.className}|${v.textContent}`));
  const want = claims.map((c) => (c.holds === true ? 'verdict holds|✔ holds' : c.holds === false ? 'verdict fails|✘ does not hold' : 'verdict unknown|– not evaluated'));
  expect(JSON.stringify(verdicts) === JSON.stringify(want), `claims verdicts ${JSON.stringify(verdicts)}`);
  const colours = await page.evaluate(() => Object.fromEntries(['holds', 'fails', 'unknown'].map((c) => {
    const el = document.querySelector(`#table-claims .verdict.${c}`);
    return [c, el ? getComputedStyle(el).backgroundColor : null];
  })));
  const present = new Set(want.map((w) => w.split('|')[0].split(' ')[1]));
  const distinct = new Set([...present].map((c) => colours[c]));
  expect(distinct.size === present.size, `claim verdicts do not differ in colour: ${JSON.stringify(colours)}`);

  // Fonts: the text of the header, a table and a Vega axis label is drawn with a real font face.
  const cdp = await browser.newCDPSession(page);
  await cdp.send('DOM.enable');
  await cdp.send('CSS.enable');
  const { root } = await cdp.send('DOM.getDocument', { depth: -1 });
  for (const selector of ['#run-facts h1', '#table-claims .verdict', '#fig-rates svg g.mark-text text', '#fig-tstar svg .role-axis-label text', 'svg.traj text.furniture-name']) {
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

if (failures.length) {
  for (const f of failures) process.stderr.write(`check-page: FAIL ${f}\n`);
  process.stderr.write(`check-page: ${failures.length} failures\n`);
  process.exit(1);
}
process.stdout.write(`check-page: index.html passed every check; screenshot ${screenshot}\n`);
