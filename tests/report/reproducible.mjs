#!/usr/bin/env node
// Same seed, same bytes: the fixture generator and the renderer each run twice
// into fresh folders and every file must match; a different seed must change
// the fixture (so the comparison could fail at all).
// node tests/report/reproducible.mjs MAKE_FIXTURE_MJS RENDER_MJS WORK_DIR
import { spawnSync } from 'node:child_process';
import { mkdirSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { join } from 'node:path';

const [fixture, render, workDir] = process.argv.slice(2);
if (!workDir) {
  process.stderr.write('usage: node reproducible.mjs MAKE_FIXTURE_MJS RENDER_MJS WORK_DIR\n');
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

for (const k of ['a', 'b']) node(fixture, join(workDir, `fixture-${k}`), '7');
node(fixture, join(workDir, 'fixture-other-seed'), '8');
if (failures.length === 0) {
  same(join(workDir, 'fixture-a'), join(workDir, 'fixture-b'), 'fixture');
  const t7 = readFileSync(join(workDir, 'fixture-a', 'trajectories.json'));
  const t8 = readFileSync(join(workDir, 'fixture-other-seed', 'trajectories.json'));
  if (t7.equals(t8)) failures.push('fixture: seeds 7 and 8 give the same trajectories');
  for (const k of ['a', 'b']) node(render, join(workDir, 'fixture-a'), join(workDir, `report-${k}`));
  if (failures.length === 0 && !same(join(workDir, 'report-a'), join(workDir, 'report-b'), 'report')) {
    failures.push('report: no files compared');
  }
}
if (failures.length) {
  for (const f of failures) process.stderr.write(`reproducible: FAIL ${f}\n`);
  process.exit(1);
}
process.stdout.write(`reproducible: fixture and report are byte-identical across runs (${files(join(workDir, 'report-a')).length} report files)\n`);
