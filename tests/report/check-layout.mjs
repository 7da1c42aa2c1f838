#!/usr/bin/env node
// The report's figures as a reader sees them, in headless Chromium at a wide and
// a narrow window:
// - every trajectory cell at one scale: metres per pixel from its drawn box and
//   its extent in metres, equal within each scenario's row and over the grid;
// - one colour per configuration, the same in every figure and table, no two alike;
// - every configuration name drawn whole: no ellipsis, nothing outside its cell
//   or its figure, each name in full on the charts' axes.
// Each probe is then run on a page broken on purpose (a shrunk cell, a repeated
// colour, a cut name); a probe that misses the break fails the test.
// node tests/report/check-layout.mjs ANALYSIS_DIR REPORT_DIR SCREENSHOT.png [CHROMIUM]
import { mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';
import { chromium } from 'playwright-core';

const [analysisDir, reportDir, screenshot, executable = process.env.PERNAV_CHROMIUM ?? '/usr/bin/chromium'] = process.argv.slice(2);
if (!screenshot) {
  process.stderr.write('usage: node check-layout.mjs ANALYSIS_DIR REPORT_DIR SCREENSHOT.png [CHROMIUM]\n');
  process.exit(2);
}
const input = (f) => JSON.parse(readFileSync(join(analysisDir, f), 'utf8'));
const traj = input('trajectories.json');
const configsOf = (rows) => [...new Set(rows.map((r) => r.config))];
const slug = (s) => String(s).toLowerCase().replace(/[^a-z0-9]+/g, '-').replace(/^-|-$/g, '');

const cells = traj.scenarios.map((e) => ({ id: `traj-${slug(e.scenario)}-${slug(e.config)}`, scenario: e.scenario }));
// Where each configuration must show its colour, and which charts must name it on an axis.
const frechetConfigs = configsOf(input('frechet.json'));
const colourPlaces = {
  'fig-trajectories': configsOf(traj.scenarios),
  'fig-rates': configsOf(input('rates.json')),
  'table-rates': configsOf(input('rates.json')),
  'fig-tstar': frechetConfigs,
  'fig-ftstar': frechetConfigs,
  'table-frechet': frechetConfigs,
  'table-social': configsOf(input('social.json')),
};
const axisNames = { 'fig-rates': colourPlaces['fig-rates'], 'fig-tstar': frechetConfigs, 'fig-ftstar': frechetConfigs };

// Runs in the page. Metres per pixel of every cell, from its box on screen.
function probeScale(expected) {
  const out = [];
  const drawn = [];
  for (const { id, scenario } of expected) {
    const svg = document.getElementById(id);
    if (!svg) { out.push(`missing trajectory cell #${id}`); continue; }
    const [wM, hM] = svg.getAttribute('data-extent-m').split(' ').map(Number);
    const box = svg.getBoundingClientRect();
    drawn.push({ id, scenario, x: wM / box.width, y: hM / box.height });
  }
  const differs = (a, b) => Math.abs(a / b - 1) > 0.005;
  const fmt = (v) => `${(1000 * v).toFixed(2)} mm/px`;
  for (const c of drawn) {
    if (differs(c.x, c.y)) out.push(`#${c.id}: ${fmt(c.x)} across but ${fmt(c.y)} down`);
  }
  for (const scenario of new Set(drawn.map((c) => c.scenario))) {
    const row = drawn.filter((c) => c.scenario === scenario);
    for (const c of row.slice(1)) {
      if (differs(c.x, row[0].x)) out.push(`row ${scenario}: #${c.id} at ${fmt(c.x)} but #${row[0].id} at ${fmt(row[0].x)}`);
    }
  }
  const rowFirsts = [...new Set(drawn.map((c) => c.scenario))].map((s) => drawn.find((c) => c.scenario === s));
  for (const c of rowFirsts.slice(1)) {
    if (differs(c.x, rowFirsts[0].x)) out.push(`grid: row ${c.scenario} at ${fmt(c.x)} but row ${rowFirsts[0].scenario} at ${fmt(rowFirsts[0].x)}`);
  }
  return out;
}

// Runs in the page. The colour each place gives each configuration.
function probeColours(places) {
  const out = [];
  const seen = new Map();
  const add = (config, colour, place) => {
    if (!seen.has(config)) seen.set(config, new Map());
    const m = seen.get(config);
    if (!m.has(colour)) m.set(colour, new Set());
    m.get(colour).add(place);
  };
  const probe = document.createElement('span');
  document.body.append(probe);
  const norm = (c) => { probe.style.color = ''; probe.style.color = c; return getComputedStyle(probe).color; };
  for (const el of document.querySelectorAll('.config[data-config]')) {
    const swatch = el.querySelector('.swatch');
    const place = el.closest('figure[id], table[id]')?.id ?? 'page';
    add(el.dataset.config, swatch ? norm(getComputedStyle(swatch).backgroundColor) : 'none', place);
  }
  for (const [fig, role] of [['fig-rates', 'square'], ['fig-tstar', 'box'], ['fig-ftstar', 'box']]) {
    for (const mark of document.querySelectorAll(`#${fig} path[aria-roledescription="${role}"][aria-label*="config: "]`)) {
      const config = /(?:^|; )config: (.*?)(?:; |$)/.exec(mark.getAttribute('aria-label'))?.[1];
      add(config, norm(mark.getAttribute('fill')), fig);
    }
  }
  probe.remove();
  for (const [place, configs] of Object.entries(places)) {
    for (const c of configs) {
      if (![...(seen.get(c)?.values() ?? [])].some((p) => p.has(place))) out.push(`${c} has no colour in #${place}`);
    }
  }
  const owners = new Map();
  for (const [config, colours] of seen) {
    if (colours.size > 1) {
      out.push(`${config} has ${colours.size} colours: ${[...colours].map(([c, p]) => `${c} in ${[...p].join(', ')}`).join('; ')}`);
    }
    for (const c of colours.keys()) owners.set(c, [...(owners.get(c) ?? []), config]);
  }
  for (const [colour, configs] of owners) {
    if (configs.length > 1) out.push(`${configs.join(' and ')} share the colour ${colour}`);
  }
  return out;
}

// Runs in the page. Names whole and inside what shows them.
function probeNames(axisNames) {
  const out = [];
  // The folded tables too, as a reader who opens them sees them.
  for (const d of document.querySelectorAll('details')) d.open = true;
  const inside = (r, b) => r.left >= b.left - 0.5 && r.right <= b.right + 0.5 && r.top >= b.top - 0.5 && r.bottom <= b.bottom + 0.5;
  for (const el of document.querySelectorAll('.config[data-config]')) {
    const name = el.dataset.config;
    const cell = el.closest('th, td');
    const where = `${name} in #${el.closest('[id]')?.id}`;
    if (el.textContent !== name) out.push(`${where} reads "${el.textContent}"`);
    if (!cell) continue;
    const box = cell.getBoundingClientRect();
    if ([...el.getClientRects()].some((r) => !inside(r, box))) out.push(`${where} runs outside its cell`);
    if (cell.scrollWidth > cell.clientWidth + 1) out.push(`${where}: its cell overflows (${cell.scrollWidth} > ${cell.clientWidth} px)`);
  }
  for (const svg of document.querySelectorAll('figure svg')) {
    const box = svg.getBoundingClientRect();
    const id = svg.id || svg.closest('[id]')?.id;
    for (const t of svg.querySelectorAll('text')) {
      const s = t.textContent;
      if (!s.trim()) continue;
      if (s.includes('…')) out.push(`"${s}" in #${id} is cut with an ellipsis`);
      const r = t.getBoundingClientRect();
      if (!inside(r, box)) {
        out.push(`"${s}" in #${id} runs past the figure's edge (text ${r.left.toFixed(0)}..${r.right.toFixed(0)} x ${r.top.toFixed(0)}..${r.bottom.toFixed(0)}, svg ${box.left.toFixed(0)}..${box.right.toFixed(0)} x ${box.top.toFixed(0)}..${box.bottom.toFixed(0)})`);
      }
    }
  }
  for (const [fig, names] of Object.entries(axisNames)) {
    const texts = new Set([...document.querySelectorAll(`#${fig} svg text`)].map((t) => t.textContent));
    for (const n of names) if (!texts.has(n)) out.push(`#${fig}: no label reads "${n}" in full`);
  }
  return out;
}

// The page broken on purpose, one way per probe.
const BREAKS = [
  {
    probe: 'scale', what: 'one trajectory cell drawn at 80 % width',
    apply: () => { const s = document.querySelector('svg.traj'); s.style.width = `${0.8 * s.getBoundingClientRect().width}px`; s.style.height = 'auto'; },
  },
  {
    probe: 'colours', what: "the second configuration's swatch in the first one's colour",
    apply: () => {
      const sw = [...document.querySelectorAll('#fig-trajectories .config .swatch')];
      sw[1].style.background = getComputedStyle(sw[0]).backgroundColor;
    },
  },
  {
    probe: 'names', what: 'a column header too narrow for its name',
    apply: () => {
      const th = document.querySelector('#fig-trajectories th.col');
      Object.assign(th.style, { whiteSpace: 'nowrap', overflow: 'hidden', width: '30px', maxWidth: '30px' });
      document.querySelectorAll('#fig-trajectories svg.traj').forEach((s) => { s.style.width = '30px'; s.style.height = 'auto'; });
    },
  },
  {
    probe: 'names', what: 'an axis label cut with an ellipsis',
    apply: () => {
      const label = [...document.querySelectorAll('#fig-rates svg text')].find((t) => t.textContent.startsWith('VAE') || t.textContent.length > 5);
      label.textContent = `${label.textContent.slice(0, 3)}…`;
    },
  },
];

const failures = [];
const profile = mkdtempSync(join(tmpdir(), 'pernav-layout-chromium-'));
const browser = await chromium.launchPersistentContext(profile, {
  executablePath: executable, headless: true, chromiumSandbox: false,
  args: ['--disable-gpu', '--disable-quic', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
  viewport: { width: 1600, height: 1000 },
});
const url = pathToFileURL(resolve(reportDir, 'index.html')).href;
const probes = {
  scale: (page) => page.evaluate(probeScale, cells),
  colours: (page) => page.evaluate(probeColours, colourPlaces),
  names: (page) => page.evaluate(probeNames, axisNames),
};
try {
  const page = browser.pages()[0] ?? await browser.newPage();
  for (const width of [1600, 1000]) {
    await page.setViewportSize({ width, height: 1000 });
    await page.goto(url, { waitUntil: 'load' });
    for (const [name, run] of Object.entries(probes)) {
      for (const f of await run(page)) failures.push(`${width} px window, ${name}: ${f}`);
    }
    if (width === 1600) await page.locator('#fig-trajectories').screenshot({ path: screenshot });
  }
  await page.setViewportSize({ width: 1600, height: 1000 });
  for (const b of BREAKS) {
    await page.goto(url, { waitUntil: 'load' });
    try {
      await page.evaluate(b.apply);
    } catch (e) {
      failures.push(`could not break the page (${b.what}): ${e.message.split('\n')[0]}`);
      continue;
    }
    if ((await probes[b.probe](page)).length === 0) failures.push(`the ${b.probe} probe is blind: it passed ${b.what}`);
  }
} finally {
  await browser.close();
  rmSync(profile, { recursive: true, force: true });
}

if (failures.length) {
  for (const f of failures) process.stderr.write(`check-layout: FAIL ${f}\n`);
  process.stderr.write(`check-layout: ${failures.length} failures\n`);
  process.exit(1);
}
process.stdout.write(`check-layout: ${cells.length} trajectory cells at one scale, ${Object.keys(colourPlaces).length} places coloured alike, every name whole; each probe caught its break; screenshot ${screenshot}\n`);
