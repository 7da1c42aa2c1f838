// The persona cross-evaluation of the report fixture: persona_matrix.json and persona_claims.json in the
// personas stage's format (runner/pipeline/src/stages/personas.cpp), made from the fixture's trajectories.
// Rows VAE-HA (persona "paper"), VAE-HA-opposite_side and VAE-ND (none); columns paper and opposite_side.
// Values are seeded and synthetic (not measured): the tests check that the page shows what the file says.
const ROWS = ['VAE-HA', 'VAE-HA-opposite_side', 'VAE-ND'];
const COLUMNS = ['paper', 'opposite_side'];
const round = (v, d = 4) => Math.round(v * 10 ** d) / 10 ** d;

export function personaFiles(traj, trainingSeeds, episodesShown, stream) {
  const scenarios = [...new Set(traj.scenarios.map((e) => e.scenario))];
  const seeds = trainingSeeds.length;
  const unit = seeds >= 2 ? 'seed' : 'episode';
  const demoOf = (sc) => traj.scenarios.find((e) => e.scenario === sc && e.config === 'VAE-HA').demonstration;
  const references = [];
  for (const persona of COLUMNS) {
    for (const sc of scenarios) {
      // opposite_side's demonstration: the paper's bent 0.5 m sideways in the middle (zero at both ends).
      const d = demoOf(sc);
      const drawn = persona === 'paper' ? d : d.map(([x, y], i) => [round(x, 3), round(y + 0.5 * Math.sin((Math.PI * i) / (d.length - 1)), 3)]);
      references.push({ persona, scenario: sc, file: `${sc}_1.toml`, side: persona === 'paper' ? 'right' : 'left',
        obstacle_side: sc === 'couch_static' ? (persona === 'paper' ? 'left' : 'right') : null,
        closest_m: persona === 'paper' ? 1.2 : 0.7, drawn });
    }
  }
  const cells = [];
  for (const row of ROWS) {
    for (const column of COLUMNS) {
      for (const scenario of [null, ...scenarios]) {
        const r = stream(`persona/${row}/${column}/${scenario}`);
        const own = (row === 'VAE-HA' && column === 'paper') || (row === 'VAE-HA-opposite_side' && column === 'opposite_side');
        const side = round(Math.min(1, Math.max(0, (own ? 0.75 : 0.3) + r.normal(0, 0.08))));
        const f = round(Math.max(0.02, (own ? 0.15 : 0.45) + r.normal(0, 0.05)));
        const episodes = seeds * episodesShown * (scenario === null ? scenarios.length : 1);
        const add = (metric, point, half, max = Infinity) => cells.push({ row, column, scenario, metric, unit, seeds, episodes,
          mean: { point, ci: [round(Math.max(0, point - half)), round(Math.min(max, point + half))] } });
        add('side_agreement', side, 0.12, 1);
        add('f_t_star_m', f, 0.06);
        add('success', round(0.6 + 0.2 * r.uniform()), 0.1, 1);
      }
    }
  }
  const episodes = [];
  for (const row of ROWS) {
    for (const seed of trainingSeeds) {
      for (const sc of scenarios) {
        const r = stream(`persona-episode/${row}/${seed}/${sc}`);
        episodes.push({ row, seed: String(seed), scenario: sc, file: `${sc}_1.toml`, outcome: r.bernoulli(0.7) ? 'success' : 'collision',
          side: r.bernoulli(0.5) ? 'left' : 'right', obstacle_side: sc === 'couch_static' ? 'left' : null, closest_m: round(r.uniform(0.4, 1.6)) });
      }
    }
  }
  const matrix = {
    rows: ROWS, columns: COLUMNS, scenarios,
    obstacles: { couch_static: { name: 'couch_seat', centre: [2.4, 0.8] } },
    statistics: { resamples: 400, confidence: 0.95, seed: 1 }, cells, references, episodes,
  };
  return { matrix, claims: personaClaims(cells, seeds, unit, episodesShown * seeds) };
}

// Three claims decided from the matrix's own pooled cells: supported, contradicted, not evaluated.
function personaClaims(cells, seeds, unit, episodes) {
  const pooled = (row, column) => cells.find((c) => c.row === row && c.column === column && c.scenario === null && c.metric === 'side_agreement');
  const test = (cell, boundary, side) => {
    const [lo, hi] = cell.mean.ci;
    const verdict = side === 'above' ? (lo > boundary ? 'supported' : hi < boundary ? 'contradicted' : 'inconclusive')
      : (hi < boundary ? 'supported' : lo > boundary ? 'contradicted' : 'inconclusive');
    const figure = { operand: `${cell.row} vs ${cell.column}`, metric: 'side_agreement', seeds, episodes, episodes_before_where: episodes,
      mean: cell.mean, iqm: cell.mean, t_star: null };
    return { compare: side === 'above' ? 'at_least' : 'at_most', aggregate: 'mean', verdict, summary: `${verdict}: side agreement ${cell.mean.point}`,
      statement: `mean side_agreement: ${cell.row} vs ${cell.column}`, value: cell.mean, boundary, claimed_side: side, unit, seeds, episodes,
      fewest_seeds: seeds, probability_of_improvement: null, figures: [figure] };
  };
  const claim = (id, text, t) => ({ id, claim: text, paper: 'a few demonstrations make the robot behave the way its person prefers',
    verdict: t.verdict, ours: t.summary, holds: t.verdict === 'supported' ? true : t.verdict === 'contradicted' ? false : null, tests: [t] });
  const own = test(pooled('VAE-HA-opposite_side', 'opposite_side'), 0.4, 'above');
  const other = test(pooled('VAE-HA-opposite_side', 'paper'), 0.7, 'above');
  const none = { compare: 'greater', aggregate: 'mean', verdict: 'not evaluated', reason: 'no side_agreement episodes of VAE-HA-wide_berth vs paper in the population',
    summary: 'not evaluated: no side_agreement episodes of VAE-HA-wide_berth vs paper in the population' };
  return {
    statistics: { claims_file: 'claims/personas.toml', resamples: 400, confidence: 0.95, seed: 1, method: 'fixture: intervals of the matrix cells' },
    claims: [
      claim('opposite_side_own', 'The controller trained on opposite_side passes on its side in at least 40 % of episodes', own),
      claim('opposite_side_paper', 'The controller trained on opposite_side still passes on the paper\'s side in at least 70 % of episodes', other),
      claim('wide_berth_paper', 'The controller trained on wide_berth passes on the paper\'s side less often', none),
    ],
  };
}
