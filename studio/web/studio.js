// The studio's page: the floor plan (SVG, world metres with y up drawn as -y),
// drawing and dragging, the live check, the time slider with the depth
// preview, saving, training and playback. Every judgement comes from the
// server, which runs the pipeline's own demonstration and camera code.
'use strict';

const $ = (id) => document.getElementById(id);
const SVG_NS = 'http://www.w3.org/2000/svg';
const COLORS = { robot: '#1f6fd1', demo: '#f08c00', human: '#d62728' };
// Freehand strokes are simplified to control points this close to the stroke.
const SIMPLIFY_TOLERANCE_M = 0.08;
const MIN_POINT_SPACING_M = 0.25;

const state = {
  scene: null, scenarios: [], tool: 'robot',
  robot: [], human: { kind: 'standing', position: null, trajectory: [] },
  loaded: null,            // {file, demo} when editing a saved file
  check: null, checkSeq: 0,
  view: { x: 0, y: 0, w: 10, h: 6 },
  playback: null,          // {episode, demoSpline}
  trainNext: 0, trainTimer: null,
};

async function api(method, path, body) {
  const res = await fetch(path, {
    method, headers: body ? { 'Content-Type': 'application/json' } : {},
    body: body ? JSON.stringify(body) : undefined,
  });
  const data = await res.json();
  if (!res.ok) {
    const e = new Error(data.error || res.statusText);
    e.status = res.status;
    throw e;
  }
  return data;
}

const round2 = (v) => Math.round(v * 100) / 100;
function el(tag, attrs, parent, text) {
  const e = document.createElementNS(SVG_NS, tag);
  for (const [k, v] of Object.entries(attrs)) e.setAttribute(k, v);
  if (text !== undefined) e.textContent = text;
  if (parent) parent.appendChild(e);
  return e;
}
const pts = (list) => list.map(([x, y]) => `${x},${-y}`).join(' ');

// ---- Geometry ----------------------------------------------------------------------
function segmentDistance(p, a, b) {
  const dx = b[0] - a[0], dy = b[1] - a[1];
  const l2 = dx * dx + dy * dy;
  const t = l2 > 0 ? Math.max(0, Math.min(1, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2)) : 0;
  return Math.hypot(p[0] - a[0] - t * dx, p[1] - a[1] - t * dy);
}
// Ramer-Douglas-Peucker, then points closer than the spacing merged.
function simplify(stroke) {
  const keep = new Array(stroke.length).fill(false);
  keep[0] = keep[stroke.length - 1] = true;
  const stack = [[0, stroke.length - 1]];
  while (stack.length) {
    const [i, j] = stack.pop();
    let best = -1, dist = 0;
    for (let k = i + 1; k < j; ++k) {
      const d = segmentDistance(stroke[k], stroke[i], stroke[j]);
      if (d > dist) { dist = d; best = k; }
    }
    if (best >= 0 && dist > SIMPLIFY_TOLERANCE_M) { keep[best] = true; stack.push([i, best], [best, j]); }
  }
  const out = [];
  stroke.forEach((p, k) => {
    if (!keep[k]) return;
    const last = out[out.length - 1];
    if (last && Math.hypot(p[0] - last[0], p[1] - last[1]) < MIN_POINT_SPACING_M && k !== stroke.length - 1) return;
    if (last && k === stroke.length - 1 && out.length > 1 && Math.hypot(p[0] - last[0], p[1] - last[1]) < MIN_POINT_SPACING_M) out.pop();
    out.push([round2(p[0]), round2(p[1])]);
  });
  return out;
}
function humanSpeed() { return Math.max(0.1, Math.min(2, Number($('human-speed').value) || 0.8)); }
// Time stamps from the walking speed, along the drawn points.
function retime(points) {
  let t = Math.max(0, Number($('human-start').value) || 0), prev = null;
  return points.map(([x, y]) => {
    if (prev) t += Math.hypot(x - prev[0], y - prev[1]) / humanSpeed();
    prev = [x, y];
    return [Math.round(t * 100) / 100, x, y];
  });
}

// ---- The demonstration as the server reads it ----------------------------------------
function demoJson() {
  const robot = { path: state.robot, cruise_speed_mps: Number($('cruise').value) };
  const delay = Number($('delay').value);
  if (delay !== 0 || (state.loaded && 'start_delay_s' in state.loaded.demo.robot)) robot.start_delay_s = delay;
  const human = state.human.kind === 'walking' ? { trajectory: state.human.trajectory } : { position: state.human.position };
  return {
    scene: state.scene.name, scenario: scenarioName() || 'unsaved',
    description: $('description').value.trim() || 'drawn in the studio', robot, human,
  };
}
function humanReady() {
  return state.human.kind === 'walking' ? state.human.trajectory.length >= 2 : !!state.human.position;
}

