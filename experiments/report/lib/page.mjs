// Assembles the self-contained report page: inline CSS and SVG only, no script,
// and a Content-Security-Policy that forbids every load, so the page opens
// offline and cannot reach the network.
import { learningPlateaus, PLATEAU_GAIN } from './tables.mjs';
import { escapeXml as esc } from './trajectories.mjs';
import { cellOf, personaOfRow } from './personas.mjs';

const pct = (v) => (v === null || v === undefined ? '–' : `${(100 * v).toFixed(1)} %`);
const num = (v, d = 3) => (v === null || v === undefined ? '–' : v.toFixed(d));
const ci = (lo, hi) => `<span class="ci">[${(100 * lo).toFixed(1)}, ${(100 * hi).toFixed(1)}]</span>`;

function duration(s) {
  const h = Math.floor(s / 3600), m = Math.floor((s % 3600) / 60), sec = s - 3600 * h - 60 * m;
  return h > 0 ? `${h} h ${m} min ${sec.toFixed(0)} s` : m > 0 ? `${m} min ${sec.toFixed(0)} s` : `${sec.toFixed(1)} s`;
}

const CSS = `
:root { color-scheme: light; }
body { font-family: "DejaVu Sans", "Liberation Sans", Arial, sans-serif; color: #1b1b1b; margin: 0; background: #fafafa; font-size: 14px; line-height: 1.45; }
main { max-width: 1680px; margin: 0 auto; padding: 0 24px 48px; }
header#run-facts { background: #20303f; color: #f3f3f3; padding: 18px 24px 14px; }
header#run-facts h1 { margin: 0 0 8px; font-size: 22px; font-weight: 600; }
header#run-facts .sub { margin: 0 0 10px; color: #c9d3dc; }
div.facts-row { display: flex; flex-wrap: wrap; gap: 12px 48px; align-items: flex-start; }
table.facts, table.stages { border-collapse: collapse; font-size: 13px; }
table.facts th { color: #9fb2c3; font-weight: normal; text-align: left; padding: 1px 14px 1px 0; }
table.facts td { font-family: "DejaVu Sans Mono", monospace; padding: 1px 0; }
table.stages th { color: #9fb2c3; font-weight: normal; }
table.stages td, table.stages th { padding: 1px 12px 1px 0; text-align: left; color: #dfe6ec; }
table.stages td.n { text-align: right; }
header#run-facts p.note { color: #f0d58c; max-width: none; margin: 10px 0 4px; }
header#run-facts a { color: #9fd0ff; }
table.departures { border-collapse: collapse; font-size: 13px; }
table.departures th { color: #9fb2c3; font-weight: normal; text-align: left; padding: 1px 16px 1px 0; }
table.departures td { color: #dfe6ec; padding: 1px 16px 1px 0; vertical-align: top; }
table.departures td.n { font-family: "DejaVu Sans Mono", monospace; }
nav { margin: 14px 0 4px; }
nav a { margin-right: 18px; color: #1f5fbf; }
h2 { font-size: 18px; margin: 28px 0 6px; border-bottom: 1px solid #ddd; padding-bottom: 3px; }
figure { margin: 8px 0 14px; background: white; border: 1px solid #e2e2e2; padding: 10px; display: table; box-sizing: border-box; }
figcaption { display: table-caption; caption-side: bottom; font-size: 13px; color: #333; background: white; border: 1px solid #e2e2e2; border-top: none; padding: 0 10px 8px; }
figure svg { max-width: 100%; height: auto; }
div.grid-scroll { overflow-x: auto; max-width: calc(100vw - 90px); }
div.grid-scroll + div.grid-scroll { margin-top: 10px; border-top: 1px solid #e2e2e2; padding-top: 6px; }
table.grid { border-collapse: collapse; }
table.grid th { font-size: 13px; font-weight: 600; padding: 2px 4px; }
table.grid th.col { vertical-align: bottom; text-align: center; }
figure svg.traj, figure svg.persona-traj { max-width: none; }
.swatch { display: inline-block; width: 10px; height: 10px; margin-right: 5px; border: 1px solid rgba(0, 0, 0, 0.35); vertical-align: baseline; }
table.grid th.row { text-align: left; vertical-align: middle; width: 150px; font-weight: normal; font-size: 12px; }
table.grid th.row b { display: block; font-size: 13px; }
table.grid td { padding: 3px; vertical-align: top; }
table.grid td.missing { color: #888; font-size: 12px; text-align: center; vertical-align: middle; }
table.data { border-collapse: collapse; background: white; font-size: 13px; margin: 6px 0; }
table.data th, table.data td { border: 1px solid #dcdcdc; padding: 3px 8px; text-align: right; white-space: nowrap; }
table.data th { background: #eef1f4; }
table.data td.t, table.data th.t { text-align: left; white-space: normal; }
table.data tr.sep td { border-top: 2px solid #9aa; }
.ci { color: #666; font-size: 12px; }
td.plateau { white-space: nowrap; }
td.plateau.rising { color: #a15c00; font-weight: 600; }
#table-learning td:first-child { white-space: nowrap; }
.files { font-size: 13px; }
.files a { margin-right: 12px; }
details { margin: 6px 0 10px; }
summary { cursor: pointer; color: #1f5fbf; }
.verdict { display: inline-block; padding: 1px 8px; border-radius: 3px; font-weight: 600; white-space: nowrap; }
.verdict.holds, .verdict.supported { background: #dff1dc; color: #1d5e1d; border: 1px solid #7cbf74; }
.verdict.fails, .verdict.contradicted { background: #fbe0df; color: #8d1717; border: 1px solid #e08a87; }
.verdict.inconclusive { background: #fff3cd; color: #6b4e00; border: 1px dashed #c9a227; }
.verdict.not-evaluated { background: #ececec; color: #4a4a4a; border: 1px dotted #9a9a9a; font-weight: normal; }
p.verdict-counts .verdict { margin: 0 2px 0 10px; }
table.claims td { text-align: left; white-space: normal; vertical-align: top; }
table.claims td.v { white-space: nowrap; }
table.claims td.paper { color: #444; font-style: italic; max-width: 320px; }
table.claims td.fig { min-width: 300px; max-width: 520px; }
table.claims td.n { white-space: nowrap; }
table.claims tr.claim-first td { border-top: 2px solid #9aa; }
table.claims .statement { font-family: "DejaVu Sans Mono", monospace; font-size: 12px; color: #333; }
.one-seed { color: #8a4b00; font-style: italic; }
.few-seeds { color: #555; }
table.aggregates tr.metric th { background: #20303f; color: #f3f3f3; text-align: left; font-size: 13px; }
table.aggregates tr.metric th.pop { background: #3a4e61; text-align: center; font-weight: normal; }
table.aggregates tr.sub th { background: #eef1f4; font-weight: normal; font-size: 12px; }
table.aggregates td.behind { color: #555; }
table.aggregates td.tstar { background: #f6f8fb; }
p.note { font-size: 13px; color: #444; max-width: 1100px; }
h3 { font-size: 15px; margin: 18px 0 4px; }
div.persona-tables { display: flex; flex-wrap: wrap; gap: 8px 18px; align-items: flex-start; }
table.personas td.diag { outline: 3px solid #e07b00; outline-offset: -3px; }
table.personas tr.demo td { background: #f6f8fb; }
svg.persona-key { vertical-align: middle; margin-right: 4px; }
.persona, .row-key { white-space: nowrap; margin-right: 10px; }
div.persona-heatmaps { display: flex; flex-wrap: wrap; gap: 0 18px; align-items: flex-start; }
div.persona-cells { display: flex; flex-wrap: wrap; gap: 10px; }
div.persona-cell { width: min-content; }
div.persona-cell-head { font-size: 13px; margin: 2px 0; }
div.persona-cell.missing { color: #888; font-size: 12px; }
`;

