// The persona cross-evaluation (persona_matrix.json of the personas stage): the
// heatmaps (hand-written SVG), the per-scenario figures, the CSV rows and the
// trajectory overlays. Pure functions of the input; fixed number formatting.
import { escapeXml as esc, extentM, personaCell, rowBounds } from './trajectories.mjs';

// The persona a row controller learned from: VAE-HA-P learned from persona P,
// VAE-HA from the paper's demonstrations ("paper"); any other row has none.
export function personaOfRow(row) {
  if (row === 'VAE-HA') return 'paper';
  return row.startsWith('VAE-HA-') ? row.slice('VAE-HA-'.length) : null;
}

export const cellOf = (matrix, row, column, scenario, metric) =>
  matrix.cells.find((c) => c.row === row && c.column === column && c.scenario === scenario && c.metric === metric) ?? null;

// Flat rows for tables/persona_matrix.csv, in the matrix's order of rows, columns, scenarios (pooled first).
export const MATRIX_COLUMNS = ['row', 'column', 'diagonal', 'scenario', 'metric', 'unit', 'seeds', 'episodes', 'mean', 'mean_ci_lo', 'mean_ci_hi'];
export function matrixRows(matrix) {
  const out = [];
  for (const row of matrix.rows) {
    for (const column of matrix.columns) {
      for (const scenario of [null, ...matrix.scenarios]) {
        for (const c of matrix.cells.filter((x) => x.row === row && x.column === column && x.scenario === scenario)) {
          out.push({ row, column, diagonal: personaOfRow(row) === column, scenario, metric: c.metric, unit: c.unit, seeds: c.seeds,
            episodes: c.episodes, mean: c.mean.point, mean_ci_lo: c.mean.ci[0], mean_ci_hi: c.mean.ci[1] });
        }
      }
    }
  }
  return out;
}

export const REFERENCE_COLUMNS = ['persona', 'scenario', 'file', 'side', 'obstacle_side', 'closest_m'];
export const referenceRows = (matrix) => matrix.references.map((r) => Object.fromEntries(REFERENCE_COLUMNS.map((k) => [k, r[k]])));
export const EPISODE_COLUMNS = ['row', 'seed', 'scenario', 'file', 'outcome', 'side', 'obstacle_side', 'closest_m'];
export const episodeRows = (matrix) => matrix.episodes.map((r) => Object.fromEntries(EPISODE_COLUMNS.map((k) => [k, r[k]])));

// Sequential blues: light = far from the persona, dark = close to it.
const STOPS = [[247, 251, 255], [107, 174, 214], [8, 48, 107]];
function shade(t) {
  const u = Math.min(Math.max(t, 0), 1) * (STOPS.length - 1);
  const k = Math.min(Math.floor(u), STOPS.length - 2), f = u - k;
  return `#${STOPS[k].map((a, i) => Math.round(a + f * (STOPS[k + 1][i] - a)).toString(16).padStart(2, '0')).join('')}`;
}

// Text advance estimates (DejaVu Sans averages 0.6 em; a little more, to be safe).
const textPx = (s, size) => Math.ceil(String(s).length * size * 0.64);