// Checks asked for and answered: the depth preview's frame is published (see
// requestDepth) only once the latest check has answered.
let checkTimer = null, checksAsked = 0, checksAnswered = 0;
function scheduleCheck() {
  clearTimeout(checkTimer);
  ++checksAsked;
  unpublishFrame();
  checkTimer = setTimeout(runCheck, 150);
}
async function runCheck() {
  const asked = checksAsked;
  const answered = () => { if (asked === checksAsked) checksAnswered = asked; };
  if (state.robot.length < 2 || !humanReady()) {
    answered();
    state.check = null;
    showVerdict('pending', state.robot.length < 2 ? 'draw a robot path: press and drag from start to goal'
      : 'place the human: click where they stand, or draw their walk');
    draw();
    return;
  }
  const seq = ++state.checkSeq;
  try {
    const result = await api('POST', '/api/check', { demo: demoJson() });
    if (seq !== state.checkSeq) return;
    state.check = result;
    showChecks(result);
    $('file-text').textContent = result.text;
  } catch (e) {
    if (seq !== state.checkSeq) return;
    state.check = null;
    showVerdict('bad', e.message);
  }
  answered();
  setupTime();
  draw();
}
function showVerdict(kind, text) {
  $('verdict').className = kind;
  $('verdict').textContent = text;
  $('check-list').replaceChildren();
  $('save').disabled = kind !== 'ok';
}
function showChecks(r) {
  // "FILE: t=T s (step K): problem" -> the problem, with time and place put first.
  const w = r.where || {};
  const core = r.message.replace(/^[^:]*: (t=[0-9.]+ s( \(step \d+\))?: )?/, '');
  const where = [w.t_s !== undefined ? `t = ${w.t_s.toFixed(2)} s` : '', w.place ? `(${w.place[0].toFixed(2)}, ${w.place[1].toFixed(2)})` : '']
    .filter((x) => x).join(', ');
  showVerdict(r.ok ? 'ok' : 'bad', r.ok ? 'Accepted: the pipeline would train on this demonstration.'
    : `Rejected${where ? ` at ${where}` : ''}: ${core}. It cannot be saved.`);
  if (r.steps === undefined) return;
  const items = [
    [`path ${r.length_m.toFixed(2)} m, ${r.duration_s.toFixed(1)} s`, true],
    [`commands: v up to ${r.max_v_mps.toFixed(2)} of ${r.limit_v_mps} m/s, |ω| up to ${r.max_omega_rps.toFixed(2)} of ${r.limit_omega_rps.toFixed(2)} rad/s`, r.max_v_mps <= r.limit_v_mps && r.max_omega_rps <= r.limit_omega_rps],
    [`clearance to walls and furniture ≥ ${r.min_clearance_m.toFixed(2)} m`, r.min_clearance_m > 0 && !/collision with (wall|furniture)/.test(r.message)],
    [r.min_human_distance_m >= 0 ? `closest to the human ${r.min_human_distance_m.toFixed(2)} m (centres)` : 'human never present', !/collision with human|the human/.test(r.message)],
    [`off the drawn path ≤ ${r.max_path_deviation_m.toFixed(3)} m (limit ${r.limit_path_deviation_m} m)`, r.max_path_deviation_m <= r.limit_path_deviation_m],
    [r.reached_goal ? 'reaches the goal' : 'does not reach the goal', r.reached_goal],
  ];
  for (const [text, ok] of items) {
    const li = document.createElement('li');
    li.textContent = (ok ? '✓ ' : '✗ ') + text;
    if (!ok) li.className = 'bad';
    $('check-list').appendChild(li);
  }
}

// ---- Drawing the plan ----------------------------------------------------------------
function setView(v) {
  state.view = v;
  $('plan').setAttribute('viewBox', `${v.x} ${v.y} ${v.w} ${v.h}`);
}
function fit() {
  const o = state.scene.outline;
  const xs = o.map((p) => p[0]), ys = o.map((p) => p[1]);
  const pad = 0.6;
  const box = { x: Math.min(...xs) - pad, y: -Math.max(...ys) - pad, w: Math.max(...xs) - Math.min(...xs) + 2 * pad, h: Math.max(...ys) - Math.min(...ys) + 2 * pad };
  const r = $('plan').getBoundingClientRect();
  const aspect = r.width / Math.max(1, r.height);
  if (box.w / box.h < aspect) { const w = box.h * aspect; box.x -= (w - box.w) / 2; box.w = w; }
  else { const h = box.w / aspect; box.y -= (h - box.h) / 2; box.h = h; }
  setView(box);
}
function toWorld(evt) {
  const svg = $('plan');
  const p = svg.createSVGPoint();
  p.x = evt.clientX; p.y = evt.clientY;
  const q = p.matrixTransform(svg.getScreenCTM().inverse());
  return [q.x, -q.y];
}