function links(base, label = 'table') {
  return `<p class="files">${esc(label)}: <a href="tables/${base}.csv">${base}.csv</a><a href="tables/${base}.json">${base}.json</a></p>`;
}

function header(run) {
  const facts = [
    ['manifest', run.manifest], ['manifest hash', run.manifest_hash], ['seed', String(run.seed)],
    ['code version', run.code_version], ['Fréchet', run.frechet],
    // A re-render reuses every job, so its own wall time says nothing of what the results cost: both are shown.
    ['wall time', `${duration(run.wall_time_s)} for the runner run that wrote this page (${run.jobs_ran} jobs ran, ${run.jobs_reused} reused)`],
    ['summed job time', `${duration(run.stages.reduce((a, s) => a + s.wall_s, 0))} (every job at the time it took when made)`],
  ];
  const stages = run.stages.length
    ? `<table class="stages"><tr><th>stage</th><th>jobs</th><th>wall time</th></tr>${run.stages.map((s) =>
      `<tr><td>${esc(s.stage)}</td><td class="n">${s.jobs}</td><td class="n">${esc(duration(s.wall_s))}</td></tr>`).join('')}</table>`
    : '';
  return `<header id="run-facts"><h1>Personalized robot navigation: reproduction report</h1>
<p class="sub">Reproduces de Heuvel et al., “Learning Depth Vision-Based Personalized Robot Navigation From Dynamic Demonstrations in Virtual Reality”, IROS 2023 (Sec. V, Fig. 5–8).</p>
<div class="facts-row"><table class="facts">${facts.map(([k, v]) => `<tr><th scope="row">${esc(k)}</th><td>${esc(v)}</td></tr>`).join('')}</table>${stages}</div>
${searchPage(run.search_page)}${departures(run.departures)}</header>`;
}

// The hyperparameter search this run comes from (report.search_page), if any.
function searchPage(page) {
  if (!page) return '';
  if (!page.exists) {
    return `<p class="note" id="search-page">The hyperparameter search's page (${esc(page.href)}) is not there: run its <code>runner tune</code> first.</p>`;
  }
  return `<p class="files" id="search-page">hyperparameter search (runner tune): <a href="${esc(page.href)}">its page</a></p>`;
}

// The manifest's training and reward settings that differ from the paper's
// (Table I, Sec. III-D): every figure below was made with them.
function departures(rows) {
  if (rows.length === 0) {
    return '<p class="note" id="departures">Training and reward as the paper gives them (Table I, Sec. III-D): this run changes none of them.</p>';
  }
  return `<div id="departures"><p class="note">This run changes the paper's training or reward in ${rows.length === 1 ? 'one setting' : `${rows.length} settings`}; every figure below was made with ${rows.length === 1 ? 'it' : 'them'}:</p>
<table class="departures"><tr><th>key</th><th>this run</th><th>paper</th><th>what it is</th></tr>${rows.map((d) =>
  `<tr><td><code>${esc(d.key)}</code></td><td class="n">${esc(d.value)}</td><td class="n">${esc(d.paper)}</td><td>${esc(d.doc)}</td></tr>`).join('')}</table></div>`;
}

