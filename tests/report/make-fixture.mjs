#!/usr/bin/env node
// Writes a realistic synthetic ANALYSIS_DIR for the report renderer's tests:
// node tests/report/make-fixture.mjs OUT_DIR [SEED] [EPISODES_PER_PLOT] [TRAINING_SEEDS]
// TRAINING_SEEDS (default 3) training seeds per configuration, with claims.json and
// aggregates.json in the claims module's format (experiments/claims/src/output.cpp,
// aggregates.cpp) decided here by the same statistics. Six configurations and four ablations of VAE-HA (long names, as the runner's
// "NAME/ablation"), four showcased scenarios in a living-room-like floor plan
// with a hall behind a door, seeded pseudo-random trajectories whose
// human_in_view is computed from the camera's field of view. Same seed, same bytes.
import { mkdirSync, renameSync, writeFileSync } from 'node:fs';
import { join } from 'node:path';
import { aggregates, claimsResults, episodeTable } from './fixture-claims.mjs';
import { personaFiles } from './fixture-personas.mjs';

const [outDir, seedArg = '1', episodesArg = '8', seedsArg = '3'] = process.argv.slice(2);
const SEED = Number(seedArg);
// Episodes drawn per trajectory plot; the paper's manifest has 50 per combination.
const EPISODES_SHOWN = Number(episodesArg);
const TRAINING_SEEDS = Array.from({ length: Number(seedsArg) }, (_, k) => k + 1);
if (!outDir || !Number.isInteger(SEED) || !Number.isInteger(EPISODES_SHOWN) || EPISODES_SHOWN < 1
  || !(Number.isInteger(Number(seedsArg)) && Number(seedsArg) >= 1)) {
  process.stderr.write('usage: node make-fixture.mjs OUT_DIR [SEED] [EPISODES_PER_PLOT] [TRAINING_SEEDS]\n');
  process.exit(2);
}

// A seeded stream per (purpose, index): FNV-1a of the name seeds xorshift-multiply (splitmix32-like).
function stream(purpose, index = 0) {
  let h = 0x811c9dc5;
  for (const ch of `${SEED}/${purpose}/${index}`) {
    h ^= ch.codePointAt(0);
    h = Math.imul(h, 0x01000193) >>> 0;
  }
  let state = h;
  const next = () => {
    state = (state + 0x9e3779b9) >>> 0;
    let z = state;
    z = Math.imul(z ^ (z >>> 16), 0x85ebca6b) >>> 0;
    z = Math.imul(z ^ (z >>> 13), 0xc2b2ae35) >>> 0;
    return ((z ^ (z >>> 16)) >>> 0) / 4294967296;
  };
  return {
    uniform: (a = 0, b = 1) => a + (b - a) * next(),
    normal: (mu = 0, sigma = 1) => {
      const u = Math.max(next(), 1e-12), v = next();
      return mu + sigma * Math.sqrt(-2 * Math.log(u)) * Math.cos(2 * Math.PI * v);
    },
    bernoulli: (p) => next() < p,
  };
}

const round = (v, d = 4) => Math.round(v * 10 ** d) / 10 ** d;
const rect = (x0, y0, x1, y1) => [[x0, y0], [x1, y0], [x1, y1], [x0, y1]];

// Living room 8 x 6 m with a 2 m hall on the right behind a 1 m door.
const SCENE = {
  name: 'living_room',
  // Outer walls as centre lines, the wall between room and hall as footprints
  // (world2d's wall blocks, the door gap cut): the renderer takes both.
  walls: [
    [[8, 0], [0, 0], [0, 6], [8, 6]],
    [[8, 0], [10, 0], [10, 6], [8, 6]],
    { name: 'wall', polygon: rect(7.94, 0, 8.06, 2) },
    { name: 'wall', polygon: rect(7.94, 3, 8.06, 6) },
  ],
  furniture: [
    { name: 'couch', polygon: rect(0.9, 0.15, 3.1, 1.05) },
    { name: 'armchair', polygon: rect(5.2, 3.7, 6.0, 4.5) },
    { name: 'dining table', polygon: rect(4.7, 0.7, 6.5, 1.8) },
    { name: 'cupboard', polygon: rect(7.35, 4.0, 7.95, 5.8) },
    { name: 'desk', polygon: rect(0.1, 4.9, 1.5, 5.85) },
  ],
  rooms: [
    { name: 'living room', polygon: rect(0, 0, 8, 6) },
    { name: 'hall', polygon: rect(8, 0, 10, 6) },
  ],
};