function drawScene(svg) {
  const s = state.scene;
  const g = el('g', { id: 'scene-layer' }, svg);
  el('polygon', { points: pts(s.outline), fill: '#fbfaf6', stroke: 'none' }, g);
  for (const r of s.rooms) el('polygon', { points: pts(r.area), fill: 'none', stroke: '#e2dfd6', 'stroke-width': 0.02 }, g);
  // One-metre grid: the plan is to scale.
  const xs = s.outline.map((p) => p[0]), ys = s.outline.map((p) => p[1]);
  for (let x = Math.ceil(Math.min(...xs)); x <= Math.max(...xs); ++x) el('line', { x1: x, x2: x, y1: -Math.min(...ys), y2: -Math.max(...ys), class: 'grid', stroke: '#eeeeea', 'stroke-width': 0.01 }, g);
  for (let y = Math.ceil(Math.min(...ys)); y <= Math.max(...ys); ++y) el('line', { y1: -y, y2: -y, x1: Math.min(...xs), x2: Math.max(...xs), stroke: '#eeeeea', 'stroke-width': 0.01 }, g);
  for (const w of s.walls) el('polygon', { points: pts(w), fill: '#55585c' }, g);
  for (const f of s.furniture) {
    el('polygon', { points: pts(f.footprint), fill: '#c8b89a', stroke: '#8a7a5c', 'stroke-width': 0.015, class: 'furniture' }, g);
  }
  for (const d of s.doors) el('circle', { cx: d.center[0], cy: -d.center[1], r: 0.05, fill: '#7a9' }, g);
  const labels = el('g', { 'font-size': 0.16, 'text-anchor': 'middle', fill: '#333', 'pointer-events': 'none' }, g);
  for (const f of s.furniture) {
    const cx = f.footprint.reduce((a, p) => a + p[0], 0) / f.footprint.length;
    const cy = f.footprint.reduce((a, p) => a + p[1], 0) / f.footprint.length;
    el('text', { x: cx, y: -cy + 0.05, class: 'label' }, labels, f.name.replace(/_/g, ' '));
  }
  for (const d of s.doors) el('text', { x: d.center[0], y: -d.center[1] - 0.12, fill: '#375', class: 'label' }, labels, d.name.replace(/_/g, ' '));
  for (const r of s.rooms) {
    const ax = r.area.map((p) => p[0]), ay = r.area.map((p) => p[1]);
    el('text', { x: Math.min(...ax) + 0.1, y: -Math.max(...ay) + 0.25, 'text-anchor': 'start', fill: '#999', class: 'label' }, labels, r.name.replace(/_/g, ' '));
  }
  // Scale bar.
  const x0 = Math.min(...xs), y0 = Math.min(...ys) - 0.35;
  el('line', { x1: x0, x2: x0 + 1, y1: -y0, y2: -y0, stroke: '#222', 'stroke-width': 0.03 }, g);
  el('text', { x: x0 + 1.1, y: -y0 + 0.06, 'font-size': 0.16 }, g, '1 m');
}

// The driven step at time t: [t, x, y, yaw, (hx, hy)], and its index.
function stepAt(t) {
  const steps = state.check && state.check.steps;
  if (!steps || !steps.length) return null;
  const k = Math.max(0, Math.min(steps.length - 1, Math.round(t / 0.1)));
  return { k, s: steps[k] };
}
function poseAt(t) {
  const at = stepAt(t);
  return at ? at.s : null;
}

