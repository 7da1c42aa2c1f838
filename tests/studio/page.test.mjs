#!/usr/bin/env node
// The studio's real page in headless Chromium against the real server, as a
// user works it: choose a scene, draw the robot's path with the mouse, set a
// walking human, see the checks pass, save; the saved file passes the
// demonstrations loader and drive check (demos_preview) and the index lists
// it (demos::load_all); a path through a wall is marked where the robot hits
// it and nothing is written; loading and re-saving unedited files keeps their
// bytes; the depth preview's hash is the camera's at the pose of the slider's
// time, as the pipeline drives the saved file. With
// --runner, also "train on it" to the end and the playback of its episodes.
//   node page.test.mjs --studio RUNNER --probe EXE --demos-preview EXE --source DIR --chromium EXE --work DIR [--chromium EXE] [--runner EXE]
import { execFileSync, spawn } from 'node:child_process';
import { cpSync, existsSync, mkdirSync, readdirSync, readFileSync, rmSync, statSync } from 'node:fs';
import { join } from 'node:path';
import { chromium } from 'playwright-core';

const args = {};
for (let i = 2; i < process.argv.length; i += 2) args[process.argv[i].replace(/^--/, '')] = process.argv[i + 1];
// tests/need-tool.sh finds Chromium when the test runs; --chromium overrides it.
args.chromium ??= process.env.PERNAV_CHROMIUM;
for (const k of ['studio', 'probe', 'demos-preview', 'source', 'chromium', 'work']) {
  if (!args[k]) { process.stderr.write(`missing --${k}\n`); process.exit(2); }
}

const failures = [];
const expect = (cond, msg) => { if (!cond) failures.push(msg); };
const step = (msg) => process.stdout.write(`-- ${msg}\n`);

// A fresh experiments folder: copies of the scenes and demonstrations.
const experiments = join(args.work, 'experiments');
rmSync(args.work, { recursive: true, force: true });
mkdirSync(experiments, { recursive: true });
for (const d of ['scenes', 'demonstrations', 'claims']) cpSync(join(args.source, 'experiments', d), join(experiments, d), { recursive: true });
const demonstrations = join(experiments, 'demonstrations');
function snapshot() {
  const out = {};
  const walk = (dir) => {
    for (const name of readdirSync(dir)) {
      const p = join(dir, name);
      if (statSync(p).isDirectory()) walk(p); else out[p] = readFileSync(p, 'utf8');
    }
  };
  walk(demonstrations);
  return JSON.stringify(out);
}

const server = spawn(args.studio, ['studio', '--experiments', experiments, '--port', '0', '--runner', args.runner || '/nonexistent/runner'],
  { stdio: ['ignore', 'pipe', 'inherit'] });
const url = await new Promise((resolve, reject) => {
  let buf = '';
  server.stdout.on('data', (d) => {
    buf += d;
    const m = buf.match(/studio: (http:\/\/127\.0\.0\.1:\d+\/)/);
    if (m) resolve(m[1]);
  });
  server.on('exit', (code) => reject(new Error(`studio exited with ${code}`)));
});
const origin = url.replace(/\/$/, '');
step(`studio at ${url}`);

