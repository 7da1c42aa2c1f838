#!/usr/bin/env node
// Bad analysis input must stop the renderer with exit code 1 and a message
// naming the file and the field, and leave no index.html (nor any other file)
// behind; an index.html from an earlier run must stay as it was.
// Every case runs through renderReport in this process (cheap); the cases
// marked `cli` also run the command line, for its exit code and stderr line.
// node tests/report/malformed.mjs RENDER_MJS ANALYSIS_DIR WORK_DIR
import { spawnSync } from 'node:child_process';
import { cpSync, existsSync, mkdirSync, readdirSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { join, resolve } from 'node:path';
import { pathToFileURL } from 'node:url';

const [render, analysisDir, workDir] = process.argv.slice(2);
if (!workDir) {
  process.stderr.write('usage: node malformed.mjs RENDER_MJS ANALYSIS_DIR WORK_DIR\n');
  process.exit(2);
}
const { renderReport } = await import(pathToFileURL(resolve(render)).href);
rmSync(workDir, { recursive: true, force: true });
mkdirSync(workDir, { recursive: true });

const load = (dir, f) => JSON.parse(readFileSync(join(dir, f), 'utf8'));
const save = (dir, f, v) => writeFileSync(join(dir, f), typeof v === 'string' ? v : JSON.stringify(v));

const cases = [
  { name: 'missing file', cli: true, expect: ['social.json', 'missing'], mutate: (d) => rmSync(join(d, 'social.json')) },
  {
    name: 'wrong type', cli: true, expect: ['rates.json', '[3].success', 'finite number'],
    mutate: (d) => { const r = load(d, 'rates.json'); r[3].success = 'high'; save(d, 'rates.json', r); },
  },
  {
    name: 'missing field', expect: ['frechet.json', '[0].t_star', 'missing'],
    mutate: (d) => { const r = load(d, 'frechet.json'); delete r[0].t_star; save(d, 'frechet.json', r); },
  },
  {
    name: 'rate outside its interval', expect: ['rates.json', '[5].collision_ci', 'does not contain'],
    mutate: (d) => {
      const r = load(d, 'rates.json');
      r[5].collision_ci = [Math.min(0.99, r[5].collision + 0.2), 1];
      save(d, 'rates.json', r);
    },
  },
  {
    name: 'in-view flags not one per robot point', expect: ['trajectories.json', 'scenarios[2].episodes[1].human_in_view', 'one per robot point'],
    mutate: (d) => {
      const t = load(d, 'trajectories.json');
      t.scenarios[2].episodes[1].human_in_view.pop();
      save(d, 'trajectories.json', t);
    },
  },
  {
    name: 'bad point', expect: ['trajectories.json', 'scenarios[0].scene.furniture[1].polygon[2]', 'point'],
    mutate: (d) => {
      const t = load(d, 'trajectories.json');
      t.scenarios[0].scene.furniture[1].polygon[2] = [1.0];
      save(d, 'trajectories.json', t);
    },
  },
  {
    name: 'unknown enum value', expect: ['run.json', 'frechet', '"hausdorff"'],
    mutate: (d) => { const r = load(d, 'run.json'); r.frechet = 'hausdorff'; save(d, 'run.json', r); },
  },
  {
    name: 'departure without the paper\'s value', expect: ['run.json', 'departures[0].paper', 'missing'],
    mutate: (d) => { const r = load(d, 'run.json'); delete r.departures[0].paper; save(d, 'run.json', r); },
  },
  {
    name: 'search page whose existence is a word', expect: ['run.json', 'search_page.exists', '"yes"'],
    mutate: (d) => { const r = load(d, 'run.json'); r.search_page = { href: 'x.html', exists: 'yes' }; save(d, 'run.json', r); },
  },
  {
    name: 'f(t*) above the full distance', expect: ['frechet.json', '[7].f_t_star_m', 'exceeds'],
    mutate: (d) => { const r = load(d, 'frechet.json'); r[7].f_t_star_m = r[7].frechet_m + 0.5; save(d, 'frechet.json', r); },
  },
  {
    name: 'old claims format (a list)', expect: ['claims.json', 'old claims format'],
    mutate: (d) => save(d, 'claims.json', [{ claim: 'c', paper: 'p', ours: 'o', holds: null }]),
  },
  {
    name: 'unknown verdict', cli: true, expect: ['claims.json', 'claims[0].verdict', 'expected one of'],
    mutate: (d) => { const r = load(d, 'claims.json'); r.claims[0].verdict = 'holds'; save(d, 'claims.json', r); },
  },
  {
    // An interval that spans its boundary is inconclusive, whatever the file says.
    name: 'verdict the interval does not give', expect: ['claims.json', '.tests[0].verdict', 'gives "inconclusive"'],
    mutate: (d) => {
      const r = load(d, 'claims.json');
      const c = r.claims.find((x) => x.tests.length === 1 && x.tests[0].verdict === 'inconclusive');
      Object.assign(c, { verdict: 'supported', holds: true });
      c.tests[0].verdict = 'supported';
      save(d, 'claims.json', r);
    },
  },
  {
    name: "claim verdict not its tests' conjunction", expect: ['claims.json', '.verdict', 'its tests give'],
    mutate: (d) => {
      const r = load(d, 'claims.json');
      const c = r.claims.find((x) => x.tests.length > 1);
      Object.assign(c, { verdict: 'inconclusive', holds: null });
      c.tests[1] = { ...c.tests[1], verdict: 'not evaluated', reason: 'no episodes', summary: 'not evaluated: no episodes' };
      save(d, 'claims.json', r);
    },
  },
  {
    name: 'holds not matching the verdict', expect: ['claims.json', 'claims[0].holds', 'does not match'],
    mutate: (d) => { const r = load(d, 'claims.json'); r.claims[0].holds = !r.claims[0].holds; save(d, 'claims.json', r); },
  },
  {
    name: 'duplicate claim id', expect: ['claims.json', 'claims[1].id', 'second claim'],
    mutate: (d) => { const r = load(d, 'claims.json'); r.claims[1].id = r.claims[0].id; save(d, 'claims.json', r); },
  },
  {
    name: 'interval without bounds', expect: ['claims.json', 'claims[0].tests[0].value.ci', 'interval'],
    mutate: (d) => { const r = load(d, 'claims.json'); r.claims[0].tests[0].value.ci = [0.1]; save(d, 'claims.json', r); },
  },
  {
    name: 'missing aggregates.json', cli: true, expect: ['aggregates.json', 'missing'],
    mutate: (d) => rmSync(join(d, 'aggregates.json')),
  },
  {
    name: 'missing learning_curves.json', expect: ['learning_curves.json', 'missing'],
    mutate: (d) => rmSync(join(d, 'learning_curves.json')),
  },
  {
    name: 'learning-curve rates not adding up', expect: ['learning_curves.json', '[2]', 'expected 1'],
    mutate: (d) => { const r = load(d, 'learning_curves.json'); r[2].timeout += 0.25; r[2].timeout = Math.min(1, r[2].timeout); r[2].success = Math.min(1, r[2].success + 0.25); save(d, 'learning_curves.json', r); },
  },
  {
    name: 'learning-curve split unknown', expect: ['learning_curves.json', '[0].split', 'random'],
    mutate: (d) => { const r = load(d, 'learning_curves.json'); r[0].split = 'demo'; save(d, 'learning_curves.json', r); },
  },
  {
    name: 'duplicate validation', expect: ['learning_curves.json', '[1]', 'duplicate'],
    mutate: (d) => { const r = load(d, 'learning_curves.json'); r[1] = { ...r[0] }; save(d, 'learning_curves.json', r); },
  },
  {
    name: 'f(t*) without t* in the aggregates', expect: ['aggregates.json', '.t_star', 'without the t*'],
    mutate: (d) => {
      const r = load(d, 'aggregates.json');
      r.rows.find((x) => x.metric === 'f_t_star_m').t_star = null;
      save(d, 'aggregates.json', r);
    },
  },
  {
    name: 'aggregate unit not its seeds', expect: ['aggregates.json', 'rows[0].unit', 'seeds'],
    mutate: (d) => { const r = load(d, 'aggregates.json'); r.rows[0].unit = r.rows[0].unit === 'seed' ? 'episode' : 'seed'; save(d, 'aggregates.json', r); },
  },
  {
    name: 'rate row without its training seed', cli: true, expect: ['rates.json', '[4].seed', 'missing'],
    mutate: (d) => { const r = load(d, 'rates.json'); delete r[4].seed; save(d, 'rates.json', r); },
  },
  {
    name: 'Fréchet row with a seed that is no integer', expect: ['frechet.json', '[2].seed', 'integer'],
    mutate: (d) => { const r = load(d, 'frechet.json'); r[2].seed = 1.5; save(d, 'frechet.json', r); },
  },
  {
    name: 'not JSON', cli: true, expect: ['social.json', 'line 3, column', 'not valid JSON'],
    mutate: (d) => save(d, 'social.json', '[\n {"config": "VAE-HA",\n  "episodes": 50,, "x": 1}\n]\n'),
  },
  // The persona cross-evaluation (persona_matrix.json, persona_claims.json).
  {
    name: 'persona cell with an unknown row', cli: true, expect: ['persona_matrix.json', 'cells[4].row', '"VAE-XX" is not one of the rows'],
    mutate: (d) => { const m = load(d, 'persona_matrix.json'); m.cells[4].row = 'VAE-XX'; save(d, 'persona_matrix.json', m); },
  },
  {
    name: 'persona reference without its closest approach', expect: ['persona_matrix.json', 'references[1].closest_m', 'missing'],
    mutate: (d) => { const m = load(d, 'persona_matrix.json'); delete m.references[1].closest_m; save(d, 'persona_matrix.json', m); },
  },
  {
    name: 'persona side agreement above 1', expect: ['persona_matrix.json', 'cells[0].mean.point', '[0, 1]'],
    mutate: (d) => { const m = load(d, 'persona_matrix.json'); m.cells[0].mean.point = 1.2; save(d, 'persona_matrix.json', m); },
  },
  {
    name: 'persona episode on an unknown side', expect: ['persona_matrix.json', 'episodes[2].side', 'expected one of'],
    mutate: (d) => { const m = load(d, 'persona_matrix.json'); m.episodes[2].side = 'middle'; save(d, 'persona_matrix.json', m); },
  },
  {
    name: 'persona claims with a verdict its interval does not give', expect: ['persona_claims.json', 'claims[0].tests[0].verdict', 'gives'],
    mutate: (d) => { const c = load(d, 'persona_claims.json'); c.claims[0].tests[0].verdict = 'contradicted'; c.claims[0].verdict = 'contradicted'; c.claims[0].holds = false; save(d, 'persona_claims.json', c); },
  },
  {
    name: 'persona matrix without its claims', cli: true, expect: ['persona_claims.json', 'missing', 'persona_matrix.json is there'],
    mutate: (d) => rmSync(join(d, 'persona_claims.json')),
  },
];

const failures = [];
const runRender = (input, out) => spawnSync(process.execPath, [render, input, out], { encoding: 'utf8' });
const filesIn = (dir) => (existsSync(dir) ? readdirSync(dir, { recursive: true }).sort() : []);

// No control render here: report_render renders the same fixture, and each case
// expects its own message, which a copy broken in another way would not give.
for (const [k, c] of cases.entries()) {
  const input = join(workDir, `case${k}`, 'analysis');
  const out = join(workDir, `case${k}`, 'out');
  cpSync(analysisDir, input, { recursive: true });
  c.mutate(input);
  const check = (how, msg) => {
    for (const e of c.expect) if (!msg.includes(e)) failures.push(`${c.name} (${how}): message lacks ${JSON.stringify(e)}: ${msg}`);
    if (msg.split('\n').length !== 1) failures.push(`${c.name} (${how}): expected a one-line message, got: ${msg}`);
    if (filesIn(out).length) failures.push(`${c.name} (${how}): files written despite the error: ${filesIn(out).join(', ')}`);
  };
  try {
    await renderReport(input, out);
    failures.push(`${c.name}: renderReport accepted the input`);
  } catch (e) {
    if (e.name !== 'InputError') failures.push(`${c.name}: threw ${e.name}, not InputError: ${e.message}`);
    check('renderReport', e.message);
  }
  if (c.cli) {
    const r = runRender(input, out);
    const msg = r.stderr.trim();
    if (r.status !== 1) failures.push(`${c.name}: exit code ${r.status}, expected 1 (stderr: ${msg})`);
    check('command line', msg);
    process.stdout.write(`${c.name}: ${msg}\n`);
  }
}

// An earlier report in OUT_DIR survives a failed run byte for byte.
{
  const input = join(workDir, 'earlier', 'analysis');
  const out = join(workDir, 'earlier', 'out');
  cpSync(analysisDir, input, { recursive: true });
  mkdirSync(out, { recursive: true });
  const earlier = '<!DOCTYPE html><title>earlier report</title>\n';
  writeFileSync(join(out, 'index.html'), earlier);
  const t = load(input, 'trajectories.json');
  t.scenarios[1].episodes[0].outcome = 'crashed';
  save(input, 'trajectories.json', t);
  const r = runRender(input, out);
  if (r.status !== 1 || !r.stderr.includes('scenarios[1].episodes[0].outcome')) failures.push(`earlier report: exit ${r.status}: ${r.stderr.trim()}`);
  if (readFileSync(join(out, 'index.html'), 'utf8') !== earlier) failures.push('earlier report: index.html was changed by a failed run');
  if (JSON.stringify(filesIn(out)) !== JSON.stringify(['index.html'])) failures.push(`earlier report: extra files ${filesIn(out).join(', ')}`);
}

// Usage errors exit 2.
{
  const r = spawnSync(process.execPath, [render], { encoding: 'utf8' });
  if (r.status !== 2 || !r.stderr.includes('usage')) failures.push(`no arguments: exit ${r.status}, stderr ${r.stderr.trim()}`);
}

if (failures.length) {
  for (const f of failures) process.stderr.write(`malformed: FAIL ${f}\n`);
  process.exit(1);
}
process.stdout.write(`malformed: ${cases.length + 2} cases rejected as expected\n`);