const VERDICT_BADGE = {
  supported: ['supported', '✔ supported'],
  contradicted: ['contradicted', '✘ contradicted'],
  inconclusive: ['inconclusive', '? inconclusive'],
  'not evaluated': ['not-evaluated', '– not evaluated'],
};
const verdictBadge = (v) => `<span class="verdict ${VERDICT_BADGE[v][0]}" data-verdict="${esc(v)}">${VERDICT_BADGE[v][1]}</span>`;

const signed = (v) => (v === null ? '–' : (v >= 0 ? '+' : '−') + Math.abs(v).toFixed(3));
const plain = (v) => (v === null ? '–' : v < 0 ? `−${Math.abs(v).toFixed(3)}` : v.toFixed(3));

// One test of a claim: the figure, its interval against the claimed side, and what stands behind it.
function testCells(t) {
  if (t.verdict === 'not evaluated') {
    return `<td class="t fig" colspan="3">${esc(t.reason)}</td>`;
  }
  const [lo, hi] = t.value.ci;
  const claimed = `${t.claimed_side === 'above' ? '&gt;' : '&lt;'} ${plain(t.boundary)}`;
  const poi = t.probability_of_improvement
    ? `${num(t.probability_of_improvement.point, 2)} <span class="ci">[${num(t.probability_of_improvement.ci[0], 2)}, ${num(t.probability_of_improvement.ci[1], 2)}]</span>`
    : '–';
  const unit = t.unit === 'episode'
    ? `<span class="one-seed">one seed: interval over episodes</span>`
    : `${t.fewest_seeds < 10 ? `<span class="few-seeds" title="fewer than 10 seeds: the interval is narrower than its confidence says">${t.fewest_seeds} seeds per configuration*</span>` : `${t.fewest_seeds} seeds per configuration`}`;
  return `<td class="t fig"><span class="statement">${esc(t.statement)}</span><br><b>${signed(t.value.point)}</b> <span class="ci">[${signed(lo)}, ${signed(hi)}]</span>, claimed ${claimed}</td>`
    + `<td>${poi}</td><td class="t n">${t.seeds} training runs, ${t.episodes} episodes<br>${unit}</td>`;
}

// The verdicts of a claims module's results (claims.json, persona_claims.json): counts, one row per test, notes.
function claimsBody(doc, tableId, csv) {
  const { claims, statistics: st } = doc;
  const count = (v) => claims.filter((c) => c.verdict === v).length;
  const rows = claims.map((c) => {
    const n = c.tests.length;
    return c.tests.map((t, k) => `<tr class="${k === 0 ? 'claim-first' : 'claim-more'}" data-claim="${esc(c.id)}" data-verdict="${esc(c.verdict)}">`
      + (k === 0 ? `<td class="t" rowspan="${n}">${esc(c.claim)}</td><td class="t paper" rowspan="${n}">${esc(c.paper)}</td><td class="v" rowspan="${n}">${verdictBadge(c.verdict)}</td>` : '')
      + `${n > 1 ? `<td class="v test">${verdictBadge(t.verdict)}</td>` : '<td class="v test"></td>'}${testCells(t)}</tr>`).join('\n');
  }).join('\n');
  const fewSeeds = claims.some((c) => c.tests.some((t) => t.unit === 'seed' && t.fewest_seeds < 10));
  const oneSeed = claims.some((c) => c.tests.some((t) => t.unit === 'episode'));
  const pct0 = `${(100 * st.confidence).toFixed(0)} %`;
  return `<p class="note verdict-counts">${claims.length} claims: ${verdictBadge('supported')} ${count('supported')} ${verdictBadge('contradicted')} ${count('contradicted')} ${verdictBadge('inconclusive')} ${count('inconclusive')} ${verdictBadge('not evaluated')} ${count('not evaluated')}</p>
<table class="data claims" id="${tableId}"><tr><th class="t">claim (ours)</th><th class="t">paper</th><th class="t">verdict</th><th class="t">test</th><th class="t">figure [${pct0} interval], claimed side</th><th>P(improvement)</th><th class="t">behind it</th></tr>
${rows}
</table>
<p class="note">Supported: the ${pct0} interval of the figure lies on the claimed side of the boundary; contradicted: on the other side; inconclusive: it touches or spans the boundary.
A claim of several tests is their conjunction (the test column shows each). Units are training seeds (episodes averaged within a seed and stratum first);
with one seed the interval is over episodes and says how sure we are of these networks, not of the training method.
${fewSeeds ? '* Fewer than 10 seeds per configuration: the percentile bootstrap\'s intervals are narrower than their confidence says (measured coverage in experiments/claims/README.md). ' : ''}${oneSeed ? 'One seed: see above. ' : ''}
P(improvement): the probability that a seed of the deciding configuration beats one of the other side, per stratum (Agarwal et al. 2021).</p>
<p class="note stats">${esc(st.method)}; ${st.resamples} resamples, seed ${st.seed}; claims file ${esc(st.claims_file)}.</p>
${links(csv, 'table (one row per test)')}`;
}

function claimsSection(doc) {
  return `<section id="sec-claims" data-claims-format="results"><h2>Paper vs us</h2>
${claimsBody(doc, 'table-claims', 'claims')}</section>`;
}

// The aggregate table: per metric, configuration and population the mean and the IQM with their intervals; t* beside f(t*).
const AGGREGATE_LABELS = {
  success: 'success rate', collision: 'collision rate', timeout: 'timeout rate', collision_human: 'collision with the human',
  collision_wall: 'collision with a wall', collision_furniture: 'collision with furniture', t_star: 't* (fraction of path)',
  f_t_star_m: 'f(t*) / m', frechet_m: 'Fréchet distance / m', discrete_frechet_m: 'discrete Fréchet distance / m',
};
const MAIN_AGGREGATES = ['success', 'collision', 'timeout', 't_star', 'f_t_star_m'];