// One heatmap: rows = controllers, columns = personas, pooled over the scenarios.
// kind: 'side_agreement' (share, higher = closer) or 'f_t_star_m' (metres, lower = closer).
export function heatmapSvg(matrix, kind, colours) {
  const share = kind === 'side_agreement';
  const cells = matrix.rows.flatMap((row) => matrix.columns.map((column) => ({ row, column, c: cellOf(matrix, row, column, null, kind) })));
  const fMax = share ? 1 : Math.max(0.1, Math.ceil(10 * Math.max(0, ...cells.map((x) => x.c?.mean.point ?? 0))) / 10);
  const closeness = (v) => (share ? v : 1 - v / fMax);
  const fmt = (v) => (v === null ? '–' : share ? `${(100 * v).toFixed(1)} %` : `${v.toFixed(3)} m`);
  const fmtCi = (lo, hi) => (lo === null || hi === null ? '' : share ? `[${(100 * lo).toFixed(1)}, ${(100 * hi).toFixed(1)}]` : `[${lo.toFixed(3)}, ${hi.toFixed(3)}]`);
  const labelW = 24 + Math.max(...matrix.rows.map((r) => textPx(r, 12)));
  const cellW = Math.max(120, 12 + Math.max(...matrix.columns.map((c) => textPx(c, 12))));
  const cellH = 44, headH = 34, legendH = 40;
  // Wide enough for the colour scale and its words (steps x 16 px, then up to 200 px of text).
  const width = Math.max(labelW + cellW * matrix.columns.length + 8, labelW + 160 + 10 + 210);
  const height = headH + cellH * matrix.rows.length + legendH;
  const id = `fig-persona-${share ? 'side' : 'ftstar'}`;
  const out = [];
  out.push(`<svg xmlns="http://www.w3.org/2000/svg" class="persona-heatmap" id="${id}-svg" role="img" width="${width}" height="${height}" viewBox="0 0 ${width} ${height}" font-family="DejaVu Sans, Liberation Sans, Arial, sans-serif">`);
  out.push(`<title>${share ? 'Side agreement' : 'f(t*)'} of each controller (row) with each persona (column), pooled over the scenarios</title>`);
  out.push(`<text x="${labelW + (cellW * matrix.columns.length) / 2}" y="12" text-anchor="middle" font-size="11" fill="#444">demonstrations of persona</text>`);
  matrix.columns.forEach((column, j) => {
    out.push(`<text class="col-label" x="${labelW + j * cellW + cellW / 2}" y="${headH - 8}" text-anchor="middle" font-size="12" font-weight="600" fill="#1b1b1b">${esc(column)}</text>`);
  });
  matrix.rows.forEach((row, i) => {
    const y = headH + i * cellH;
    out.push(`<rect x="4" y="${y + cellH / 2 - 5}" width="10" height="10" fill="${colours.get(row) ?? '#888'}" stroke="rgba(0,0,0,0.35)"/>`);
    out.push(`<text class="row-label" x="19" y="${y + cellH / 2 + 4}" font-size="12" fill="#1b1b1b">${esc(row)}</text>`);
  });
  for (const { row, column, c } of cells) {
    const i = matrix.rows.indexOf(row), j = matrix.columns.indexOf(column);
    const x = labelW + j * cellW, y = headH + i * cellH;
    const v = c?.mean.point ?? null;
    const t = v === null ? null : closeness(v);
    const diagonal = personaOfRow(row) === column;
    const fill = t === null ? '#eeeeee' : shade(t);
    const ink = t !== null && t > 0.55 ? '#ffffff' : '#1b1b1b';
    out.push(`<g class="hm-cell" data-row="${esc(row)}" data-column="${esc(column)}" data-value="${v === null ? '' : v.toFixed(6)}" data-diagonal="${diagonal}">`
      + `<rect x="${x + 1}" y="${y + 1}" width="${cellW - 2}" height="${cellH - 2}" fill="${fill}"/>`
      + (diagonal ? `<rect class="diagonal" x="${x + 2.5}" y="${y + 2.5}" width="${cellW - 5}" height="${cellH - 5}" fill="none" stroke="#e07b00" stroke-width="3"/>` : '')
      + `<text x="${x + cellW / 2}" y="${y + 19}" text-anchor="middle" font-size="13" font-weight="600" fill="${ink}">${fmt(v)}</text>`
      + `<text x="${x + cellW / 2}" y="${y + 35}" text-anchor="middle" font-size="11" fill="${ink}">${c ? fmtCi(c.mean.ci[0], c.mean.ci[1]) : 'no cell'}</text></g>`);
  }
  // The colour scale: a row of swatches from far to close, with its ends named.
  const ly = headH + cellH * matrix.rows.length + 10, lx = labelW, steps = 10, sw = 16;
  for (let k = 0; k < steps; k++) out.push(`<rect x="${lx + k * sw}" y="${ly}" width="${sw}" height="10" fill="${shade(k / (steps - 1))}"/>`);
  const ends = share ? ['0 %', '100 %'] : [`${fMax.toFixed(1)} m`, '0 m'];
  out.push(`<text x="${lx}" y="${ly + 24}" font-size="10" fill="#444">${ends[0]}</text><text x="${lx + steps * sw}" y="${ly + 24}" text-anchor="end" font-size="10" fill="#444">${ends[1]}</text>`);
  out.push(`<text x="${lx + steps * sw + 10}" y="${ly + 9}" font-size="10" fill="#444">darker = closer to the persona</text>`);
  out.push(`<rect x="${lx + steps * sw + 10}" y="${ly + 15}" width="18" height="11" fill="none" stroke="#e07b00" stroke-width="2.5"/><text x="${lx + steps * sw + 34}" y="${ly + 24}" font-size="10" fill="#444">row trained on this persona</text>`);
  out.push('</svg>');
  return out.join('');
}