function drawDemo(svg) {
  const g = el('g', { id: 'demo-layer' }, svg);
  const c = state.check;
  if (state.human.kind === 'walking' && state.human.trajectory.length) {
    const tr = state.human.trajectory;
    el('polyline', { points: pts(tr.map((p) => [p[1], p[2]])), fill: 'none', stroke: COLORS.human, 'stroke-width': 0.03, 'stroke-dasharray': '0.08 0.05' }, g);
    tr.forEach((p, i) => {
      el('circle', { cx: p[1], cy: -p[2], r: 0.07, fill: COLORS.human, class: 'handle human-point', 'data-kind': 'human', 'data-index': i }, g);
      el('text', { x: p[1] + 0.1, y: -p[2] - 0.08, 'font-size': 0.13, fill: COLORS.human, 'pointer-events': 'none' }, g, `${p[0].toFixed(1)} s`);
    });
  }
  if (c && c.spline) el('polyline', { id: 'spline', points: pts(c.spline), fill: 'none', stroke: COLORS.demo, 'stroke-width': 0.04 }, g);
  if (state.robot.length) {
    el('polyline', { points: pts(state.robot), fill: 'none', stroke: COLORS.demo, 'stroke-width': 0.012, 'stroke-dasharray': '0.05 0.05' }, g);
  }
  if (c && c.steps) el('polyline', { id: 'driven', points: pts(c.steps.map((s) => [s[1], s[2]])), fill: 'none', stroke: COLORS.robot, 'stroke-width': 0.012 }, g);
  state.robot.forEach((p, i) => {
    const end = i === 0 || i === state.robot.length - 1;
    el('circle', { cx: p[0], cy: -p[1], r: end ? 0.09 : 0.07, fill: i === 0 ? '#222' : '#fff', stroke: COLORS.demo, 'stroke-width': 0.03, class: 'handle robot-point', 'data-kind': 'robot', 'data-index': i }, g);
  });
  if (state.robot.length >= 2) {
    const [gx, gy] = state.robot[state.robot.length - 1];
    el('text', { x: gx, y: -gy - 0.14, 'font-size': 0.16, 'text-anchor': 'middle', fill: '#222', 'pointer-events': 'none' }, g, 'goal');
    el('text', { x: state.robot[0][0], y: -state.robot[0][1] - 0.14, 'font-size': 0.16, 'text-anchor': 'middle', fill: '#222', 'pointer-events': 'none' }, g, 'start');
  }
  if (state.human.kind === 'standing' && state.human.position) {
    const [hx, hy] = state.human.position;
    el('circle', { cx: hx, cy: -hy, r: state.scene.human_radius_m, fill: COLORS.human, opacity: 0.75, class: 'handle', 'data-kind': 'standing' }, g);
  }
  // Robot and human at the slider's time.
  const t = Number($('time').value);
  const s = poseAt(t);
  if (s && !state.playback) drawBodies(g, s[1], s[2], s[3], s.length > 4 ? [s[4], s[5]] : null, state.human.kind === 'walking');
  if (c && !c.ok && c.where && c.where.place) {
    const [x, y] = c.where.place;
    const m = el('g', { id: 'offence' }, g);
    el('circle', { cx: x, cy: -y, r: 0.22, fill: 'none', stroke: '#e00', 'stroke-width': 0.05 }, m);
    el('path', { d: `M${x - 0.15},${-y - 0.15}L${x + 0.15},${-y + 0.15}M${x - 0.15},${-y + 0.15}L${x + 0.15},${-y - 0.15}`, stroke: '#e00', 'stroke-width': 0.04 }, m);
    const label = c.where.t_s !== undefined ? `t = ${c.where.t_s.toFixed(2)} s` : 'here';
    el('text', { x: x + 0.28, y: -y - 0.2, 'font-size': 0.18, fill: '#c00', 'font-weight': 'bold' }, m, label);
  }
}
function drawBodies(g, x, y, yaw, human, humanMoving) {
  const r = state.scene.robot_radius_m;
  el('circle', { id: 'robot-now', cx: x, cy: -y, r, fill: COLORS.robot, opacity: 0.6, 'pointer-events': 'none' }, g);
  el('line', { x1: x, y1: -y, x2: x + r * Math.cos(yaw), y2: -(y + r * Math.sin(yaw)), stroke: '#fff', 'stroke-width': 0.04, 'pointer-events': 'none' }, g);
  if (human && humanMoving) el('circle', { id: 'human-now', cx: human[0], cy: -human[1], r: state.scene.human_radius_m, fill: COLORS.human, opacity: 0.55, 'pointer-events': 'none' }, g);
}

function drawPlayback(svg) {
  const p = state.playback;
  if (!p) return;
  const g = el('g', { id: 'playback-layer' }, svg);
  const e = p.episode;
  if (p.demoSpline) el('polyline', { points: pts(p.demoSpline), fill: 'none', stroke: COLORS.demo, 'stroke-width': 0.04 }, g);
  if (e.human.length) el('polyline', { points: pts(e.human), fill: 'none', stroke: COLORS.human, 'stroke-width': 0.03 }, g);
  el('polyline', { id: 'playback-robot', points: pts(e.robot), fill: 'none', stroke: COLORS.robot, 'stroke-width': 0.035 }, g);
  el('circle', { cx: e.goal[0], cy: -e.goal[1], r: 0.1, fill: 'none', stroke: '#222', 'stroke-width': 0.03 }, g);
  const k = Math.min(e.robot.length - 1, Math.round(Number($('time').value) / 0.1));
  const h = e.human.length ? e.human[Math.min(e.human.length - 1, k)] : null;
  drawBodies(g, e.robot[k][0], e.robot[k][1], e.robot_yaw[k], h, true);
}

function draw() {
  const svg = $('plan');
  svg.replaceChildren();
  if (!state.scene) return;
  drawScene(svg);
  if (state.playback) drawPlayback(svg); else drawDemo(svg);
}