const browser = await chromium.launch({
  executablePath: args.chromium, headless: true, chromiumSandbox: false,
  args: ['--disable-gpu', '--no-first-run', '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const page = await browser.newPage({ viewport: { width: 1400, height: 900 } });
page.on('console', (m) => { if (m.type() === 'error' && !/status of 4\d\d/.test(m.text())) failures.push(`console error: ${m.text()}`); });
page.on('pageerror', (e) => failures.push(`page error: ${e.message}`));
page.on('request', (r) => { if (!r.url().startsWith(origin + '/')) failures.push(`load from elsewhere: ${r.url()}`); });

// Mouse events at world coordinates, through the plan's own transform.
async function screenOf([x, y]) {
  return page.evaluate(([wx, wy]) => {
    const svg = document.getElementById('plan');
    const p = svg.createSVGPoint();
    p.x = wx; p.y = -wy;
    const q = p.matrixTransform(svg.getScreenCTM());
    return [q.x, q.y];
  }, [x, y]);
}
async function stroke(points, stepsPerLeg = 12) {
  const [x0, y0] = await screenOf(points[0]);
  await page.mouse.move(x0, y0);
  await page.mouse.down();
  for (let i = 1; i < points.length; ++i) {
    for (let k = 1; k <= stepsPerLeg; ++k) {
      const a = points[i - 1], b = points[i], u = k / stepsPerLeg;
      const [sx, sy] = await screenOf([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]);
      await page.mouse.move(sx, sy);
    }
  }
  await page.mouse.up();
}
const verdict = () => page.$eval('#verdict', (e) => ({ cls: e.className, text: e.textContent }));
// Selecting a file reloads it even when it is already selected: wait until the
// load has ended and its own check has answered.
async function loadForEditing(file) {
  await page.evaluate(() => { document.getElementById('save-result').textContent = ''; });
  await page.selectOption('#load', file);
  await page.waitForFunction((f) => document.getElementById('save-result').textContent === `editing ${f}.toml`, file);
  return waitVerdict('ok');
}
// The depth preview's frame for the slider's time (and the latest check) has
// arrived: the page sets #depth-info's data-t to the slider's value then.
async function waitFrame() {
  await page.waitForFunction(() => document.getElementById('depth-info').dataset.t === document.getElementById('time').value, null, { timeout: 15000 });
}
async function waitVerdict(cls) {
  await page.waitForFunction((c) => document.getElementById('verdict').className === c, cls, { timeout: 15000 });
  return verdict();
}

try {
  await page.goto(url);
  await page.waitForSelector('body[data-ready="1"]', { timeout: 20000 });

  step('choose a scene');
  await page.selectOption('#scene', 'office');
  await page.waitForFunction(() => [...document.querySelectorAll('#scene-layer text')].some((t) => t.textContent === 'desk'));
  await page.selectOption('#scene', 'living_room');
  await page.waitForFunction(() => [...document.querySelectorAll('#scene-layer text')].some((t) => t.textContent === 'armchair'));
  const names = await page.$$eval('#scene-layer text', (ts) => ts.map((t) => t.textContent));
  for (const n of ['couch seat', 'armchair', 'dining table', 'hall door', '1 m']) expect(names.includes(n), `plan lacks the label '${n}'`);

  step('zoom with the wheel, pan with the Move tool');
  const viewBox = async () => (await page.getAttribute('#plan', 'viewBox')).split(' ').map(Number);
  const vb0 = await viewBox();
  await page.mouse.move(500, 450);
  await page.mouse.wheel(0, -400);
  await page.waitForFunction((w) => Number(document.getElementById('plan').getAttribute('viewBox').split(' ')[2]) < w, vb0[2]);
  const vb1 = await viewBox();
  await page.click('#tool-pan');
  await page.mouse.move(500, 450);
  await page.mouse.down();
  await page.mouse.move(300, 450, { steps: 4 });
  await page.mouse.up();
  const vb2 = await viewBox();
  expect(vb2[0] > vb1[0] && Math.abs(vb2[2] - vb1[2]) < 1e-9, `panning left did not move the view right: ${vb1} -> ${vb2}`);
  await page.click('#fit');

  step('draw the robot path and a walking human');
  await page.click('#tool-robot');
  await stroke([[6.2, 3.5], [5.2, 3.0], [4.4, 2.1], [4.5, 1.2], [4.9, 0.75]]);
  await page.check('input[name=human][value=walking]');
  await page.fill('#human-speed', '0.6');
  await page.dispatchEvent('#human-speed', 'change');
  await page.click('#tool-human');
  await stroke([[5.0, 1.1], [5.3, 1.6], [6.2, 2.3], [6.9, 2.5], [8.0, 2.8]]);
  const handles = await page.$$eval('.robot-point', (h) => h.length);
  expect(handles >= 3 && handles <= 8, `the stroke became ${handles} control points`);
  let v = await waitVerdict('ok');
  expect(/Accepted/.test(v.text), `checks do not pass: ${v.text}`);
  const checks = await page.$$eval('#check-list li', (l) => l.map((e) => e.textContent));
  expect(checks.length >= 5 && checks.every((c) => c.startsWith('✓')), `check list: ${checks.join(' | ')}`);

  step('drag a control point: the check runs again');
  const [hx, hy] = await page.$eval('.robot-point[data-index="2"]', (c) => { const r = c.getBoundingClientRect(); return [r.x + r.width / 2, r.y + r.height / 2]; });
  await page.mouse.move(hx, hy);
  await page.mouse.down();
  const [tx, ty] = await screenOf([4.3, 2.1]);
  await page.mouse.move(tx, ty, { steps: 5 });
  await page.mouse.up();
  await page.waitForFunction(() => document.querySelector('.robot-point[data-index="2"]').getAttribute('cx') === '4.3');
  v = await waitVerdict('ok');

  step('save into a new scenario');
  await page.selectOption('#scenario', '');
  await page.fill('#scenario-name', 'my_armchair');
  await page.fill('#scenario-title', 'My armchair encounter');
  await page.fill('#description', 'Swing wide around the armchair so the walking person has room.');
  await page.dispatchEvent('#scenario-name', 'input');
  expect(await page.inputValue('#file') === 'my_armchair_1', `file name ${await page.inputValue('#file')}`);
  await waitVerdict('ok');
  await page.click('#save');
  await page.waitForFunction(() => /saved/.test(document.getElementById('save-result').textContent), null, { timeout: 15000 });
  const saved = join(demonstrations, 'my_armchair_1.toml');
  expect(existsSync(saved), 'my_armchair_1.toml was not written');
  const preview = execFileSync(args['demos-preview'], [join(args.work, 'saved.svg'), saved], { encoding: 'utf8' });
  expect(/goal after/.test(preview) && !/REJECTED/.test(preview), `demos_preview: ${preview}`);
  const index = execFileSync(args.probe, ['index', join(demonstrations, 'index.toml')], { encoding: 'utf8' });
  expect(/^my_armchair living_room .*my_armchair_1\.toml$/m.test(index), `index lacks the new file:\n${index}`);
  const savedBytes = readFileSync(saved, 'utf8');
  expect(/\[human\]\ntrajectory = \[/.test(savedBytes), 'saved file has no walking human');

  // What the page shows against an independent source: the saved file driven
  // by the pipeline (studio_probe driven: demos::drive, the camera), at the
  // step of the slider's time, not the pose the page reports.
  step('the depth preview at t = 3 s is the camera\'s frame at the pose of t = 3 s');
  await page.$eval('#time', (s) => { s.value = '3'; s.dispatchEvent(new Event('input')); });
  await waitFrame();
  const depth = await page.$eval('#depth-info', (e) => ({ t: e.dataset.t, step: Number(e.dataset.step), hash: e.dataset.hash, pose: JSON.parse(e.dataset.pose) }));
  const driven = JSON.parse(execFileSync(args.probe, ['driven', join(experiments, 'scenes', 'living_room.toml'), saved, '3'], { encoding: 'utf8' }));
  expect(Math.abs(driven.t_s - 3) < 1e-9, `the driven demonstration has no step at t = 3 s (nearest ${driven.t_s})`);
  expect(depth.t === '3' && depth.step === driven.step, `the frame is of step ${depth.step} (t = ${depth.t}), the slider's time is step ${driven.step}`);
  const near = (a, b) => Math.abs(a - b) < 1e-9;
  expect(near(depth.pose.x, driven.pose[0]) && near(depth.pose.y, driven.pose[1]) && near(depth.pose.yaw, driven.pose[2]),
    `the frame's pose ${JSON.stringify(depth.pose)} is not the driven robot's at t = 3 s ${JSON.stringify(driven.pose)}`);
  expect(driven.human !== null && depth.pose.human !== null && near(depth.pose.human[0], driven.human[0]) && near(depth.pose.human[1], driven.human[1]),
    `the human in the frame ${JSON.stringify(depth.pose.human)} is not the walking human at t = 3 s ${JSON.stringify(driven.human)}`);
  expect(depth.hash === driven.hash, `depth preview hash ${depth.hash} != the camera's ${driven.hash} at the pose of t = 3 s ${JSON.stringify(driven.pose)}`);
  await page.screenshot({ path: join(args.work, 'studio.png') });

  step('a path through a wall: the error at the wall, nothing written');
  const before = snapshot();
  await page.click('#tool-robot');
  await stroke([[5.6, 3.5], [6.6, 3.5], [8.0, 3.5]]);
  v = await waitVerdict('bad');
  expect(/collision with wall/.test(v.text), `verdict: ${v.text}`);
  const mark = await page.$eval('#offence circle', (c) => [Number(c.getAttribute('cx')), -Number(c.getAttribute('cy'))]);
  expect(Math.abs(mark[0] - 6.76) < 0.08 && Math.abs(mark[1] - 3.5) < 0.05, `error marked at ${mark}, not at the wall x = 7 m`);
  expect(await page.$eval('#save', (b) => b.disabled), 'save is enabled for a rejected demonstration');
  await page.$eval('#save', (b) => { b.disabled = false; });
  await page.fill('#file', 'through_the_wall');
  await page.click('#save');
  await page.waitForFunction(() => /not saved/.test(document.getElementById('save-result').textContent), null, { timeout: 15000 });
  expect(snapshot() === before, 'a rejected demonstration changed the demonstrations folder');
  await page.screenshot({ path: join(args.work, 'studio-wall.png') });

  step('load and re-save unchanged: the bytes stay');
  for (const file of ['couch_static_1', 'armchair_encounter_2', 'my_armchair_1']) {
    const bytes = snapshot();
    await loadForEditing(file);
    await page.click('#save');
    await page.waitForFunction(() => /unchanged/.test(document.getElementById('save-result').textContent), null, { timeout: 15000 });
    expect(snapshot() === bytes, `re-saving ${file} unchanged changed the folder`);
  }
  step('edit and save over an existing file: asks first');
  await loadForEditing('my_armchair_1');
  await page.fill('#cruise', '0.35');
  await page.dispatchEvent('#cruise', 'change');
  await waitVerdict('ok');
  let asked = '';
  page.once('dialog', (d) => { asked = d.message(); d.dismiss(); });
  const beforeDecline = snapshot();
  await page.click('#save');
  await page.waitForFunction(() => /exists/.test(document.getElementById('save-result').textContent), null, { timeout: 15000 });
  expect(/Overwrite/.test(asked), `no question before overwriting: '${asked}'`);
  expect(snapshot() === beforeDecline, 'declining the overwrite changed the folder');

  if (args.runner) {
    step('train on it, then play back the evaluation');
    await loadForEditing('my_armchair_1');
    await page.click('#train');
    await page.waitForFunction(() => document.getElementById('train-status').dataset.exit !== undefined, null, { timeout: 900000 });
    const status = await page.$eval('#train-status', (e) => ({ exit: e.dataset.exit, text: e.textContent }));
    expect(status.exit === '0', `training: ${status.text}`);
    await page.waitForFunction(() => document.getElementById('episode').options.length > 0, null, { timeout: 15000 });
    await page.waitForFunction(() => /t\* =/.test(document.getElementById('episode-info').textContent), null, { timeout: 15000 });
    const info = await page.$eval('#episode-info', (e) => e.textContent);
    expect(/my_armchair_1\.toml/.test(info), `playback: ${info}`);
    expect(await page.$('#playback-robot') !== null, 'no played-back robot path');
    await page.$eval('#time', (s) => { s.value = String(Math.min(3, Number(s.max))); s.dispatchEvent(new Event('input')); });
    await waitFrame();
    await page.screenshot({ path: join(args.work, 'studio-playback.png') });

    step('play back a training episode from its MCAP log');
    const trainJob = await page.$$eval('#job option', (os) => os.map((o) => o.value).find((v) => v.startsWith('train:')));
    expect(trainJob !== undefined, 'no train job listed for playback');
    if (trainJob) {
      await page.selectOption('#job', trainJob);
      // The eval episode's info names its demonstration; a training episode's does not.
      await page.waitForFunction(() => document.getElementById('episode').options.length > 0
        && !/demonstration/.test(document.getElementById('episode-info').textContent), null, { timeout: 15000 });
      const points = await page.$eval('#playback-robot', (p) => p.getAttribute('points').split(' ').length);
      expect(points >= 2, `the MCAP episode drew ${points} robot points`);
    }

    step('replay every episode of every log of the studio\'s run');
    // The work folder is made anew above, so the training just run is the only one.
    const runs = readdirSync(join(experiments, 'studio-runs'));
    expect(runs.length === 1, `studio-runs holds ${runs.join(', ')}`);
    const run = join(experiments, 'studio-runs', runs[0], 'run', 'artifacts');
    const logs = readdirSync(run).flatMap((stage) => readdirSync(join(run, stage))
      .map((key) => join(run, stage, key, 'episodes.mcap')).filter((f) => existsSync(f)));
    expect(logs.length >= 3, `the studio's run has ${logs.length} episode logs`);
    for (const log of logs) {
      let out = '';
      try {
        out = execFileSync(args.runner, ['replay', log, '--all'], { encoding: 'utf8' });
      } catch (e) {
        out = `exit ${e.status}: ${e.stdout}${e.stderr}`;
      }
      const m = /^(\d+) of (\d+) episodes bit-exact/m.exec(out);
      expect(m !== null && m[1] === m[2] && Number(m[2]) > 0, `replay ${log}: ${out.trim()}`);
    }
  }
} catch (e) {
  failures.push(`${e.stack}`);
  await page.screenshot({ path: join(args.work, 'failure.png') }).catch(() => {});
} finally {
  await browser.close();
  server.kill('SIGTERM');
}
const code = server.exitCode ?? await new Promise((resolve) => server.on('exit', (c) => resolve(c)));
expect(code === 0, `the studio exited with ${code} after SIGTERM`);
if (failures.length) {
  process.stderr.write(failures.map((f) => `FAIL: ${f}`).join('\n') + '\n');
  process.exit(1);
}
step('all passed');