function aggregateSection(rows, stats, colours) {
  const iv = (v, lo, hi, d) => (v === null ? '–' : `${num(v, d)} <span class="ci">[${num(lo, d)}, ${num(hi, d)}]</span>`);
  const POPULATIONS = [['random', 'random human modes 1-4'], ['scenario', 'demonstration scenarios (mode 5)']];
  // Per metric a block: configurations as rows, each population's figures side by side.
  const table = (metrics, id) => {
    const body = [];
    for (const m of metrics) {
      const sel = rows.filter((r) => r.metric === m);
      const pops = POPULATIONS.filter(([p]) => sel.some((r) => r.population === p));
      const withT = m === 'f_t_star_m';
      const span = withT ? 4 : 3;
      body.push(`<tr class="metric" data-metric="${esc(m)}"><th class="t" rowspan="2">${esc(AGGREGATE_LABELS[m] ?? m)}</th>${pops.map(([, label]) => `<th class="pop" colspan="${span}">${esc(label)}</th>`).join('')}</tr>`);
      body.push(`<tr class="sub">${pops.map(() => `<th>seeds, episodes</th><th>mean [CI]</th><th>IQM [CI]</th>${withT ? '<th>t* mean [CI], same episodes</th>' : ''}`).join('')}</tr>`);
      for (const config of [...new Set(sel.map((r) => r.config))]) {
        const cells = pops.map(([p]) => {
          const r = sel.find((x) => x.config === config && x.population === p);
          if (!r) return `<td class="none" colspan="${span}">–</td>`;
          const behind = r.unit === 'episode' ? `<span class="one-seed">one seed</span>, ${r.episodes}` : `${r.seeds}, ${r.episodes}`;
          return `<td class="behind" data-key="${esc(`${r.config}/${r.population}/${r.metric}`)}" data-unit="${esc(r.unit)}">${behind}</td>`
            + `<td>${iv(r.mean, r.mean_ci_lo, r.mean_ci_hi, 3)}</td><td>${iv(r.iqm, r.iqm_ci_lo, r.iqm_ci_hi, 3)}</td>`
            + `${withT ? `<td class="tstar">${iv(r.t_star, r.t_star_ci_lo, r.t_star_ci_hi, 2)}</td>` : ''}`;
        }).join('');
        body.push(`<tr data-metric="${esc(m)}"><td class="t">${configName(config, colours)}</td>${cells}</tr>`);
      }
    }
    return `<table class="data aggregates" id="${id}">${body.join('\n')}</table>`;
  };
  const metrics = [...new Set(rows.map((r) => r.metric))];
  const main = metrics.filter((m) => MAIN_AGGREGATES.includes(m));
  const rest = metrics.filter((m) => !MAIN_AGGREGATES.includes(m));
  return `<section id="sec-aggregates"><h2>Aggregates over training seeds</h2>
<p class="note">Per configuration and population: the mean and the interquartile mean (IQM: the mean of the middle half) over the units, with ${(100 * stats.confidence).toFixed(0)} % stratified-bootstrap intervals
(${stats.resamples} resamples, seed ${stats.seed}). The unit is the training seed, its episodes averaged within each stratum (human mode or scenario) first; with one seed the units are episodes (“one seed”). Seeds, episodes: what stands behind each figure.
f(t*) alone rewards leaving the demonstration at once (t* near 0 gives f near 0): t* of the same episodes stands beside it.</p>
${table(main, 'table-aggregates')}
${rest.length ? `<details><summary>Further metrics (${rest.length})</summary>${table(rest, 'table-aggregates-more')}</details>` : ''}
${links('aggregates')}</section>`;
}

// A configuration's name, whole, with its colour before it; it may wrap after
// "/", "_" and "-" (ablation names are long), never be cut.
function configName(config, colours) {
  const wrappable = esc(config).replace(/([/_-])/g, '$1<wbr>');
  return `<span class="config" data-config="${esc(config)}"><span class="swatch" style="background:${colours.get(config)}"></span>${wrappable}</span>`;
}

function trajectoryTable(t, colours, cellPx) {
  const head = `<tr><th></th>${t.configs.map((c) => `<th class="col" style="width:${cellPx}px">${configName(c, colours)}</th>`).join('')}</tr>`;
  // A title that only repeats the scenario's name is not printed twice.
  const rowHead = (r) => `<b>${esc(r.scenario)}</b>${r.title === r.scenario ? '' : esc(r.title)}`;
  const rows = t.rows.map((r) => `<tr><th class="row" scope="row">${rowHead(r)}</th>${r.cells.map((cell) =>
    (cell ? `<td>${cell}</td>` : '<td class="missing">not evaluated</td>')).join('')}</tr>`).join('\n');
  return `<div class="grid-scroll"><table class="grid">${head}${rows}</table></div>`;
}