// ---- Mouse: draw, drag, pan, zoom ---------------------------------------------------
let gesture = null;
function onDown(evt) {
  if (evt.button !== 0) return;
  const target = evt.target;
  const w = toWorld(evt);
  if (target.classList.contains('handle') && !state.playback) {
    gesture = { kind: 'drag', what: target.dataset.kind, index: Number(target.dataset.index) };
  } else if (state.tool === 'robot' && !state.playback) {
    gesture = { kind: 'stroke', what: 'robot', stroke: [w] };
  } else if (state.tool === 'human' && !state.playback) {
    if (state.human.kind === 'standing') {
      state.human.position = [round2(w[0]), round2(w[1])];
      changed();
      return;
    }
    gesture = { kind: 'stroke', what: 'human', stroke: [w] };
  } else {
    gesture = { kind: 'pan', start: [evt.clientX, evt.clientY], view: { ...state.view } };
  }
  evt.preventDefault();
}
function onMove(evt) {
  if (!gesture) return;
  const w = toWorld(evt);
  if (gesture.kind === 'pan') {
    const r = $('plan').getBoundingClientRect();
    const scale = state.view.w / r.width;
    setView({ ...gesture.view, x: gesture.view.x - (evt.clientX - gesture.start[0]) * scale, y: gesture.view.y - (evt.clientY - gesture.start[1]) * scale });
  } else if (gesture.kind === 'stroke') {
    gesture.stroke.push(w);
    const g = $('stroke') || el('polyline', { id: 'stroke', fill: 'none', stroke: gesture.what === 'robot' ? COLORS.demo : COLORS.human, 'stroke-width': 0.03 }, $('plan'));
    g.setAttribute('points', pts(gesture.stroke));
  } else if (gesture.kind === 'drag') {
    const p = [round2(w[0]), round2(w[1])];
    if (gesture.what === 'robot') state.robot[gesture.index] = p;
    else if (gesture.what === 'human') { const q = state.human.trajectory[gesture.index]; state.human.trajectory[gesture.index] = [q[0], p[0], p[1]]; }
    else state.human.position = p;
    gesture.moved = true;
    draw();
  }
}
function onUp() {
  if (!gesture) return;
  const g = gesture;
  gesture = null;
  if (g.kind === 'stroke') {
    const simple = simplify(g.stroke);
    if (simple.length >= 2) {
      if (g.what === 'robot') state.robot = simple;
      else state.human.trajectory = retime(simple);
    }
    changed();
  } else if (g.kind === 'drag' && g.moved) {
    changed();
  }
}
function onWheel(evt) {
  evt.preventDefault();
  const factor = Math.exp(evt.deltaY * 0.0015);
  const r = $('plan').getBoundingClientRect();
  const fx = (evt.clientX - r.left) / r.width, fy = (evt.clientY - r.top) / r.height;
  const v = state.view;
  const w = Math.max(0.5, Math.min(60, v.w * factor)), h = v.h * (w / v.w);
  setView({ x: v.x + (v.w - w) * fx, y: v.y + (v.h - h) * fy, w, h });
}

function changed() {
  state.playback = null;
  updateHint();
  draw();
  scheduleCheck();
}