// Per scenario with references: the overlay cell, all at one scale.
const OVERLAY_MAX_W_PX = 380;
const OVERLAY_MAX_H_PX = 320;
export function personaOverlays(matrix, trajectories, colours, personaColours) {
  const scenarios = matrix.scenarios.filter((sc) => matrix.references.some((r) => r.scenario === sc));
  const prepared = scenarios.map((scenario) => {
    const all = trajectories.scenarios.filter((e) => e.scenario === scenario);
    const rowEntries = matrix.rows.map((row) => all.find((e) => e.config === row)).filter(Boolean);
    const refs = matrix.references.filter((r) => r.scenario === scenario);
    // The scene and human of the scenario: a row's entry (same situation), else any entry of the scenario.
    const base = rowEntries[0] ?? all[0] ?? null;
    if (!base) return { scenario, refs, missing: true };
    const bounds = rowBounds(rowEntries.length ? rowEntries : [base], refs.map((r) => r.drawn));
    return { scenario, title: base.title, base, rowEntries, refs, bounds, extent: extentM(bounds) };
  });
  const drawn = prepared.filter((p) => !p.missing);
  const pxPerM = drawn.length ? Math.min(OVERLAY_MAX_W_PX / Math.max(...drawn.map((p) => p.extent.wM)),
    OVERLAY_MAX_H_PX / Math.max(...drawn.map((p) => p.extent.hM))) : null;
  const cells = prepared.map((p) => {
    if (p.missing) return { scenario: p.scenario, svg: null, rowsDrawn: [] };
    const svg = personaCell({
      scenario: p.scenario, title: p.title, scene: p.base.scene, humanDemo: p.base.human_demo,
      references: p.refs.map((r) => ({ persona: r.persona, colour: personaColours.get(r.persona), drawn: r.drawn })),
      rows: p.rowEntries.map((e) => ({ config: e.config, colour: colours.get(e.config), episodes: e.episodes })),
    }, { id: `persona-traj-${p.scenario.toLowerCase().replace(/[^a-z0-9]+/g, '-')}`, pxPerM, bounds: p.bounds });
    // Personas whose demonstrations of this scenario are the same are drawn on top of each other: say so.
    const byDrawn = new Map();
    for (const persona of matrix.columns) {
      const key = JSON.stringify(p.refs.filter((r) => r.persona === persona).map((r) => r.drawn));
      if (key !== '[]') byDrawn.set(key, [...(byDrawn.get(key) ?? []), persona]);
    }
    const same = [...byDrawn.values()].filter((g) => g.length > 1);
    return { scenario: p.scenario, title: p.title, svg, same, rowsDrawn: p.rowEntries.map((e) => e.config), episodes: p.rowEntries.reduce((a, e) => a + e.episodes.length, 0) };
  });
  return { pxPerM, cells };
}
