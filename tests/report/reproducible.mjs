#!/usr/bin/env node
// Same seed, same bytes: the fixture generator and the renderer run again into
// fresh folders and every file must match the first run's (ANALYSIS_DIR, made
// with seed 1, and REPORT_DIR); a different seed must change the fixture, so
// the comparison could fail at all.
// node tests/report/reproducible.mjs MAKE_FIXTURE_MJS RENDER_MJS ANALYSIS_DIR REPORT_DIR WORK_DIR
import { spawnSync } from 'node:child_process';
import { mkdirSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { join } from 'node:path';

const [fixture, render, analysisDir, reportDir, workDir] = process.argv.slice(2);
if (!workDir) {
  process.stderr.write('usage: node reproducible.mjs MAKE_FIXTURE_MJS RENDER_MJS ANALYSIS_DIR REPORT_DIR WORK_DIR\n');
  process.exit(2);
}
rmSync(workDir, { recursive: true, force: true });
mkdirSync(workDir, { recursive: true });

const failures = [];
const node = (...args) => {
  const r = spawnSync(process.execPath, args, { encoding: 'utf8' });
  if (r.status !== 0) failures.push(`node ${args.join(' ')}: exit ${r.status}: ${r.stderr.trim()}`);
};
const files = (dir) => readdirSync(dir, { recursive: true }).filter((f) => statSync(join(dir, f)).isFile()).sort();
const same = (a, b, what) => {
  const fa = files(a), fb = files(b);
  if (JSON.stringify(fa) !== JSON.stringify(fb)) { failures.push(`${what}: file lists differ: ${fa} vs ${fb}`); return false; }
  for (const f of fa) {
    if (!readFileSync(join(a, f)).equals(readFileSync(join(b, f)))) { failures.push(`${what}: ${f} differs between runs`); return false; }
  }
  return fa.length > 0;
};

node(fixture, join(workDir, 'fixture'), '1');
node(fixture, join(workDir, 'fixture-other-seed'), '2');
if (failures.length === 0) {
  same(analysisDir, join(workDir, 'fixture'), 'fixture');
  const t1 = readFileSync(join(workDir, 'fixture', 'trajectories.json'));
  const t2 = readFileSync(join(workDir, 'fixture-other-seed', 'trajectories.json'));
  if (t1.equals(t2)) failures.push('fixture: seeds 1 and 2 give the same trajectories');
  node(render, analysisDir, join(workDir, 'report'));
  if (failures.length === 0 && !same(reportDir, join(workDir, 'report'), 'report')) failures.push('report: no files compared');
}
if (failures.length) {
  for (const f of failures) process.stderr.write(`reproducible: FAIL ${f}\n`);
  process.exit(1);
}
process.stdout.write(`reproducible: fixture and report are byte-identical across runs (${files(join(workDir, 'report')).length} report files)\n`);