// Catmull-Rom through the control points, resampled to n points by arc length.
function spline(ctrl, n) {
  const dense = [];
  const P = [ctrl[0], ...ctrl, ctrl[ctrl.length - 1]];
  for (let i = 1; i < P.length - 2; i++) {
    for (let k = 0; k < 20; k++) {
      const t = k / 20, t2 = t * t, t3 = t2 * t;
      const c = (a, b, cc, d) => 0.5 * (2 * b + (-a + cc) * t + (2 * a - 5 * b + 4 * cc - d) * t2 + (-a + 3 * b - 3 * cc + d) * t3);
      dense.push([c(P[i - 1][0], P[i][0], P[i + 1][0], P[i + 2][0]), c(P[i - 1][1], P[i][1], P[i + 1][1], P[i + 2][1])]);
    }
  }
  dense.push(ctrl[ctrl.length - 1]);
  return resample(dense, n);
}

function resample(pts, n) {
  const s = [0];
  for (let k = 1; k < pts.length; k++) s.push(s[k - 1] + Math.hypot(pts[k][0] - pts[k - 1][0], pts[k][1] - pts[k - 1][1]));
  const total = s[s.length - 1];
  const out = [];
  let j = 0;
  for (let i = 0; i < n; i++) {
    const target = (total * i) / (n - 1);
    while (j < s.length - 2 && s[j + 1] < target) j++;
    const u = s[j + 1] > s[j] ? (target - s[j]) / (s[j + 1] - s[j]) : 0;
    out.push([pts[j][0] + u * (pts[j + 1][0] - pts[j][0]), pts[j][1] + u * (pts[j + 1][1] - pts[j][1])]);
  }
  return out;
}

const SCENARIOS = [
  {
    scenario: 'couch_static', title: 'Static human at the couch: pass on the far side', static: true,
    demo: [[0.7, 2.0], [2.0, 3.3], [3.6, 3.05], [5.0, 2.55], [6.6, 2.6], [7.2, 3.4]],
    human: [[[2.2, 1.55]]], startJitter: 0.45,
  },
  {
    scenario: 'desk_static', title: 'Static human at the desk: wide turn out of the corner', static: true,
    demo: [[0.6, 4.3], [1.2, 3.2], [2.4, 3.0], [3.4, 3.9], [4.2, 5.1]],
    human: [[[1.95, 4.55]]], startJitter: 0.1,
  },
  {
    scenario: 'armchair_walking', title: 'Human walking towards the robot at the armchair: wide avoidance', static: false,
    demo: [[3.2, 4.9], [4.4, 5.3], [6.4, 5.25], [6.85, 4.0], [6.5, 2.6]],
    human: [[6.9, 2.7], [6.5, 3.3], [5.2, 3.35], [3.8, 3.9], [2.8, 4.3]], startJitter: 0.05,
  },
  {
    scenario: 'room_exit_walking', title: 'Human leaving the room as the robot enters: give way to the left', static: false,
    demo: [[9.1, 4.8], [9.0, 2.7], [7.6, 2.5], [6.9, 2.25], [6.6, 3.0], [5.0, 3.3], [3.6, 3.8]],
    human: [[4.6, 2.1], [6.3, 2.6], [7.9, 2.5], [8.7, 1.4], [9.3, 0.7]], startJitter: 0.3,
  },
];

