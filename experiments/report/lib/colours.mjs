// One colour per configuration for the whole page: every figure and table takes
// it from the map built here over all configurations of the analysis, so a
// configuration keeps its colour whichever subset a figure shows.

// Tableau 10 without its blue and red (the trajectory plots' robot and human),
// then four more that stay apart from those and from each other.
const PALETTE = [
  '#4e79a7', '#59a14f', '#9c755f', '#b07aa1', '#edc948', '#76b7b2', '#ff9da7', '#bab0ac',
  '#332288', '#882255', '#999933', '#17becf',
];

// Beyond the palette: hues by the golden angle, lightness alternating, so that
// no two generated colours are equal and none repeats a palette entry.
function generated(k) {
  const hue = (k * 137.50776405) % 360;
  const light = [38, 52, 66][k % 3];
  return hsl(hue, 55, light);
}

function hsl(h, s, l) {
  const a = (s / 100) * Math.min(l / 100, 1 - l / 100);
  const channel = (n) => {
    const k = (n + h / 30) % 12;
    const v = l / 100 - a * Math.max(-1, Math.min(k - 3, 9 - k, 1));
    return Math.round(255 * v).toString(16).padStart(2, '0');
  };
  return `#${channel(0)}${channel(8)}${channel(4)}`;
}

// configs: every configuration of the analysis, in the page's order.
export function configColourMap(configs) {
  const map = new Map();
  const used = new Set();
  let extra = 0;
  for (const config of configs) {
    if (map.has(config)) continue;
    let colour = PALETTE[map.size];
    while (colour === undefined || used.has(colour)) colour = generated(extra++);
    map.set(config, colour);
    used.add(colour);
  }
  return map;
}

// One colour per persona (its demonstrations, dashed, in the persona overlay): apart from the
// configurations' palette and from the trajectories' robot blue and human red; "paper" gets the
// demonstration orange of the other trajectory plots.
const PERSONA_PALETTE = ['#ff8c1a', '#00a087', '#c51b8a', '#6a3d9a', '#8c510a', '#7f7f00'];

export function personaColourMap(personas) {
  const map = new Map();
  const used = new Set();
  let extra = 5;
  const ordered = [...new Set(personas)];
  if (ordered.includes('paper')) {
    map.set('paper', PERSONA_PALETTE[0]);
    used.add(PERSONA_PALETTE[0]);
  }
  let k = ordered.includes('paper') ? 1 : 0;
  for (const p of ordered) {
    if (map.has(p)) continue;
    let colour = PERSONA_PALETTE[k++];
    while (colour === undefined || used.has(colour)) colour = generated(extra++);
    map.set(p, colour);
    used.add(colour);
  }
  return map;
}
