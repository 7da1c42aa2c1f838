#!/usr/bin/env node
// check-page.mjs must fail on a page with a broken claims or aggregate section,
// without per-seed dots, with a learning curve's verdict flipped or the summed
// job time wrong: each break below is made on a copy of a rendered report, and
// check-page must exit 1 naming what is wrong.
// node tests/report/check-page-breaks.mjs ANALYSIS_DIR REPORT_DIR WORK_DIR
import { spawnSync } from 'node:child_process';
import { cpSync, mkdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { dirname, join } from 'node:path';
import { fileURLToPath } from 'node:url';

const [analysisDir, reportDir, workDir] = process.argv.slice(2);
if (!workDir) {
  process.stderr.write('usage: node check-page-breaks.mjs ANALYSIS_DIR REPORT_DIR WORK_DIR\n');
  process.exit(2);
}
const checkPage = join(dirname(fileURLToPath(import.meta.url)), 'check-page.mjs');
rmSync(workDir, { recursive: true, force: true });
mkdirSync(workDir, { recursive: true });

const section = (html, id) => {
  const start = html.indexOf(`<section id="${id}"`);
  return [start, html.indexOf('</section>', start) + '</section>'.length];
};
const breaks = [
  {
    name: 'a supported verdict drawn as contradicted',
    expect: 'drawn',
    edit: (html) => html.replace('<span class="verdict supported" data-verdict="supported">✔ supported</span></td>',
      '<span class="verdict contradicted" data-verdict="supported">✘ contradicted</span></td>'),
  },
  {
    name: 'no per-seed dots on Fig. 6',
    expect: '#fig-rates: 0 per-seed dots',
    // Vega names the seed dots' mark group; renamed, they are no seed dots.
    edit: (html) => {
      const [a, b] = section(html, 'sec-rates');
      return html.slice(0, a) + html.slice(a, b).replace(/seed_dots_\d+_marks/g, 'other_marks') + html.slice(b);
    },
  },
  {
    name: 'no per-seed dots on Fig. 7',
    expect: '#fig-ftstar: 0 per-seed dots',
    edit: (html) => {
      const start = html.indexOf('<figure id="fig-ftstar">');
      const end = html.indexOf('</figure>', start);
      return html.slice(0, start) + html.slice(start, end).replace(/seed_dots_marks/g, 'other_marks') + html.slice(end);
    },
  },
  {
    name: 'the aggregate section missing',
    expect: 'aggregate table: 0 figures',
    edit: (html) => { const [a, b] = section(html, 'sec-aggregates'); return html.slice(0, a) + html.slice(b); },
  },
  {
    name: 'a learning curve\'s verdict flipped',
    expect: 'recomputed',
    edit: (html) => {
      const [a, b] = section(html, 'sec-learning');
      const flipped = html.slice(a, b).replace(/<td class="t plateau (flat|rising)">(flattened|still rising)<\/td>/,
        (m, cls, text) => `<td class="t plateau ${cls}">${text === 'flattened' ? 'still rising' : 'flattened'}</td>`);
      return html.slice(0, a) + flipped + html.slice(b);
    },
  },
  {
    name: 'the summed job time an hour off',
    expect: 'summed job time reads',
    // Whatever the fixture's sum, adding an hour's field changes it by 3600 s.
    edit: (html) => html.replace(/(<th scope="row">summed job time<\/th><td>)(?:(\d+) h )?/,
      (m, head, h) => `${head}${Number(h ?? 0) + 1} h `),
  },
  {
    name: 'the one-seed note missing',
    expect: 'one-seed notes',
    edit: (html) => html.replace('<span class="one-seed">one seed: interval over episodes</span>', 'one seed'),
    onlyIf: (html) => html.includes('<span class="one-seed">one seed: interval over episodes</span>'),
  },
];

const failures = [];
const html = readFileSync(join(reportDir, 'index.html'), 'utf8');
for (const [k, b] of breaks.entries()) {
  if (b.onlyIf && !b.onlyIf(html)) continue;
  const broken = b.edit(html);
  if (broken === html) { failures.push(`${b.name}: the edit changed nothing (the page's markup moved?)`); continue; }
  const dir = join(workDir, `break${k}`);
  cpSync(reportDir, dir, { recursive: true });
  writeFileSync(join(dir, 'index.html'), broken);
  const r = spawnSync(process.execPath, [checkPage, analysisDir, dir, join(dir, 'shot.png')], { encoding: 'utf8' });
  if (r.status !== 1) failures.push(`${b.name}: check-page exit ${r.status}, expected 1`);
  else if (!r.stderr.includes(b.expect)) failures.push(`${b.name}: check-page failed without ${JSON.stringify(b.expect)}: ${r.stderr.trim().slice(0, 400)}`);
  else process.stdout.write(`${b.name}: caught\n`);
}
if (failures.length) {
  for (const f of failures) process.stderr.write(`check-page-breaks: FAIL ${f}\n`);
  process.exit(1);
}
process.stdout.write('check-page-breaks: check-page caught every break\n');