function trajectorySection(grid, legend, colours) {
  if (grid.tables.length === 0) {
    return '<section id="sec-trajectories"><h2>Trajectories (Fig. 5 and 8)</h2><p class="note empty">trajectories.json lists no scenarios.</p></section>';
  }
  return `<section id="sec-trajectories"><h2>Trajectories (Fig. 5 and 8)</h2>
<figure id="fig-trajectories">${legend}${grid.tables.map((t) => trajectoryTable(t, colours, grid.cellPx)).join('')}
<figcaption>Learned navigation (blue) per showcased scenario (rows) and configuration (columns) over the floor plan; every cell at the same scale, ${grid.pxPerM.toFixed(1)} pixels per metre (bar: 1 m).
The demonstration is orange; the human red (circle: static, dashed line with arrow: walking, from the dot to the arrow; faint: an episode's own human where it differs from the demonstration's).
The robot's trajectory is shaded red where the human is in the camera's field of view. Start: black dot; goal: blue star; × ends a collision, ○ a timeout.</figcaption></figure></section>`;
}

function ratesSection(svg, summary, flat, colours) {
  const body = summary.map((r, k) => {
    const sep = k > 0 && summary[k - 1].config !== r.config ? ' class="sep"' : '';
    return `<tr${sep}><td class="t">${configName(r.config, colours)}</td><td class="t">${esc(r.behaviour_label)}</td><td>${r.episodes}</td>`
      + `<td>${pct(r.success)} ${ci(r.success_ci_lo, r.success_ci_hi)}</td><td>${pct(r.collision)} ${ci(r.collision_ci_lo, r.collision_ci_hi)}</td>`
      + `<td>${pct(r.timeout)} ${ci(r.timeout_ci_lo, r.timeout_ci_hi)}</td><td>${r.collisions_wall}</td><td>${r.collisions_furniture}</td><td>${r.collisions_human}</td></tr>`;
  }).join('\n');
  const detail = flat.map((r) => `<tr><td class="t">${configName(r.config, colours)}</td><td>${esc(r.human_mode)}</td><td class="t">${esc(r.scene)}</td><td class="t">${esc(r.scenario ?? '–')}</td><td>${r.episodes}</td>`
    + `<td>${pct(r.success)} ${ci(r.success_ci_lo, r.success_ci_hi)}</td><td>${pct(r.collision)} ${ci(r.collision_ci_lo, r.collision_ci_hi)}</td><td>${pct(r.timeout)} ${ci(r.timeout_ci_lo, r.timeout_ci_hi)}</td>`
    + `<td>${r.collisions_wall}</td><td>${r.collisions_furniture}</td><td>${r.collisions_human}</td></tr>`).join('\n');
  const cols = '<th>episodes</th><th>success [95 % CI]</th><th>collision [95 % CI]</th><th>timeout [95 % CI]</th><th>wall</th><th>furniture</th><th>human</th>';
  return `<section id="sec-rates"><h2>Success, collision and timeout rates (Fig. 6)</h2>
<figure id="fig-rates">${svg}<figcaption>Outcomes of the evaluation episodes per configuration, pooled over scenes, scenarios and human modes, and split by human behaviour:
“random” is modes 1–4, “demo” is mode 5. The success rate is printed on the bars. Whiskers: Wilson 95 % intervals of the success rate (at the success|collision boundary)
and of the timeout rate (at the collision|timeout boundary); the collision intervals are in the table.
Open dots: each training seed’s own success rate (at the success|collision boundary) and timeout rate (at the collision|timeout boundary); intervals across seeds are in the aggregate table.</figcaption></figure>
<table class="data" id="table-rates"><tr><th class="t">config</th><th class="t">human behaviour</th>${cols}</tr>
${body}</table>
<p class="note">Pooled rows: counts are rate × episodes of each analysis row; intervals are recomputed (Wilson, 95 %) on the pooled counts. Collisions by kind: first contact.</p>
${links('rates_summary', 'pooled table')}
<details><summary>All ${flat.length} rate rows (per configuration, human mode, scene and scenario)</summary>
<table class="data" id="table-rates-all"><tr><th class="t">config</th><th>mode</th><th class="t">scene</th><th class="t">scenario</th>${cols}</tr>
${detail}</table></details>${links('rates', 'all rows')}</section>`;
}