const CONFIGS = ['VAE-HA', 'VAE-HU', 'VAE-ND', 'LSTM-HP', 'VAE-FOV-120', 'VAE-NG'];
// How far each configuration drifts from the demonstration towards the straight line, its
// noise, and its outcome probabilities: shaped after the paper's qualitative findings.
const BEHAVIOUR = {
  'VAE-HA': { straight: 0.08, noise: 0.12, pCollision: 0.10, pTimeout: 0.04, f: 0.16 },
  'VAE-HU': { straight: 0.22, noise: 0.16, pCollision: 0.14, pTimeout: 0.05, f: 0.22 },
  'VAE-ND': { straight: 0.85, noise: 0.12, pCollision: 0.26, pTimeout: 0.08, f: 0.52 },
  'LSTM-HP': { straight: 0.5, noise: 0.2, pCollision: 0.22, pTimeout: 0.06, f: 0.36 },
  'VAE-FOV-120': { straight: 0.25, noise: 0.18, pCollision: 0.2, pTimeout: 0.05, f: 0.25 },
  'VAE-NG': { straight: 0.15, noise: 0.15, pCollision: 0.12, pTimeout: 0.07, f: 0.2 },
};
// Paper Fig. 8: VAE-HA on the scenarios with the human or the furniture taken
// away, or the human walking against the robot. Scenario episodes only.
const ABLATIONS = ['VAE-HA/opposite_human', 'VAE-HA/no_human', 'VAE-HA/no_furniture', 'VAE-HA/no_human_no_furniture'];
BEHAVIOUR['VAE-HA/opposite_human'] = { straight: 0.12, noise: 0.14, pCollision: 0.2, pTimeout: 0.04, f: 0.2 };
BEHAVIOUR['VAE-HA/no_human'] = { straight: 0.1, noise: 0.1, pCollision: 0.06, pTimeout: 0.03, f: 0.18 };
BEHAVIOUR['VAE-HA/no_furniture'] = { straight: 0.3, noise: 0.12, pCollision: 0.08, pTimeout: 0.03, f: 0.24 };
BEHAVIOUR['VAE-HA/no_human_no_furniture'] = { straight: 0.35, noise: 0.1, pCollision: 0.04, pTimeout: 0.02, f: 0.26 };
const withoutHuman = (config) => /\/no_human/.test(config);
const withoutFurniture = (config) => /no_furniture$/.test(config);
const FOV_DEG = { 'VAE-FOV-120': 120 };
const N_POINTS = 120;

function episodeFor(sc, config, k, demoPts, humanPath) {
  const b = BEHAVIOUR[config];
  const r = stream(`traj/${sc.scenario}/${config}`, k);
  const start = [demoPts[0][0] + r.normal(0, sc.startJitter), demoPts[0][1] + r.normal(0, sc.startJitter)];
  const goal = demoPts[demoPts.length - 1];
  const straightness = Math.min(1, Math.max(0, b.straight + r.normal(0, 0.08)));
  const phase = [r.uniform(0, 6.28), r.uniform(0, 6.28)];
  const amp = [r.normal(0, b.noise), r.normal(0, b.noise * 0.6)];
  const path = demoPts.map(([x, y], i) => {
    const u = i / (demoPts.length - 1);
    const lineX = start[0] + u * (goal[0] - start[0]);
    const lineY = start[1] + u * (goal[1] - start[1]);
    // The start offset fades out along the path; the wobble is zero at both ends.
    const fade = 1 - u;
    const bx = x + fade * (start[0] - demoPts[0][0]);
    const by = y + fade * (start[1] - demoPts[0][1]);
    const wob = Math.sin(Math.PI * u);
    return [
      (1 - straightness) * bx + straightness * lineX + wob * (amp[0] * Math.sin(3 * Math.PI * u + phase[0])),
      (1 - straightness) * by + straightness * lineY + wob * (amp[1] * Math.sin(5 * Math.PI * u + phase[1])),
    ];
  });
  let outcome = 'goal';
  let robot = path;
  const draw = r.uniform();
  if (draw < b.pCollision) {
    outcome = 'collision';
    robot = path.slice(0, Math.floor(N_POINTS * r.uniform(0.35, 0.9)));
  } else if (draw < b.pCollision + b.pTimeout) {
    outcome = 'timeout';
    robot = path.slice(0, Math.floor(N_POINTS * r.uniform(0.6, 0.85)));
  }
  const walking = config.endsWith('/opposite_human') ? [...humanPath].reverse() : humanPath;
  const human = withoutHuman(config) ? [] : sc.static ? [humanPath[0]] : walking.slice(0, robot.length);
  const half = ((FOV_DEG[config] ?? 87) * Math.PI) / 360;
  const inView = robot.map((p, i) => {
    const q = robot[Math.min(i + 1, robot.length - 1)];
    const o = robot[Math.max(i - 1, 0)];
    const heading = Math.atan2(q[1] - o[1], q[0] - o[0]);
    if (human.length === 0) return false;
    const h = human[Math.min(i, human.length - 1)];
    const d = Math.hypot(h[0] - p[0], h[1] - p[1]);
    let a = Math.atan2(h[1] - p[1], h[0] - p[0]) - heading;
    a = Math.atan2(Math.sin(a), Math.cos(a));
    // The interior wall at x = 8 hides the human except through the door (2 < y < 3).
    const crosses = (p[0] - 8) * (h[0] - 8) < 0;
    const yAtWall = crosses ? p[1] + ((8 - p[0]) / (h[0] - p[0])) * (h[1] - p[1]) : 2.5;
    return d < 6 && Math.abs(a) < half && (!crosses || (yAtWall > 2 && yAtWall < 3));
  });
  const rp = (pts) => pts.map(([x, y]) => [round(x, 3), round(y, 3)]);
  return { robot: rp(robot), human: rp(human), human_in_view: inView, start: rp([start])[0], goal: rp([goal])[0], outcome };
}