// ---- Time and depth ---------------------------------------------------------------------
function setupTime() {
  let end = 0;
  if (state.playback) end = (state.playback.episode.robot.length - 1) * 0.1;
  else if (state.check && state.check.steps) end = (state.check.steps.length - 1) * 0.1;
  const slider = $('time');
  slider.max = end.toFixed(1);
  if (Number(slider.value) > end) slider.value = end.toFixed(1);
  onTime();
}
let depthTimer = null, depthSeq = 0;
function onTime() {
  const t = Number($('time').value);
  $('time-label').textContent = `t = ${t.toFixed(1)} s of ${Number($('time').max).toFixed(1)} s`;
  unpublishFrame();
  draw();
  clearTimeout(depthTimer);
  depthTimer = setTimeout(requestDepth, 60);
}
// The shown frame's facts as attributes of #depth-info: data-t (the slider's
// value it was asked for), data-step (the step's index), data-pose, data-hash.
// They are removed when the slider moves or a check is asked for, and set
// again when the frame for the slider's time (and the latest check) arrives.
function unpublishFrame() {
  const info = $('depth-info');
  for (const k of ['t', 'step', 'pose', 'hash']) delete info.dataset[k];
}
async function requestDepth() {
  let pose = null, human = null, k = 0;
  const t = $('time').value;
  if (state.playback) {
    const e = state.playback.episode;
    k = Math.min(e.robot.length - 1, Math.round(Number(t) / 0.1));
    pose = [e.robot[k][0], e.robot[k][1], e.robot_yaw[k]];
    if (e.human.length) human = e.human[Math.min(e.human.length - 1, k)];
  } else {
    const at = stepAt(Number(t));
    if (!at) return;
    k = at.k;
    pose = [at.s[1], at.s[2], at.s[3]];
    if (at.s.length > 4) human = [at.s[4], at.s[5]];
  }
  const seq = ++depthSeq, asked = checksAsked;
  try {
    const d = await api('POST', '/api/depth', { scene: state.scene.name, x: pose[0], y: pose[1], yaw: pose[2], human });
    if (seq !== depthSeq) return;
    paintDepth(d);
    const info = $('depth-info');
    info.textContent = `depth camera ${d.width}×${d.height}, ${d.hfov_deg}°, at (${pose[0].toFixed(2)}, ${pose[1].toFixed(2)}), heading ${(pose[2] * 180 / Math.PI).toFixed(0)}°; frame xxh64 ${d.hash}`;
    if (asked !== checksAsked || checksAnswered !== checksAsked || t !== $('time').value) return;
    info.dataset.hash = d.hash;
    info.dataset.pose = JSON.stringify({ x: pose[0], y: pose[1], yaw: pose[2], human });
    info.dataset.step = String(k);
    info.dataset.t = t;
  } catch (e) {
    $('depth-info').textContent = e.message;
  }
}
function paintDepth(d) {
  const canvas = $('depth');
  canvas.width = d.width; canvas.height = d.height;
  const ctx = canvas.getContext('2d');
  const img = ctx.createImageData(d.width, d.height);
  d.depth_m.forEach((z, i) => {
    // Near is bright, as the report's depth images.
    const v = Math.round(255 * (1 - Math.min(z, d.max_range_m) / d.max_range_m));
    img.data[4 * i] = img.data[4 * i + 1] = img.data[4 * i + 2] = v;
    img.data[4 * i + 3] = 255;
  });
  ctx.putImageData(img, 0, 0);
}
let playTimer = null;
function togglePlay() {
  if (playTimer) { clearInterval(playTimer); playTimer = null; $('play').textContent = 'Play'; return; }
  $('play').textContent = 'Pause';
  if (Number($('time').value) >= Number($('time').max)) $('time').value = 0;
  playTimer = setInterval(() => {
    const s = $('time');
    if (Number(s.value) >= Number(s.max)) { togglePlay(); return; }
    s.value = (Number(s.value) + 0.1).toFixed(1);
    onTime();
  }, 100);
}

// ---- Scenes, scenarios, loading and saving ----------------------------------------------
function scenarioName() {
  const v = $('scenario').value;
  return v === '' ? $('scenario-name').value.trim() : v;
}
function fillScenarios() {
  const sel = $('scenario');
  const kind = state.human.kind === 'standing' ? 'static' : 'dynamic';
  const keep = sel.value;
  sel.replaceChildren();
  const fresh = document.createElement('option');
  fresh.value = ''; fresh.textContent = 'a new scenario…';
  sel.appendChild(fresh);
  for (const s of state.scenarios.filter((s) => s.scene === state.scene.name && s.human === kind)) {
    const o = document.createElement('option');
    o.value = s.name; o.textContent = s.title;
    sel.appendChild(o);
  }
  if ([...sel.options].some((o) => o.value === keep)) sel.value = keep;
  onScenario();
  const load = $('load');
  load.replaceChildren();
  const none = document.createElement('option');
  none.value = ''; none.textContent = 'a new demonstration';
  load.appendChild(none);
  for (const s of state.scenarios.filter((s) => s.scene === state.scene.name)) {
    for (const f of s.files) {
      const o = document.createElement('option');
      o.value = f.replace(/\.toml$/, ''); o.textContent = `${f} (${s.name})`;
      load.appendChild(o);
    }
  }
  if (state.loaded) load.value = state.loaded.file;
}
function onScenario() {
  const name = $('scenario').value;
  $('new-scenario').className = name === '' ? '' : 'hidden';
  const s = state.scenarios.find((x) => x.name === name);
  if (s && !state.loaded) $('description').value = s.description;
  if (!state.loaded) $('file').value = nextFileName(scenarioName());
}
function nextFileName(scenario) {
  if (!scenario) return '';
  const taken = new Set(state.scenarios.flatMap((s) => s.files));
  for (let n = 1; ; ++n) if (!taken.has(`${scenario}_${n}.toml`)) return `${scenario}_${n}`;
}
async function chooseScene(name) {
  state.scene = await api('GET', `/api/scene?name=${encodeURIComponent(name)}`);
  $('scene').value = name;
  state.robot = []; state.human.position = null; state.human.trajectory = []; state.loaded = null;
  state.check = null; state.playback = null;
  fillScenarios();
  fit();
  changed();
}
async function loadDemonstration(file) {
  if (!file) { state.loaded = null; await chooseScene(state.scene.name); return; }
  const r = await api('GET', `/api/demonstration?file=${encodeURIComponent(file)}`);
  if (r.demo.scene !== state.scene.name) await chooseScene(r.demo.scene);
  const d = r.demo;
  state.loaded = { file: r.file, demo: d };
  state.robot = d.robot.path.map((p) => [p[0], p[1]]);
  $('cruise').value = d.robot.cruise_speed_mps;
  $('delay').value = d.robot.start_delay_s || 0;
  if (d.human.position) { setHumanKind('standing'); state.human.position = d.human.position; }
  else { setHumanKind('walking'); state.human.trajectory = d.human.trajectory.map((p) => [...p]); }
  fillScenarios();
  $('scenario').value = d.scenario;
  onScenario();
  $('description').value = d.description;
  $('file').value = r.file;
  $('load').value = r.file;
  setTool('pan');  // a stray drag must not replace the loaded path
  $('save-result').className = 'small';
  $('save-result').textContent = `editing ${r.file}.toml`;
  changed();
}
function setHumanKind(kind) {
  state.human.kind = kind;
  document.querySelector(`input[name=human][value=${kind}]`).checked = true;
}
async function save(overwrite = false) {
  const body = { demo: demoJson(), file: $('file').value.trim(), overwrite };
  if ($('scenario').value === '') body.title = $('scenario-title').value.trim();
  const out = $('save-result');
  try {
    const r = await api('POST', '/api/save', body);
    // The page's state is brought up to date before the result is shown: a
    // demonstration loaded meanwhile must not get this one's scenario.
    state.scenarios = await api('GET', '/api/scenarios');
    state.loaded = { file: r.file.replace(/\.toml$/, ''), demo: body.demo };
    fillScenarios();
    $('scenario').value = r.scenario;
    onScenario();
    out.className = 'small';
    out.textContent = r.message;
  } catch (e) {
    if (e.status === 409 && !overwrite && window.confirm(`${e.message}. Overwrite it?`)) return save(true);
    out.className = 'small error';
    out.textContent = e.message;
  }
}