function frechetSection(tSvg, fSvg, summary, run, colours) {
  const seedNote = ' Open diamonds: each training seed’s mean over its episodes (in the last panel: over its scenarios’ means).';
  const body = summary.map((r, k) => {
    const sep = k > 0 && summary[k - 1].scenario !== r.scenario ? ' class="sep"' : '';
    return `<tr${sep}><td class="t">${esc(r.scenario)}</td><td class="t">${configName(r.config, colours)}</td><td>${r.episodes}</td><td>${r.reversed}</td>`
      + `<td>${num(r.t_star_median, 2)} <span class="ci">[${num(r.t_star_q1, 2)}, ${num(r.t_star_q3, 2)}]</span></td>`
      + `<td>${num(r.f_t_star_median_m)} <span class="ci">[${num(r.f_t_star_q1_m)}, ${num(r.f_t_star_q3_m)}]</span></td><td>${num(r.f_t_star_mean_m)}</td>`
      + `<td>${num(r.frechet_median_m)}</td><td>${num(r.discrete_frechet_median_m)}</td></tr>`;
  }).join('\n');
  return `<section id="sec-frechet"><h2>Preference reflection: deviation point and deviation-aware Fréchet distance (Fig. 7)</h2>
${tSvg === null ? '<p class="note empty" id="no-frechet">frechet.json has no rows: no deviation points to show.</p>' : `<figure id="fig-tstar">${tSvg}<figcaption>Deviation point t* (arc-length fraction of the robot's path up to which it follows the demonstration) per scenario and configuration, and over all scenarios (last panel); box: quartiles, whiskers: 1.5 IQR, dots: episodes.${seedNote}</figcaption></figure>
<figure id="fig-ftstar">${fSvg}<figcaption>Deviation-aware Fréchet distance f(t*) in metres (${esc(run.frechet)} Fréchet), per scenario and configuration, and over all scenarios (last panel, as the paper's Fig. 7d). Lower is closer to the demonstrated preference; read it with t* above (t* near 0 gives f near 0).${seedNote}</figcaption></figure>`}
<table class="data" id="table-frechet"><tr><th class="t">scenario</th><th class="t">config</th><th>episodes</th><th>reversed</th><th>t* median [IQR]</th><th>f(t*) median [IQR] / m</th><th>f(t*) mean / m</th><th>Fréchet median / m</th><th>discrete Fréchet median / m</th></tr>
${body}</table>
<p class="note">“reversed”: episodes whose end points, not start points, are close, so the metric ran on the reversed curves (paper, Sec. V-D).</p>
${links('frechet_summary', 'summary')}${links('frechet', 'per episode')}</section>`;
}

// Learning curves (issue 14): validation during training, per configuration.
function learningSection(svg, summary, colours) {
  if (svg === null) {
    return `<section id="sec-learning"><h2>Learning curves (validation during training)</h2>
<p class="note empty" id="no-learning">No training validated (train.eval_every = 0): learning_curves.json has no rows.</p></section>`;
  }
  // Per configuration and split: the first and the last validation.
  const ends = [];
  for (const r of summary) {
    const last = ends[ends.length - 1];
    if (last && last.config === r.config && last.split === r.split) last.last = r;
    else ends.push({ config: r.config, split: r.split, first: r, last: r });
  }
  const band = (r) => `${pct(r.success_mean)} <span class="ci">[${pct(r.success_min)}, ${pct(r.success_max)}]</span>`;
  const plateaus = new Map(learningPlateaus(summary).map((p) => [JSON.stringify([p.config, p.split]), p]));
  const plateau = (e) => {
    const p = plateaus.get(JSON.stringify([e.config, e.split]));
    if (!p) return '<td>–</td><td class="t">one validation</td>';
    const sign = p.gain >= 0 ? '+' : '−';
    return `<td>${sign}${Math.abs(100 * p.gain).toFixed(1)} pts<br><span class="ci">from step ${p.from_step}</span></td>`
      + `<td class="t plateau ${p.flattened ? 'flat' : 'rising'}">${p.flattened ? 'flattened' : 'still rising'}</td>`;
  };
  const body = ends.map((e, k) => {
    const sep = k > 0 && ends[k - 1].config !== e.config ? ' class="sep"' : '';
    return `<tr${sep}><td class="t">${configName(e.config, colours)}</td><td class="t">${esc(e.split)}</td><td>${e.last.seeds}</td>`
      + `<td>${e.last.validation}</td><td>${band(e.first)}<br><span class="ci">at step ${e.first.step}</span></td>`
      + `<td>${band(e.last)}<br><span class="ci">at step ${e.last.step}</span></td>`
      + `<td>${pct(e.last.collision_mean)}</td><td>${pct(e.last.timeout_mean)}</td><td>${num(e.last.mean_speed_mps, 2)}</td>${plateau(e)}</tr>`;
  }).join('\n');
  return `<section id="sec-learning"><h2>Learning curves (validation during training)</h2>
<figure id="fig-learning">${svg}<figcaption>Validation success over training steps, per configuration: line and dots, the mean over training seeds; shaded band, the range from the lowest to the highest seed (min–max, not an interval).
Every train.eval_every steps (after the training episode that passes them) and at the end, the policy drives, without exploration noise, a fixed seeded validation set that is the same for every configuration and seed and disjoint from the evaluation’s:
random episodes per scene and human mode 1–4, and jittered starts around every demonstration. A configuration evaluated with another’s training (train_as, e.g. VAE-HU) has no curve of its own.</figcaption></figure>
<table class="data" id="table-learning"><tr><th class="t">config</th><th class="t">split</th><th>seeds</th><th>validations</th><th>first: success [min, max]</th><th>last: success [min, max]</th><th>collision</th><th>timeout</th><th>speed / m/s</th><th>last 20 % adds</th><th class="t">curve</th></tr>
${body}</table>
<p class="note" id="learning-criterion">A curve has flattened when the last 20 % of training adds less than ${(100 * PLATEAU_GAIN).toFixed(0)} percentage points to the mean validation success: the gain from the validation nearest to 80 % of the last one’s step (“from step”) to the last. The gain is a difference of two validations; near 50 % success and with n episodes in each (pooled over the seeds) its standard error is about 70/√n points, so read “flattened” as “not measurably rising”.</p>
${links('learning_summary', 'per validation, pooled over seeds')}${links('learning_curves', 'per seed')}</section>`;
}

function socialSection(summary, flat, colours) {
  const head = '<th>episodes</th><th>path length / m</th><th>time to goal / s</th><th>min. human distance / m</th><th>intimate (&lt; 0.45 m)</th><th>personal (&lt; 1.2 m)</th><th>path irregularity</th><th>mean jerk</th>';
  const cells = (r) => `<td>${r.episodes}</td><td>${num(r.path_length_m, 2)}</td><td>${num(r.time_to_goal_s, 1)}</td><td>${num(r.min_human_distance_m, 2)}</td>`
    + `<td>${pct(r.intimate_share)}</td><td>${pct(r.personal_share)}</td><td>${num(r.path_irregularity, 3)}</td><td>${num(r.mean_jerk, 3)}</td>`;
  return `<section id="sec-social"><h2>Social navigation metrics</h2>
<table class="data" id="table-social"><tr><th class="t">config</th>${head}</tr>
${summary.map((r) => `<tr><td class="t">${configName(r.config, colours)}</td>${cells(r)}</tr>`).join('\n')}</table>
<p class="note">Means per configuration; each analysis row weighted by its episode count (a metric that is undefined in a row, e.g. time to goal without success or distance without a human, is left out of that row's weight).
Intimate and personal: share of time steps with the human closer than 0.45 m and 1.2 m (personal includes intimate).</p>
${links('social_summary', 'pooled table')}
<details><summary>All ${flat.length} rows (per configuration, scenario and human mode)</summary>
<table class="data" id="table-social-all"><tr><th class="t">config</th><th class="t">scenario</th><th>mode</th>${head}</tr>
${flat.map((r) => `<tr><td class="t">${configName(r.config, colours)}</td><td class="t">${esc(r.scenario ?? '–')}</td><td>${esc(r.human_mode)}</td>${cells(r)}</tr>`).join('\n')}</table></details>
${links('social', 'all rows')}</section>`;
}

// Persona cross-evaluation (issue 33): heatmaps, per-scenario tables, the claims, the overlays.
const SIDE_WORD = { left: 'left', right: 'right', not_passed: 'not passed' };
function sideCounts(list) {
  const n = (s) => list.filter((x) => x === s).length;
  return ['left', 'right', 'not_passed'].filter((s) => n(s) > 0).map((s) => `${SIDE_WORD[s]} ×${n(s)}`).join(', ') || '–';
}
const rangeM = (v) => (v.length === 0 ? '–' : `${num(v.reduce((a, x) => a + x, 0) / v.length, 2)} m <span class="ci">(${num(Math.min(...v), 2)}–${num(Math.max(...v), 2)})</span>`);

function personaSection(ps, colours, personaColours) {
  const { matrix: m, claims, sideSvg, fSvg, overlays } = ps;
  const pooled = m.cells.filter((c) => c.scenario === null && (c.metric === 'side_agreement' || c.metric === 'f_t_star_m'));
  const span = (key) => {
    const v = [...new Set(pooled.map((c) => c[key]))].sort((a, b) => a - b);
    return v.length === 1 ? String(v[0]) : `${v[0]}–${v[v.length - 1]}`;
  };
  const oneSeed = pooled.some((c) => c.unit === 'episode');
  const st = m.statistics;
  const pct0 = `${(100 * st.confidence).toFixed(0)} %`;
  const behind = `${span('seeds')} training seed${span('seeds') === '1' ? '' : 's'} and ${span('episodes')} episodes per cell${oneSeed ? ' (one seed: the interval is over episodes)' : ''}; mean with its ${pct0} stratified-bootstrap interval across training seeds (${st.resamples} resamples, seed ${st.seed})`;
  const iv = (c, share) => {
    if (!c || c.mean.point === null) return '–';
    const f = (v) => (v === null ? '–' : share ? (100 * v).toFixed(1) : v.toFixed(3));
    return `${f(c.mean.point)}${share ? ' %' : ' m'} <span class="ci">[${f(c.mean.ci[0])}, ${f(c.mean.ci[1])}]</span>`;
  };
  const personaName = (p) => `<span class="persona" data-persona="${esc(p)}"><svg class="persona-key" width="22" height="10" viewBox="0 0 22 10"><path d="M1,5H21" stroke="${personaColours.get(p)}" stroke-width="2.4" stroke-dasharray="6 3"/></svg>${esc(p).replace(/([/_-])/g, '$1<wbr>')}</span>`;
  const rowName = (r) => `${configName(r, colours)}${personaOfRow(r) ? '' : ' <span class="ci">(no persona)</span>'}`;
  const tables = m.scenarios.map((sc) => {
    const refs = m.references.filter((r) => r.scenario === sc);
    const obstacle = m.obstacles[sc];
    const head = `<tr><th class="t">${esc(sc)}</th>${m.columns.map((p) => `<th class="t">${personaName(p)}</th>`).join('')}<th class="t">own passing (episodes)</th></tr>`;
    const demo = (p, f) => f(refs.filter((r) => r.persona === p));
    const refRows = [
      `<tr class="demo"><td class="t">demonstrated side${obstacle ? ` (obstacle ${esc(obstacle.name)})` : ''}</td>${m.columns.map((p) => `<td class="t">${demo(p, (rs) => sideCounts(rs.map((r) => r.side)) + (obstacle ? `; obstacle ${sideCounts(rs.map((r) => r.obstacle_side))}` : ''))}</td>`).join('')}<td></td></tr>`,
      `<tr class="demo"><td class="t">demonstrated closest approach, mean (min–max)</td>${m.columns.map((p) => `<td>${demo(p, (rs) => rangeM(rs.map((r) => r.closest_m)))}</td>`).join('')}<td></td></tr>`,
    ];
    const body = m.rows.map((row, k) => {
      const eps = m.episodes.filter((e) => e.row === row && e.scenario === sc);
      const cells = m.columns.map((p) => {
        const diag = personaOfRow(row) === p;
        return `<td class="${diag ? 'diag' : ''}" data-row="${esc(row)}" data-column="${esc(p)}">side ${iv(cellOf(m, row, p, sc, 'side_agreement'), true)}<br>f(t*) ${iv(cellOf(m, row, p, sc, 'f_t_star_m'), false)}</td>`;
      }).join('');
      return `<tr${k === 0 ? ' class="sep"' : ''}><td class="t">${rowName(row)}</td>${cells}<td class="t">${sideCounts(eps.map((e) => e.side))}<br><span class="ci">closest ${eps.length ? `${num(eps.reduce((a, e) => a + e.closest_m, 0) / eps.length, 2)} m` : '–'}</span></td></tr>`;
    }).join('\n');
    return `<table class="data personas" id="table-personas-${esc(sc.toLowerCase().replace(/[^a-z0-9]+/g, '-'))}" data-scenario="${esc(sc)}">${head}\n${refRows.join('\n')}\n${body}</table>`;
  }).join('\n');
  const legend = `<p class="persona-legend">${m.columns.map((p) => personaName(p)).join(' ')} <span class="ci">demonstrations (dashed)</span>&nbsp;&nbsp; ${m.rows.map((r) => `<span class="row-key"><svg class="persona-key" width="22" height="10" viewBox="0 0 22 10"><path d="M1,5H21" stroke="${colours.get(r)}" stroke-width="2"/></svg>${configName(r, colours)}</span>`).join(' ')} <span class="ci">robot paths</span></p>`;
  const overlayCells = overlays.cells.map((c) => (c.svg
    ? `<div class="persona-cell"><div class="persona-cell-head"><b>${esc(c.scenario)}</b> <span class="ci">${c.episodes} episodes of ${c.rowsDrawn.length} controllers</span>${c.same.map((g) => `<br><span class="ci same-demos">same demonstrations (drawn over each other): ${g.map(esc).join(' = ')}</span>`).join('')}</div>${c.svg}</div>`
    : `<div class="persona-cell missing"><b>${esc(c.scenario)}</b>: trajectories.json has no entry of this scenario</div>`)).join('');
  return `<section id="sec-personas"><h2>Personas: does the robot do what its person showed it?</h2>
<p class="note">Each row controller's demonstration-scenario episodes are measured against each column persona's demonstration of the same situation (start, goal, human).
Side agreement: the share of episodes passing the person${Object.keys(m.obstacles).length ? ' (and the scenario\'s obstacle)' : ''} on the same side as that persona's demonstration; f(t*): the deviation-aware Fréchet distance to it.
A controller that learned from persona P (VAE-HA-P; VAE-HA learned from the paper's demonstrations) should agree best with column P: its cell is framed.</p>
<div class="persona-heatmaps"><figure id="fig-persona-side">${sideSvg}<figcaption>Side agreement, pooled over the ${m.scenarios.length} scenarios: ${behind}. Framed: the row's own persona. Episodes that never pass the person count as disagreeing.</figcaption></figure>
<figure id="fig-persona-ftstar">${fSvg}<figcaption>f(t*) in metres (lower is closer), pooled over the ${m.scenarios.length} scenarios: ${behind}. Framed: the row's own persona.</figcaption></figure></div>
<h3>Per scenario</h3>
<p class="note">Per scenario: each persona's demonstrated passing side and closest approach to the person (over its demonstrations of the scenario), then each controller's side agreement and f(t*) against each persona (${pct0} intervals), and the sides its own episodes passed on.</p>
<div class="persona-tables">${tables}</div>
${links('persona_matrix', 'matrix cells')}${links('persona_references', 'demonstrations')}${links('persona_episodes', 'episodes')}
<h3>Persona claims</h3>
<div id="sec-persona-claims">${claimsBody(claims, 'table-persona-claims', 'persona_claims')}</div>
<h3>Trajectories against the personas</h3>
<figure id="fig-persona-trajectories">${legend}<div class="persona-cells">${overlayCells}</div><figcaption>Per scenario with demonstrations: each persona's demonstrations (dashed, one colour per persona) over the floor plan, and every row controller's robot paths in that scenario (one colour per controller, as elsewhere on the page; trajectories.json's episodes); the human red, start black, goal a blue star, × a collision, ○ a timeout. Every cell at ${overlays.pxPerM === null ? '–' : overlays.pxPerM.toFixed(1)} pixels per metre (bar: 1 m).</figcaption></figure>
</section>`;
}

export function page(parts) {
  const { run } = parts;
  return `<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8">
<meta http-equiv="Content-Security-Policy" content="default-src 'none'; style-src 'unsafe-inline'">
<meta name="viewport" content="width=device-width, initial-scale=1">
<title>pernav report: ${esc(run.manifest)} (seed ${run.seed})</title>
<style>${CSS}</style></head>
<body>
${header(run)}
<main>
<nav><a href="#sec-claims">Paper vs us</a><a href="#sec-aggregates">Aggregates</a>${parts.personas ? '<a href="#sec-personas">Personas</a>' : ''}<a href="#sec-trajectories">Trajectories</a><a href="#sec-rates">Rates</a><a href="#sec-frechet">Fréchet</a><a href="#sec-social">Social metrics</a><a href="#sec-learning">Learning curves</a><a href="tables/run.json">run.json</a></nav>
${claimsSection(parts.claims)}
${aggregateSection(parts.aggregateRows, parts.aggregateStats, parts.colours)}
${parts.personas ? personaSection(parts.personas, parts.colours, parts.personaColours) : ''}
${trajectorySection(parts.grid, parts.legend, parts.colours)}
${ratesSection(parts.ratesSvg, parts.rateSummary, parts.rateRows, parts.colours)}
${frechetSection(parts.tStarSvg, parts.fStarSvg, parts.frechetSummary, run, parts.colours)}
${socialSection(parts.socialSummary, parts.socialRows, parts.colours)}
${learningSection(parts.learningSvg, parts.learningSummary, parts.colours)}
</main></body></html>
`;
}