function trajectories() {
  const scenarios = [];
  for (const sc of SCENARIOS) {
    const demoPts = spline(sc.demo, N_POINTS);
    const humanPath = sc.static ? sc.human[0] : spline(sc.human, N_POINTS);
    for (const config of [...CONFIGS, ...ABLATIONS]) {
      const episodes = [];
      for (let k = 0; k < EPISODES_SHOWN; k++) episodes.push(episodeFor(sc, config, k, demoPts, humanPath));
      // Ablations without the demonstration's human are drawn without it.
      const demoHuman = withoutHuman(config) || config.endsWith('/opposite_human') ? [] : sc.static ? [humanPath[0]] : humanPath;
      scenarios.push({
        scenario: sc.scenario, title: sc.title, config,
        scene: withoutFurniture(config) ? { ...SCENE, furniture: [] } : SCENE,
        demonstration: demoPts.map(([x, y]) => [round(x, 3), round(y, 3)]),
        human_demo: demoHuman.map(([x, y]) => [round(x, 3), round(y, 3)]),
        episodes,
      });
    }
  }
  return { scenarios };
}

function wilson(k, n, z = 1.959963984540054) {
  const p = k / n, z2 = z * z, d = 1 + z2 / n;
  const c = (p + z2 / (2 * n)) / d;
  const h = (z * Math.sqrt((p * (1 - p)) / n + z2 / (4 * n * n))) / d;
  return [round(Math.max(0, c - h), 6), round(Math.min(1, c + h), 6)];
}

const SCENES = ['living_room', 'office', 'kitchen', 'bedroom', 'corridor'];

function rates() {
  const rows = [];
  for (const config of [...CONFIGS, ...ABLATIONS]) {
    const b = BEHAVIOUR[config];
    const combos = [];
    if (!ABLATIONS.includes(config)) for (const scene of SCENES) for (const mode of [1, 2, 3, 4]) combos.push({ scene, mode, scenario: null });
    for (const sc of SCENARIOS) combos.push({ scene: 'living_room', mode: 5, scenario: sc.scenario });
    for (const seed of TRAINING_SEEDS) for (const { scene, mode, scenario } of combos) {
      const r = stream(`rates/${config}/${scene}/${mode}/${scenario}/seed${seed}`);
      // A training seed makes its network better or worse everywhere (the seed effect).
      const seedEffect = Math.exp(stream(`seed-effect/${config}`, seed).normal(0, 0.3));
      const n = 50;
      // Mode 4 (no human) is easiest, mode 5 (the demonstrated human) next, as in the paper.
      const easier = mode === 4 ? 0.5 : mode === 5 ? 0.7 : 1;
      let s = 0, col = 0, to = 0;
      const kinds = { wall: 0, furniture: 0, human: 0 };
      for (let e = 0; e < n; e++) {
        const u = r.uniform();
        if (u < b.pCollision * easier * seedEffect) {
          col++;
          const w = r.uniform();
          const noHuman = mode === 4 || withoutHuman(config);
          const kind = noHuman ? (w < 0.5 || withoutFurniture(config) ? 'wall' : 'furniture') : w < 0.3 ? 'wall' : w < 0.65 && !withoutFurniture(config) ? 'furniture' : 'human';
          kinds[kind]++;
        } else if (u < (b.pCollision + b.pTimeout) * easier * seedEffect) to++;
        else s++;
      }
      rows.push({
        config, seed, human_mode: mode, scene, scenario, episodes: n,
        success: s / n, collision: col / n, timeout: to / n,
        success_ci: wilson(s, n), collision_ci: wilson(col, n), timeout_ci: wilson(to, n),
        collisions_by_kind: kinds,
      });
    }
  }
  return rows;
}