// ---- Training and playback --------------------------------------------------------------
async function train() {
  const scenario = $('scenario').value;
  if (!scenario) { $('train-status').textContent = 'save the demonstration into a scenario first'; return; }
  const name = `${scenario}-${new Date().toISOString().replace(/[^0-9]/g, '').slice(0, 14)}`;
  try {
    const r = await api('POST', '/api/train', { name, scenarios: [scenario] });
    $('manifest').textContent = r.manifest_text;
    $('train-status').textContent = `started: ${r.manifest} → ${r.run}`;
    state.trainNext = 0;
    clearInterval(state.trainTimer);
    state.trainTimer = setInterval(pollTraining, 1000);
  } catch (e) {
    $('train-status').textContent = e.message;
  }
}
async function pollTraining() {
  const r = await api('GET', `/api/train?since=${state.trainNext}`);
  state.trainNext = r.next;
  const status = $('train-status');
  for (const line of r.lines) {
    if (line.event === 'progress') status.textContent = `${line.job}: ${line.done} / ${line.total} ${line.unit}`;
    else if (line.event) status.textContent = `${line.event} ${line.job}`;
  }
  if (!r.running && r.exit_code !== undefined) {
    clearInterval(state.trainTimer);
    status.textContent = r.exit_code === 0 ? `done: ${r.run}` : `the runner stopped with exit code ${r.exit_code}: ${(r.lines.at(-1) || {}).text || ''}`;
    status.dataset.exit = r.exit_code;
    await loadRuns(r.exit_code === 0 ? `studio-runs/${r.name}` : undefined);
  }
}
async function loadRuns(select) {
  state.runs = await api('GET', '/api/runs');
  const sel = $('run');
  sel.replaceChildren();
  for (const run of state.runs) {
    const o = document.createElement('option');
    o.value = run.run; o.textContent = run.run;
    sel.appendChild(o);
  }
  if (select) sel.value = select;
  fillJobs();
}
function fillJobs() {
  const run = (state.runs || []).find((r) => r.run === $('run').value);
  const sel = $('job');
  sel.replaceChildren();
  for (const j of run ? run.jobs : []) {
    const o = document.createElement('option');
    o.value = `${j.stage}:${j.key}`; o.textContent = `${j.name} (${j.log})`;
    sel.appendChild(o);
  }
  const scenarioJob = run && run.jobs.find((j) => j.stage === 'eval' && j.name.includes('scenarios'));
  if (scenarioJob) sel.value = `${scenarioJob.stage}:${scenarioJob.key}`;
  loadEpisodes();
}
async function loadEpisodes() {
  const sel = $('episode');
  sel.replaceChildren();
  if (!$('job').value) return;
  const [stage, key] = $('job').value.split(':');
  const r = await api('GET', `/api/episodes?run=${encodeURIComponent($('run').value)}&stage=${stage}&job=${key}`);
  state.episodes = r;
  r.episodes.forEach((e, i) => {
    const o = document.createElement('option');
    o.value = i; o.textContent = `${e.episode}: ${e.scenario || e.scene} (${e.outcome})`;
    sel.appendChild(o);
  });
  await showEpisode();
}
async function showEpisode() {
  const e = state.episodes && state.episodes.episodes[Number($('episode').value)];
  if (!e) return;
  if (e.scene !== state.scene.name) {
    state.scene = await api('GET', `/api/scene?name=${encodeURIComponent(e.scene)}`);
    $('scene').value = e.scene;
    fit();
  }
  let demoSpline = null;
  let info = `${e.outcome}${e.collided_with !== 'none' ? ` (${e.collided_with})` : ''}, ${e.steps} steps`;
  if (e.demonstration) {
    // The eval job names the file relative to its manifest; the studio reads demonstrations/ only.
    const file = e.demonstration.split('/').pop().replace(/\.toml$/, '');
    const d = await api('GET', `/api/demonstration?file=${encodeURIComponent(file)}`);
    const c = await api('POST', '/api/check', { demo: d.demo });
    demoSpline = c.spline;
    const f = state.episodes.frechet.find((x) => x.scenario === e.scenario && x.episode === e.episode && state.episodes.job.startsWith(`eval/${x.config}/seed`));
    if (f) info += `; t* = ${f.t_star.toFixed(3)}, f(t*) = ${f.f_t_star_m.toFixed(3)} m`;
    info += `; demonstration ${file}.toml`;
  }
  $('episode-info').textContent = info;
  state.playback = { episode: e, demoSpline };
  updateHint();
  $('time').value = 0;
  setupTime();
}

