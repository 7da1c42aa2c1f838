// Fig. 5/8-like trajectory plots, written as SVG by hand: one scale factor for
// x and y gives an exact equal aspect ratio in metres, furniture polygons are
// filled paths, and the red shading follows human_in_view point by point.
// Every coordinate is printed with fixed precision so output is reproducible.

export const COLOURS = {
  wall: '#222222', furniture: '#9a6235', furnitureEdge: '#5e3818', furnitureText: '#3b2410',
  room: '#f6f3ec', roomText: '#9b9384', demo: '#ff8c1a', robot: '#1f5fbf', inView: '#e0262b',
  human: '#d11f1f', start: '#000000', goal: '#1f5fbf',
};

export function escapeXml(s) {
  return String(s).replace(/[&<>"']/g, (c) => ({ '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' }[c]));
}

const f2 = (v) => {
  const s = v.toFixed(2);
  return s === '-0.00' ? '0.00' : s;
};

const wallPoints = (w) => (Array.isArray(w) ? w : w.polygon);

function bounds(scene, extra) {
  let xmin = Infinity, ymin = Infinity, xmax = -Infinity, ymax = -Infinity;
  const eat = (pts) => {
    for (const [x, y] of pts) {
      xmin = Math.min(xmin, x); xmax = Math.max(xmax, x);
      ymin = Math.min(ymin, y); ymax = Math.max(ymax, y);
    }
  };
  scene.walls.forEach((w) => eat(wallPoints(w)));
  scene.rooms.forEach((r) => eat(r.polygon));
  scene.furniture.forEach((f) => eat(f.polygon));
  extra.forEach(eat);
  return { xmin, ymin, xmax, ymax };
}

const PAD_M = 0.15;

// The extent a cell shows, in metres: the bounds with a margin on every side.
export function extentM(b, padM = PAD_M) {
  return { wM: b.xmax - b.xmin + 2 * padM, hM: b.ymax - b.ymin + 2 * padM };
}

// Maps metres to pixels with one scale for both axes (y up in the world, down in SVG).
function projector(b, pxPerM, padM) {
  const { wM, hM } = extentM(b, padM);
  const s = pxPerM;
  return {
    s, widthPx: wM * s, heightPx: hM * s, wM, hM,
    x: (x) => (x - b.xmin + padM) * s,
    y: (y) => (b.ymax + padM - y) * s,
  };
}

const pathOf = (pts, P, close = false) =>
  pts.map(([x, y], k) => `${k ? 'L' : 'M'}${f2(P.x(x))},${f2(P.y(y))}`).join('') + (close ? 'Z' : '');

function centroid(poly) {
  let a = 0, cx = 0, cy = 0;
  for (let k = 0; k < poly.length; k++) {
    const [x0, y0] = poly[k];
    const [x1, y1] = poly[(k + 1) % poly.length];
    const w = x0 * y1 - x1 * y0;
    a += w; cx += (x0 + x1) * w; cy += (y0 + y1) * w;
  }
  if (Math.abs(a) < 1e-12) {
    const n = poly.length;
    return [poly.reduce((s, p) => s + p[0], 0) / n, poly.reduce((s, p) => s + p[1], 0) / n];
  }
  return [cx / (3 * a), cy / (3 * a)];
}

function star(cx, cy, rOuter) {
  const pts = [];
  for (let k = 0; k < 10; k++) {
    const r = k % 2 ? rOuter * 0.45 : rOuter;
    const a = -Math.PI / 2 + (k * Math.PI) / 5;
    pts.push(`${f2(cx + r * Math.cos(a))},${f2(cy + r * Math.sin(a))}`);
  }
  return pts.join(' ');
}

function isStatic(human) {
  return human.every(([x, y]) => Math.abs(x - human[0][0]) < 1e-6 && Math.abs(y - human[0][1]) < 1e-6);
}

// Runs of consecutive robot points with the human in view, as polylines.
function inViewRuns(robot, inView) {
  const runs = [];
  let cur = null;
  for (let k = 0; k < robot.length; k++) {
    if (inView[k]) {
      if (!cur) {
        cur = k > 0 ? [midpoint(robot[k - 1], robot[k])] : [];
        runs.push(cur);
      }
      cur.push(robot[k]);
    } else if (cur) {
      cur.push(midpoint(robot[k - 1], robot[k]));
      cur = null;
    }
  }
  return runs.filter((r) => r.length >= 2 || r.length === 1);
}

function isPrefix(a, b) {
  if (a.length > b.length) return false;
  return a.every((p, k) => Math.abs(p[0] - b[k][0]) < 1e-9 && Math.abs(p[1] - b[k][1]) < 1e-9);
}

const midpoint = (a, b) => [(a[0] + b[0]) / 2, (a[1] + b[1]) / 2];

const HUMAN_RADIUS_M = 0.25;
// Advance of one character of the 8 px labels (DejaVu Sans averages 0.6 em; a little more, to be safe).
const LABEL_CHAR_PX = 5.2;
const clamp = (v, lo, hi) => Math.min(Math.max(v, lo), hi);

function humanMarks(human, P, { strong }) {
  if (human.length === 0) return '';
  const opacity = strong ? 1 : 0.45;
  if (isStatic(human)) {
    return `<circle class="human human-static" cx="${f2(P.x(human[0][0]))}" cy="${f2(P.y(human[0][1]))}" r="${f2(Math.max(HUMAN_RADIUS_M * P.s, 3))}" fill="${COLOURS.human}" fill-opacity="${strong ? 0.85 : 0.35}" stroke="#7a0b0b" stroke-width="0.8"/>`;
  }
  const d = pathOf(human, P);
  const [xa, ya] = human[human.length - 2].map((v, i) => (i ? P.y(v) : P.x(v)));
  const [xb, yb] = human[human.length - 1].map((v, i) => (i ? P.y(v) : P.x(v)));
  const len = Math.hypot(xb - xa, yb - ya) || 1;
  const ux = (xb - xa) / len, uy = (yb - ya) / len;
  const head = 8;
  const tip = [xb + ux * 2, yb + uy * 2];
  const left = [tip[0] - ux * head - uy * head * 0.55, tip[1] - uy * head + ux * head * 0.55];
  const right = [tip[0] - ux * head + uy * head * 0.55, tip[1] - uy * head - ux * head * 0.55];
  return `<g class="human human-walking" opacity="${opacity}"><path d="${d}" fill="none" stroke="${COLOURS.human}" stroke-width="${strong ? 2 : 1.2}" stroke-dasharray="5 3"/>`
    + `<polygon points="${[tip, left, right].map((p) => `${f2(p[0])},${f2(p[1])}`).join(' ')}" fill="${COLOURS.human}"/>`
    + `<circle cx="${f2(P.x(human[0][0]))}" cy="${f2(P.y(human[0][1]))}" r="2.5" fill="${COLOURS.human}"/></g>`;
}

// The furniture's names, each whole inside the cell: a piece in a corner has its
// name moved inside, and a name that would cover an earlier one is moved off it
// (up or down, or sideways when upright) where there is room.
function furnitureNames(scene, P) {
  const placed = [];
  const overlaps = (b) => placed.some((q) => b.x0 < q.x1 && q.x0 < b.x1 && b.y0 < q.y1 && q.y0 < b.y1);
  const out = [];
  for (const f of scene.furniture) {
    const [cx, cy] = centroid(f.polygon);
    const xs = f.polygon.map((p) => p[0]), ys = f.polygon.map((p) => p[1]);
    const wPx = (Math.max(...xs) - Math.min(...xs)) * P.s, hPx = (Math.max(...ys) - Math.min(...ys)) * P.s;
    // Tall, narrow pieces (a cupboard along a wall) get their name upright along them.
    const upright = hPx > 1.5 * wPx && f.name.length * 4.6 > wPx;
    const half = (f.name.length * LABEL_CHAR_PX) / 2 + 1;
    const along = (v, size) => clamp(v, Math.min(half, size / 2), Math.max(size - half, size / 2));
    const at = (shift) => {
      const x = upright ? clamp(P.x(cx) + shift, 7, P.widthPx - 4) : along(P.x(cx), P.widthPx);
      const y = upright ? along(P.y(cy), P.heightPx) : clamp(P.y(cy) + shift, 6, P.heightPx - 6);
      const box = upright ? { x0: x - 6, x1: x + 4, y0: y - half, y1: y + half } : { x0: x - half, x1: x + half, y0: y - 5, y1: y + 5 };
      return { x, y, box };
    };
    const spot = [0, 10, -10, 20, -20].map(at).find((c) => !overlaps(c.box)) ?? at(0);
    placed.push(spot.box);
    const x = f2(spot.x), y = f2(spot.y);
    const place = upright ? `x="${x}" y="${y}" dy="3" transform="rotate(-90 ${x} ${y})"` : `x="${x}" y="${y}" dy="3"`;
    out.push(`<text class="furniture-name" ${place} text-anchor="middle" font-size="8" fill="white" stroke="${COLOURS.furnitureText}" stroke-width="2" paint-order="stroke">${escapeXml(f.name)}</text>`);
  }
  return out.join('');
}

// The floor plan: rooms and their names, furniture, walls (furniture names go on top, last).
function sceneMarks(scene, P) {
  const out = [];
  for (const room of scene.rooms) {
    out.push(`<path class="room" d="${pathOf(room.polygon, P, true)}" fill="${COLOURS.room}" stroke="none"/>`);
  }
  for (const room of scene.rooms) {
    // Centred under the room's top edge: corners are where furniture stands.
    const top = Math.max(...room.polygon.map((p) => p[1]));
    const xs = room.polygon.map((p) => p[0]);
    const mid = (Math.min(...xs) + Math.max(...xs)) / 2;
    out.push(`<text class="room-name" x="${f2(P.x(mid))}" y="${f2(P.y(top) + 11)}" text-anchor="middle" font-size="8" fill="${COLOURS.roomText}">${escapeXml(room.name)}</text>`);
  }
  for (const f of scene.furniture) {
    out.push(`<path class="furniture" d="${pathOf(f.polygon, P, true)}" fill="${COLOURS.furniture}" fill-opacity="0.75" stroke="${COLOURS.furnitureEdge}" stroke-width="0.8"/>`);
  }
  const wallPx = Math.max(2, 0.08 * P.s);
  for (const w of scene.walls) {
    if (Array.isArray(w)) {
      out.push(`<path class="wall" d="${pathOf(w, P)}" fill="none" stroke="${COLOURS.wall}" stroke-width="${f2(wallPx)}" stroke-linecap="square" stroke-linejoin="miter"/>`);
    } else {
      out.push(`<path class="wall" d="${pathOf(w.polygon, P, true)}" fill="${COLOURS.wall}" stroke="${COLOURS.wall}" stroke-width="0.6"/>`);
    }
  }
  return out.join('');
}

// Each distinct start (a dot) and goal (a star) of the episodes, once.
function startAndGoalMarks(episodes, P) {
  const marks = [];
  const starts = new Set(), goals = new Set();
  for (const e of episodes) {
    const sk = `${f2(P.x(e.start[0]))},${f2(P.y(e.start[1]))}`;
    if (!starts.has(sk)) {
      starts.add(sk);
      marks.push(`<circle class="start" cx="${f2(P.x(e.start[0]))}" cy="${f2(P.y(e.start[1]))}" r="3.2" fill="${COLOURS.start}"/>`);
    }
    const gk = `${f2(P.x(e.goal[0]))},${f2(P.y(e.goal[1]))}`;
    if (!goals.has(gk)) {
      goals.add(gk);
      marks.push(`<polygon class="goal" points="${star(P.x(e.goal[0]), P.y(e.goal[1]), 7)}" fill="${COLOURS.goal}" stroke="white" stroke-width="0.8"/>`);
    }
  }
  return marks;
}

// One cell of the grid: the floor plan with the demonstration and every episode,
// drawn at pxPerM pixels per metre (the caller gives every cell the same).
export function trajectoryCell(entry, { id, pxPerM, padM = PAD_M, bounds: b }) {
  const P = projector(b, pxPerM, padM);
  const scene = entry.scene;
  const out = [];
  out.push(`<svg xmlns="http://www.w3.org/2000/svg" id="${escapeXml(id)}" class="traj" role="img" width="${f2(P.widthPx)}" height="${f2(P.heightPx)}" viewBox="0 0 ${f2(P.widthPx)} ${f2(P.heightPx)}" data-extent-m="${f2(P.wM)} ${f2(P.hM)}" data-px-per-m="${P.s.toFixed(4)}" data-config="${escapeXml(entry.config)}" data-scenario="${escapeXml(entry.scenario)}" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">`);
  out.push(`<title>${escapeXml(`${entry.title}: ${entry.config}, ${entry.episodes.length} episodes`)}</title>`);
  out.push(`<rect width="100%" height="100%" fill="white"/>`);
  out.push(sceneMarks(scene, P));
  out.push(`<path class="demonstration" d="${pathOf(entry.demonstration, P)}" fill="none" stroke="${COLOURS.demo}" stroke-width="3.2" stroke-linecap="round" stroke-linejoin="round" opacity="0.95"/>`);
  // Episode humans that replay the demonstration's human (or a prefix of it, when
  // the episode ended early) are not drawn twice.
  const humansSeen = new Set();
  for (const e of entry.episodes) {
    const key = JSON.stringify(e.human);
    if (humansSeen.has(key) || isPrefix(e.human, entry.human_demo)) continue;
    humansSeen.add(key);
    out.push(humanMarks(e.human, P, { strong: false }));
  }
  out.push(humanMarks(entry.human_demo, P, { strong: true }));
  for (const e of entry.episodes) {
    if (e.robot.length >= 2) {
      out.push(`<path class="robot" d="${pathOf(e.robot, P)}" fill="none" stroke="${COLOURS.robot}" stroke-width="1.3" stroke-opacity="0.75" stroke-linejoin="round"/>`);
    }
    for (const run of inViewRuns(e.robot, e.human_in_view)) {
      if (run.length >= 2) {
        out.push(`<path class="in-view" d="${pathOf(run, P)}" fill="none" stroke="${COLOURS.inView}" stroke-width="2.2" stroke-opacity="0.8" stroke-linecap="round" stroke-linejoin="round"/>`);
      } else {
        out.push(`<circle class="in-view" cx="${f2(P.x(run[0][0]))}" cy="${f2(P.y(run[0][1]))}" r="1.4" fill="${COLOURS.inView}" fill-opacity="0.8"/>`);
      }
    }
    out.push(endMarks(e, P));
  }
  // Furniture names above the trajectories so they stay readable.
  out.push(furnitureNames(scene, P));
  out.push(...startAndGoalMarks(entry.episodes, P));
  out.push(scaleBar(P));
  out.push('</svg>');
  return out.join('');
}

// A one-metre scale bar instead of axes.
function scaleBar(P) {
  const sx = 6, sy = P.heightPx - 6;
  return `<g class="scale-bar"><path d="M${f2(sx)},${f2(sy)}H${f2(sx + P.s)}" stroke="#111" stroke-width="2"/><text x="${f2(sx + P.s / 2)}" y="${f2(sy - 4)}" text-anchor="middle" font-size="8" fill="#111">1 m</text></g>`;
}

function endMarks(e, P) {
  const [ex, ey] = e.robot[e.robot.length - 1];
  if (e.outcome === 'collision') {
    const cx = P.x(ex), cy = P.y(ey), r = 3.2;
    return `<path class="end-collision" d="M${f2(cx - r)},${f2(cy - r)}L${f2(cx + r)},${f2(cy + r)}M${f2(cx - r)},${f2(cy + r)}L${f2(cx + r)},${f2(cy - r)}" stroke="#111" stroke-width="1.4"/>`;
  }
  if (e.outcome === 'timeout') {
    return `<circle class="end-timeout" cx="${f2(P.x(ex))}" cy="${f2(P.y(ey))}" r="3" fill="white" stroke="#111" stroke-width="1.2"/>`;
  }
  return '';
}

// The persona overlay of one scenario: the floor plan, the scenario's human, every persona's
// demonstrations (dashed, a colour per persona) and every row controller's robot paths (a colour
// per row), at pxPerM pixels per metre (the caller gives every cell the same).
// scene: trajectories.json's scene; humanDemo: its human_demo; references: [{persona, colour, drawn}];
// rows: [{config, colour, episodes}] (trajectories.json's episodes).
export function personaCell({ scenario, title, scene, humanDemo, references, rows }, { id, pxPerM, padM = PAD_M, bounds: b }) {
  const P = projector(b, pxPerM, padM);
  const out = [];
  const episodes = rows.reduce((a, r) => a + r.episodes.length, 0);
  out.push(`<svg xmlns="http://www.w3.org/2000/svg" id="${escapeXml(id)}" class="persona-traj" role="img" width="${f2(P.widthPx)}" height="${f2(P.heightPx)}" viewBox="0 0 ${f2(P.widthPx)} ${f2(P.heightPx)}" data-extent-m="${f2(P.wM)} ${f2(P.hM)}" data-px-per-m="${P.s.toFixed(4)}" data-scenario="${escapeXml(scenario)}" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">`);
  out.push(`<title>${escapeXml(`${title}: ${references.length} demonstrations, ${rows.length} controllers, ${episodes} episodes`)}</title>`);
  out.push(`<rect width="100%" height="100%" fill="white"/>`);
  out.push(sceneMarks(scene, P));
  out.push(humanMarks(humanDemo, P, { strong: true }));
  for (const r of rows) {
    for (const e of r.episodes) {
      if (e.robot.length >= 2) {
        out.push(`<path class="robot" data-config="${escapeXml(r.config)}" d="${pathOf(e.robot, P)}" fill="none" stroke="${r.colour}" stroke-width="1.4" stroke-opacity="0.85" stroke-linejoin="round"/>`);
      }
      out.push(endMarks(e, P));
    }
  }
  // The demonstrations above the robots: they are what the robots are measured against.
  for (const ref of references) {
    out.push(`<path class="persona-demo" data-persona="${escapeXml(ref.persona)}" d="${pathOf(ref.drawn, P)}" fill="none" stroke="${ref.colour}" stroke-width="2.4" stroke-dasharray="6 3" stroke-linecap="round" stroke-linejoin="round" opacity="0.95"/>`);
  }
  out.push(furnitureNames(scene, P));
  out.push(...startAndGoalMarks(rows.flatMap((r) => r.episodes), P));
  out.push(scaleBar(P));
  out.push('</svg>');
  return out.join('');
}

// The extent shared by every cell of one scenario row, so cells compare directly.
export function rowBounds(entries, more = []) {
  // Cells of a row may show different scenes (the ablations remove furniture): take them all.
  const extra = [...more];
  for (const e of entries) {
    extra.push(...e.scene.walls.map(wallPoints), ...e.scene.rooms.map((r) => r.polygon), ...e.scene.furniture.map((f) => f.polygon));
    extra.push(e.demonstration, e.human_demo);
    for (const ep of e.episodes) extra.push(ep.robot, ep.human, [ep.start, ep.goal]);
  }
  return bounds(entries[0].scene, extra);
}

export function legendSvg() {
  const items = [];
  let x = 8;
  const add = (mark, label, w) => {
    items.push(`<g transform="translate(${x},0)">${mark}<text x="30" y="16" font-size="11" fill="#222">${escapeXml(label)}</text></g>`);
    x += w;
  };
  add(`<path d="M2,12H22" stroke="${COLOURS.demo}" stroke-width="3.2"/>`, 'demonstration', 134);
  add(`<path d="M2,12H22" stroke="${COLOURS.robot}" stroke-width="1.6"/>`, 'robot', 76);
  add(`<path d="M2,12H22" stroke="${COLOURS.inView}" stroke-width="2.2" stroke-opacity="0.8"/>`, 'robot, human in view', 174);
  add(`<circle cx="12" cy="12" r="6" fill="${COLOURS.human}" fill-opacity="0.85"/>`, 'static human', 122);
  add(`<path d="M2,12H18" stroke="${COLOURS.human}" stroke-width="2" stroke-dasharray="5 3"/><polygon points="24,12 16,7.6 16,16.4" fill="${COLOURS.human}"/>`, 'walking human', 134);
  add(`<circle cx="12" cy="12" r="3.2" fill="#000"/>`, 'start', 70);
  add(`<polygon points="${star(12, 12, 7)}" fill="${COLOURS.goal}"/>`, 'goal', 66);
  add(`<path d="M8.8,8.8L15.2,15.2M8.8,15.2L15.2,8.8" stroke="#111" stroke-width="1.4"/>`, 'collision', 94);
  add(`<circle cx="12" cy="12" r="3" fill="white" stroke="#111" stroke-width="1.2"/>`, 'timeout', 84);
  add(`<rect x="3" y="5" width="18" height="14" fill="${COLOURS.furniture}" fill-opacity="0.75" stroke="${COLOURS.furnitureEdge}"/>`, 'furniture', 100);
  add(`<path d="M2,12H22" stroke="${COLOURS.wall}" stroke-width="3"/>`, 'wall', 64);
  return `<svg xmlns="http://www.w3.org/2000/svg" id="fig-trajectories-legend" width="${x + 8}" height="24" viewBox="0 0 ${x + 8} 24" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">${items.join('')}</svg>`;
}