function frechet() {
  const rows = [];
  for (const sc of SCENARIOS) {
    for (const config of [...CONFIGS, ...ABLATIONS]) {
      const b = BEHAVIOUR[config];
      for (const seed of TRAINING_SEEDS) for (let episode = 0; episode < 8; episode++) {
        const r = stream(`frechet/${sc.scenario}/${config}/seed${seed}`, episode);
        const seedEffect = Math.exp(stream(`seed-effect/${config}`, seed).normal(0, 0.3));
        const tMean = sc.scenario === 'room_exit_walking' ? 0.6 : 0.93;
        const t = Math.min(1, Math.max(0.05, r.normal(tMean, sc.scenario === 'room_exit_walking' ? 0.15 : 0.06)));
        const f = b.f * seedEffect * Math.exp(r.normal(0, 0.35));
        const full = f + Math.abs(r.normal(0.4, 0.3)) * (1 - t) + 0.02;
        rows.push({
          scenario: sc.scenario, config, seed, episode, t_star: round(t), f_t_star_m: round(f),
          frechet_m: round(full), discrete_frechet_m: round(full + Math.abs(r.normal(0.02, 0.015))),
          direction: sc.scenario === 'couch_static' ? 'reversed' : 'forward',
        });
      }
    }
  }
  return rows;
}

function social() {
  const rows = [];
  for (const config of [...CONFIGS, ...ABLATIONS]) {
    const b = BEHAVIOUR[config];
    const scenarioCombos = SCENARIOS.map((s) => [s.scenario, 5]);
    const combos = ABLATIONS.includes(config) ? scenarioCombos : [[null, 1], [null, 2], [null, 3], [null, 4], ...scenarioCombos];
    for (const [scenario, mode] of combos) {
      const r = stream(`social/${config}/${scenario}/${mode}`);
      const length = r.uniform(4.5, 7.5) * (1 - 0.1 * b.straight);
      const noHuman = mode === 4 || withoutHuman(config);
      rows.push({
        config, scenario, human_mode: mode, episodes: 50,
        path_length_m: round(length, 3),
        time_to_goal_s: round(length / r.uniform(0.32, 0.45), 2),
        min_human_distance_m: noHuman ? null : round(r.uniform(0.5, 1.4) * (1 - 0.3 * b.straight), 3),
        intimate_share: noHuman ? 0 : round(r.uniform(0, 0.04) * (1 + b.straight), 4),
        personal_share: noHuman ? 0 : round(r.uniform(0.05, 0.2) * (1 + b.straight), 4),
        path_irregularity: round(r.uniform(0.2, 0.6) + b.noise, 4),
        mean_jerk: round(r.uniform(0.8, 1.6) + 2 * b.noise, 4),
      });
    }
  }
  return rows;
}