// The walking speed applies to a walking human only; the tool's name follows the kind.
function updateHumanControls() {
  const walking = state.human.kind === 'walking';
  for (const id of ['human-speed', 'human-start']) $(id).disabled = !walking;
  $('tool-human').textContent = walking ? 'Draw human walk' : 'Place human';
}
function updateHint() {
  updateHumanControls();
  const hints = {
    pan: 'Drag to pan, wheel to zoom; drag a point to move it.',
    robot: 'Press at the start and drag to the goal; the stroke becomes control points you can drag.',
    human: state.human.kind === 'standing' ? 'Click where the human stands.' : 'Draw the human’s walk; times follow from the speed.',
  };
  $('hint').textContent = state.playback ? 'Playback: robot blue, demonstration orange, human red. Edit anything to return.' : hints[state.tool];
  $('plan').classList.toggle('drawing', state.tool !== 'pan');
}
function setTool(tool) {
  state.tool = tool;
  for (const b of document.querySelectorAll('.tool')) b.classList.toggle('active', b.dataset.tool === tool);
  updateHint();
}

async function main() {
  const svg = $('plan');
  svg.addEventListener('mousedown', onDown);
  window.addEventListener('mousemove', onMove);
  window.addEventListener('mouseup', onUp);
  svg.addEventListener('wheel', onWheel, { passive: false });
  for (const b of document.querySelectorAll('.tool')) b.addEventListener('click', () => setTool(b.dataset.tool));
  $('fit').addEventListener('click', fit);
  $('scene').addEventListener('change', () => chooseScene($('scene').value));
  $('load').addEventListener('change', () => loadDemonstration($('load').value));
  for (const r of document.querySelectorAll('input[name=human]')) {
    r.addEventListener('change', () => { state.human.kind = r.value; setTool('human'); fillScenarios(); changed(); });
  }
  for (const id of ['cruise', 'delay']) $(id).addEventListener('change', changed);
  for (const id of ['human-speed', 'human-start']) {
    $(id).addEventListener('change', () => {
      if (state.human.trajectory.length) state.human.trajectory = retime(state.human.trajectory.map((p) => [p[1], p[2]]));
      changed();
    });
  }
  $('scenario').addEventListener('change', onScenario);
  $('scenario-name').addEventListener('input', () => { $('file').value = nextFileName(scenarioName()); });
  $('time').addEventListener('input', onTime);
  $('play').addEventListener('click', togglePlay);
  $('save').addEventListener('click', () => save(false));
  $('train').addEventListener('click', train);
  $('run').addEventListener('change', fillJobs);
  $('job').addEventListener('change', loadEpisodes);
  $('episode').addEventListener('change', showEpisode);
  window.addEventListener('resize', () => state.scene && fit());

  const scenes = await api('GET', '/api/scenes');
  state.scenarios = await api('GET', '/api/scenarios');
  for (const s of scenes) {
    const o = document.createElement('option');
    o.value = s; o.textContent = s.replace(/_/g, ' ');
    $('scene').appendChild(o);
  }
  setTool('robot');
  await chooseScene(scenes.includes('living_room') ? 'living_room' : scenes[0]);
  await loadRuns();
  document.body.dataset.ready = '1';
}
main().catch((e) => { document.body.dataset.error = e.message; $('hint').textContent = e.message; });