// Validation during training (learning_curves.json): every trained
// configuration (VAE-HU evaluates VAE-HA's training), 5 validations, each
// after the training episode passing a multiple of 2000 steps, then one at the
// end; success saturating towards a per-configuration level, counts of 16
// random and 24 scenario episodes.
const LEARNED = { 'VAE-HA': [0.7, 0.85], 'VAE-ND': [0.15, 0.05], 'LSTM-HP': [0.5, 0.6], 'VAE-FOV-120': [0.55, 0.7], 'VAE-NG': [0.6, 0.75] };
function learningCurves() {
  const rows = [];
  for (const [config, levels] of Object.entries(LEARNED)) {
    for (const seed of TRAINING_SEEDS) {
      const seedEffect = stream(`learning-seed/${config}`, seed).normal(0, 0.08);
      for (const [s, split] of ['random', 'scenario'].entries()) {
        const n = split === 'random' ? 16 : 24;
        for (let k = 1; k <= 5; k++) {
          const r = stream(`learning/${config}/${split}/seed${seed}`, k);
          const step = k === 5 ? 10000 : 2000 * k + Math.floor(r.uniform(0, 150));
          const p = Math.min(1, Math.max(0, (levels[s] + seedEffect) * (1 - Math.exp(-step / 3500)) + r.normal(0, 0.04)));
          const success = Math.round(p * n);
          const collision = Math.round((n - success) * r.uniform(0.3, 0.7));
          rows.push({
            config, seed, step, split, episodes: n, success: round(success / n), collision: round(collision / n),
            timeout: round((n - success - collision) / n), mean_speed_mps: round(r.uniform(0.15, 0.4)), mean_return: round(r.normal(2, 3)),
          });
        }
      }
    }
  }
  return rows;
}

function writeJson(name, value) {
  const path = join(outDir, name);
  writeFileSync(`${path}.tmp`, JSON.stringify(value) + '\n');
  renameSync(`${path}.tmp`, path);
}

mkdirSync(outDir, { recursive: true });
const rateRows = rates();
const frechetRows = frechet();
const stages = [['dataset', 4, 210.5], ['vae', 1, 640.2], ['predictor', 1, 300.9], ['demonstrations', 9, 12.4],
  ['train', 6, 2450.0], ['evaluate', 36, 880.7], ['analysis', 1, 14.2]];
writeJson('run.json', {
  manifest: 'fixture.toml', manifest_hash: '9f2c4e1b7a0d3c5e8f1a2b4c6d8e0f1a3b5c7d9e1f2a4b6c8d0e2f4a6b8c0d2e', seed: SEED,
  code_version: 'fixture-0.1.0', frechet: 'continuous', wall_time_s: round(stages.reduce((a, s) => a + s[2], 0), 1),
  jobs_ran: stages.reduce((a, s) => a + s[1], 0) - 4, jobs_reused: 4,
  stages: stages.map(([stage, jobs, wall_s]) => ({ stage, jobs, wall_s })),
  departures: [{ key: 'train.hindsight_goals', value: '4', paper: '0',
    doc: 'relabelled copies of each training transition (hindsight experience replay; 0: none, as the paper)' }],
  // Three seeds: a run beside its search's page; one seed: a run without one.
  // (tests/report/CMakeLists.txt renders ANALYSIS to a sibling folder, so the link leads to the page written
  // below; a constant, so that two fixtures are byte-identical: reproducible.mjs).
  ...(TRAINING_SEEDS.length > 1 ? { search_page: { href: '../analysis/search/index.html', exists: true } } : {}),
});
if (TRAINING_SEEDS.length > 1) {
  mkdirSync(join(outDir, 'search'), { recursive: true });
  writeFileSync(join(outDir, 'search', 'index.html'), '<!doctype html><title>runner tune</title><p>a search</p>\n');
}
writeJson('rates.json', rateRows);
writeJson('frechet.json', frechetRows);
writeJson('social.json', social());
const traj = trajectories();
writeJson('trajectories.json', traj);
// The persona cross-evaluation (fixture-personas.mjs).
const personas = personaFiles(traj, TRAINING_SEEDS, EPISODES_SHOWN, stream);
writeJson('persona_matrix.json', personas.matrix);
writeJson('persona_claims.json', personas.claims);
const table = episodeTable(rateRows, frechetRows);
writeJson('claims.json', claimsResults(table));
writeJson('aggregates.json', aggregates(table));
writeJson('learning_curves.json', learningCurves());
process.stdout.write(`fixture: wrote 10 files (${TRAINING_SEEDS.length} training seeds) to ${outDir}\n`);
