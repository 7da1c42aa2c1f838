// Reads and checks the analysis stage's JSON files (schema: ../README.md).
// Every check runs before anything is written, so a bad input never leaves a
// partial report behind; every error names the file and the field.
import { existsSync, readFileSync } from 'node:fs';
import { join } from 'node:path';

export class InputError extends Error {
  constructor(file, where, message) {
    super(where ? `${file}: ${where}: ${message}` : `${file}: ${message}`);
    this.name = 'InputError';
    this.file = file;
    this.where = where;
  }
}

// V8 in Node 20 omits the position for some syntax errors; this scanner finds
// the byte offset of the first one so the message can name line and column.
function firstSyntaxErrorOffset(text) {
  let i = 0;
  const ws = () => { while (i < text.length && ' \t\n\r'.includes(text[i])) i++; };
  const fail = () => { throw i; };
  const lit = (word) => { if (text.startsWith(word, i)) i += word.length; else fail(); };
  const string = () => {
    i++;
    while (i < text.length && text[i] !== '"') {
      if (text.charCodeAt(i) < 0x20) fail();
      if (text[i] === '\\') {
        i++;
        if (text[i] === 'u') {
          if (!/^[0-9a-fA-F]{4}$/.test(text.slice(i + 1, i + 5))) fail();
          i += 4;
        } else if (!'"\\/bfnrt'.includes(text[i] ?? '')) fail();
      }
      i++;
    }
    if (i >= text.length) fail();
    i++;
  };
  const number = () => {
    const m = /^-?(0|[1-9]\d*)(\.\d+)?([eE][+-]?\d+)?/.exec(text.slice(i, i + 400));
    if (!m) fail();
    i += m[0].length;
  };
  const value = () => {
    ws();
    const c = text[i];
    if (c === '{') {
      i++; ws();
      if (text[i] === '}') { i++; return; }
      for (;;) {
        ws(); if (text[i] !== '"') fail(); string(); ws();
        if (text[i] !== ':') fail(); i++; value(); ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === '}') { i++; return; }
        fail();
      }
    } else if (c === '[') {
      i++; ws();
      if (text[i] === ']') { i++; return; }
      for (;;) {
        value(); ws();
        if (text[i] === ',') { i++; continue; }
        if (text[i] === ']') { i++; return; }
        fail();
      }
    } else if (c === '"') string();
    else if (c === 't') lit('true');
    else if (c === 'f') lit('false');
    else if (c === 'n') lit('null');
    else number();
  };
  try {
    value(); ws();
    return i < text.length ? i : -1;
  } catch (offset) {
    if (typeof offset === 'number') return offset;
    throw offset;
  }
}

function lineCol(text, offset) {
  let line = 1, col = 1;
  for (let k = 0; k < offset && k < text.length; k++) {
    if (text[k] === '\n') { line++; col = 1; } else col++;
  }
  return { line, col };
}

function readJson(dir, file) {
  let text;
  try {
    text = readFileSync(join(dir, file), 'utf8');
  } catch (e) {
    const why = e.code === 'ENOENT' ? 'file is missing' : `cannot be read (${e.code ?? e.message})`;
    throw new InputError(file, '', `${why} in ${dir}`);
  }
  try {
    return JSON.parse(text);
  } catch (e) {
    const offset = firstSyntaxErrorOffset(text);
    const at = offset >= 0 ? offset : text.length;
    const { line, col } = lineCol(text, at);
    throw new InputError(file, `line ${line}, column ${col} (byte ${Buffer.byteLength(text.slice(0, at))})`,
      `not valid JSON (${e.message.split('\n')[0].slice(0, 120)})`);
  }
}

// A checker bound to one file; `p` is the JSON path of the value at hand.
function checker(file) {
  const err = (p, msg) => { throw new InputError(file, p || '(top level)', msg); };
  const show = (v) => {
    const s = JSON.stringify(v);
    return s === undefined ? String(v) : (s.length > 60 ? s.slice(0, 57) + '...' : s);
  };
  const c = {
    err,
    object(v, p) {
      if (v === null || typeof v !== 'object' || Array.isArray(v)) err(p, `expected an object, got ${show(v)}`);
      return v;
    },
    field(o, key, p) {
      c.object(o, p);
      const fp = p ? `${p}.${key}` : key;
      if (!Object.prototype.hasOwnProperty.call(o, key)) err(fp, 'field is missing');
      return [o[key], fp];
    },
    array(v, p, minLength = 0) {
      if (!Array.isArray(v)) err(p, `expected a list, got ${show(v)}`);
      if (v.length < minLength) err(p, `expected at least ${minLength} entries, got ${v.length}`);
      return v;
    },
    string(v, p, nonEmpty = true) {
      if (typeof v !== 'string') err(p, `expected a string, got ${show(v)}`);
      if (nonEmpty && v.length === 0) err(p, 'expected a non-empty string');
      return v;
    },
    bool(v, p) {
      if (typeof v !== 'boolean') err(p, `expected true or false, got ${show(v)}`);
      return v;
    },
    number(v, p, { min = -Infinity, max = Infinity, integer = false } = {}) {
      if (typeof v !== 'number' || !Number.isFinite(v)) err(p, `expected a finite number, got ${show(v)}`);
      if (integer && !Number.isInteger(v)) err(p, `expected an integer, got ${show(v)}`);
      if (v < min || v > max) err(p, `expected a value in [${min}, ${max}], got ${show(v)}`);
      return v;
    },
    oneOf(v, p, allowed) {
      if (!allowed.includes(v)) err(p, `expected one of ${allowed.map((a) => JSON.stringify(a)).join(', ')}, got ${show(v)}`);
      return v;
    },
    point(v, p) {
      if (!Array.isArray(v) || v.length !== 2) err(p, `expected a point [x, y] in metres, got ${show(v)}`);
      c.number(v[0], `${p}[0]`);
      c.number(v[1], `${p}[1]`);
      return v;
    },
    polyline(v, p, minLength) {
      c.array(v, p, minLength);
      v.forEach((q, k) => c.point(q, `${p}[${k}]`));
      return v;
    },
    interval01(v, p) {
      if (!Array.isArray(v) || v.length !== 2) err(p, `expected an interval [lo, hi], got ${show(v)}`);
      c.number(v[0], `${p}[0]`, { min: 0, max: 1 });
      c.number(v[1], `${p}[1]`, { min: 0, max: 1 });
      if (v[0] > v[1]) err(p, `lower bound ${v[0]} exceeds upper bound ${v[1]}`);
      return v;
    },
    humanMode(v, p) {
      if (v === 'random' || v === 'demo') return v;
      if (Number.isInteger(v) && v >= 1 && v <= 5) return v;
      return err(p, `expected a human mode 1..5, "random" or "demo", got ${show(v)}`);
    },
    nullable(v, p, f) { return v === null ? null : f(v, p); },
  };
  return c;
}

// Rates may be rounded by the analysis; these tolerances accept 3 decimals.
const RATE_TOL = 1.5e-3;
const METRE_TOL = 1e-6;

function checkRun(run) {
  const c = checker('run.json');
  c.object(run, '');
  const get = (k) => c.field(run, k, '');
  c.string(...get('manifest'));
  c.string(...get('manifest_hash'));
  c.number(...get('seed'), { integer: true });
  c.string(...get('code_version'));
  c.oneOf(...get('frechet'), ['continuous', 'discrete']);
  c.number(...get('wall_time_s'), { min: 0 });
  c.number(...get('jobs_ran'), { min: 0, integer: true });
  c.number(...get('jobs_reused'), { min: 0, integer: true });
  const [stages, sp] = get('stages');
  c.array(stages, sp).forEach((s, k) => {
    const p = `${sp}[${k}]`;
    c.string(...c.field(s, 'stage', p));
    c.number(...c.field(s, 'jobs', p), { min: 0, integer: true });
    c.number(...c.field(s, 'wall_s', p), { min: 0 });
  });
  const [departures, dp] = get('departures');
  c.array(departures, dp).forEach((d, k) => {
    const p = `${dp}[${k}]`;
    for (const key of ['key', 'value', 'paper', 'doc']) c.string(...c.field(d, key, p));
  });
  // Optional: the runner tune page the report links (report.search_page).
  if (Object.prototype.hasOwnProperty.call(run, 'search_page')) {
    const [page, pp] = get('search_page');
    c.string(...c.field(page, 'href', pp));
    const [exists, ep] = c.field(page, 'exists', pp);
    if (typeof exists !== 'boolean') c.err(ep, `expected true or false, got ${JSON.stringify(exists)}`);
  }
  return run;
}

function checkRates(rates) {
  const c = checker('rates.json');
  c.array(rates, '', 1);
  const seen = new Set();
  rates.forEach((r, k) => {
    const p = `[${k}]`;
    const config = c.string(...c.field(r, 'config', p));
    const mode = c.humanMode(...c.field(r, 'human_mode', p));
    const scene = c.string(...c.field(r, 'scene', p));
    const scenario = c.nullable(...c.field(r, 'scenario', p), c.string);
    const n = c.number(...c.field(r, 'episodes', p), { min: 1, integer: true });
    let sum = 0;
    for (const outcome of ['success', 'collision', 'timeout']) {
      const rate = c.number(...c.field(r, outcome, p), { min: 0, max: 1 });
      const [ci, cp] = c.field(r, `${outcome}_ci`, p);
      c.interval01(ci, cp);
      if (rate < ci[0] - RATE_TOL || rate > ci[1] + RATE_TOL) c.err(cp, `interval ${JSON.stringify(ci)} does not contain the rate ${rate}`);
      sum += rate;
    }
    if (Math.abs(sum - 1) > 2 * RATE_TOL) c.err(p, `success + collision + timeout = ${sum}, expected 1`);
    const [kinds, kp] = c.field(r, 'collisions_by_kind', p);
    c.object(kinds, kp);
    let collisions = 0;
    for (const kind of ['wall', 'furniture', 'human']) c.field(kinds, kind, kp);
    for (const [kind, count] of Object.entries(kinds)) collisions += c.number(count, `${kp}.${kind}`, { min: 0, integer: true });
    // One kind per collision episode (the first contact ends the episode).
    if (Math.abs(collisions - r.collision * n) > RATE_TOL * n + 0.5) {
      c.err(kp, `counts add up to ${collisions} collisions, but collision ${r.collision} x ${n} episodes = ${r.collision * n}`);
    }
    const key = JSON.stringify([config, mode, scene, scenario, r.seed ?? null]);
    if (seen.has(key)) c.err(p, `duplicate row for config ${config}, human_mode ${mode}, scene ${scene}, scenario ${scenario}${r.seed === undefined ? '' : `, seed ${r.seed}`}`);
    seen.add(key);
  });
  return rates;
}

function checkFrechet(rows, frechetKind) {
  const c = checker('frechet.json');
  c.array(rows, '');
  rows.forEach((r, k) => {
    const p = `[${k}]`;
    c.string(...c.field(r, 'scenario', p));
    c.string(...c.field(r, 'config', p));
    c.number(...c.field(r, 'episode', p), { min: 0, integer: true });
    c.number(...c.field(r, 't_star', p), { min: 0, max: 1 });
    const f = c.number(...c.field(r, 'f_t_star_m', p), { min: 0 });
    const cont = c.number(...c.field(r, 'frechet_m', p), { min: 0 });
    const disc = c.number(...c.field(r, 'discrete_frechet_m', p), { min: 0 });
    c.oneOf(...c.field(r, 'direction', p), ['forward', 'reversed']);
    // Facts of the metric: discrete >= continuous, and f(t) <= F(A, B) for every t.
    if (cont > disc + METRE_TOL) c.err(`${p}.frechet_m`, `continuous Fréchet ${cont} exceeds the discrete one ${disc}`);
    const full = frechetKind === 'discrete' ? disc : cont;
    if (f > full + METRE_TOL) {
      c.err(`${p}.f_t_star_m`, `f(t*) = ${f} exceeds the full ${frechetKind} Fréchet distance ${full}`);
    }
  });
  return rows;
}

function checkSocial(rows) {
  const c = checker('social.json');
  c.array(rows, '');
  rows.forEach((r, k) => {
    const p = `[${k}]`;
    c.string(...c.field(r, 'config', p));
    c.nullable(...c.field(r, 'scenario', p), c.string);
    c.humanMode(...c.field(r, 'human_mode', p));
    c.number(...c.field(r, 'episodes', p), { min: 1, integer: true });
    c.number(...c.field(r, 'path_length_m', p), { min: 0 });
    c.nullable(...c.field(r, 'time_to_goal_s', p), (v, q) => c.number(v, q, { min: 0 }));
    c.nullable(...c.field(r, 'min_human_distance_m', p), (v, q) => c.number(v, q, { min: 0 }));
    c.number(...c.field(r, 'intimate_share', p), { min: 0, max: 1 });
    c.number(...c.field(r, 'personal_share', p), { min: 0, max: 1 });
    c.number(...c.field(r, 'path_irregularity', p), { min: 0 });
    c.number(...c.field(r, 'mean_jerk', p), { min: 0 });
  });
  return rows;
}

function checkTrajectories(doc) {
  const c = checker('trajectories.json');
  const [scenarios, sp] = c.field(doc, 'scenarios', '');
  c.array(scenarios, sp);
  const seen = new Set();
  scenarios.forEach((s, k) => {
    const p = `${sp}[${k}]`;
    const name = c.string(...c.field(s, 'scenario', p));
    c.string(...c.field(s, 'title', p));
    const config = c.string(...c.field(s, 'config', p));
    const key = `${name}\u0000${config}`;
    if (seen.has(key)) c.err(p, `second entry for scenario ${name} and config ${config}`);
    seen.add(key);
    const [scene, scp] = c.field(s, 'scene', p);
    c.string(...c.field(scene, 'name', scp));
    const [walls, wp] = c.field(scene, 'walls', scp);
    // A wall is a centre line (list of points) or a footprint ({"polygon": [...]}, as world2d's Block).
    c.array(walls, wp, 1).forEach((w, j) => {
      if (Array.isArray(w)) c.polyline(w, `${wp}[${j}]`, 2);
      else c.polyline(...c.field(w, 'polygon', `${wp}[${j}]`), 3);
    });
    for (const part of ['furniture', 'rooms']) {
      const [items, ip] = c.field(scene, part, scp);
      c.array(items, ip).forEach((f, j) => {
        c.string(...c.field(f, 'name', `${ip}[${j}]`));
        const [poly, pp] = c.field(f, 'polygon', `${ip}[${j}]`);
        c.polyline(poly, pp, 3);
      });
    }
    c.polyline(...c.field(s, 'demonstration', p), 2);
    c.polyline(...c.field(s, 'human_demo', p), 0);
    const [episodes, ep] = c.field(s, 'episodes', p);
    c.array(episodes, ep).forEach((e, j) => {
      const q = `${ep}[${j}]`;
      const [robot, rp] = c.field(e, 'robot', q);
      c.polyline(robot, rp, 1);
      c.polyline(...c.field(e, 'human', q), 0);
      const [inView, vp] = c.field(e, 'human_in_view', q);
      c.array(inView, vp).forEach((b, i) => c.bool(b, `${vp}[${i}]`));
      if (inView.length !== robot.length) c.err(vp, `has ${inView.length} entries, expected one per robot point (${robot.length})`);
      c.point(...c.field(e, 'start', q));
      c.point(...c.field(e, 'goal', q));
      c.oneOf(...c.field(e, 'outcome', q), ['goal', 'collision', 'timeout']);
    });
  });
  return doc;
}

export const VERDICTS = ['supported', 'contradicted', 'inconclusive', 'not evaluated'];
// experiments/claims/README.md's comparison kinds.
const COMPARES = ['best_of_set', 'less', 'greater', 'not_worse', 'at_least', 'at_most', 'smaller_gap'];

// {point, ci: [lo, hi]} as claims/src/output.cpp writes it; a non-finite figure is null.
function checkInterval(c, v, p, { nullable = false, min = -Infinity, max = Infinity } = {}) {
  const num = (x, q) => (nullable && x === null ? null : c.number(x, q, { min, max }));
  const point = num(...c.field(v, 'point', p));
  const [ci, cp] = c.field(v, 'ci', p);
  if (!Array.isArray(ci) || ci.length !== 2) c.err(cp, 'expected an interval [lo, hi]');
  const lo = num(ci[0], `${cp}[0]`), hi = num(ci[1], `${cp}[1]`);
  if (lo !== null && hi !== null && lo > hi) c.err(cp, `lower bound ${lo} exceeds upper bound ${hi}`);
  return { point, lo, hi };
}

function checkFigure(c, f, p) {
  c.string(...c.field(f, 'operand', p));
  c.string(...c.field(f, 'metric', p));
  c.number(...c.field(f, 'seeds', p), { min: 1, integer: true });
  const n = c.number(...c.field(f, 'episodes', p), { min: 1, integer: true });
  const before = c.number(...c.field(f, 'episodes_before_where', p), { min: 0, integer: true });
  if (before < n) c.err(`${p}.episodes_before_where`, `${before} is fewer than the ${n} episodes kept`);
  checkInterval(c, ...c.field(f, 'mean', p), { nullable: true });
  checkInterval(c, ...c.field(f, 'iqm', p), { nullable: true });
  c.nullable(...c.field(f, 't_star', p), (v, q) => checkInterval(c, v, q, { nullable: true, min: 0, max: 1 }));
}

// The verdict a test's interval gives (experiments/claims/README.md, "Verdicts").
export function verdictOf(lo, hi, boundary, side) {
  const above = lo > boundary, below = hi < boundary;
  if (side === 'above') return above ? 'supported' : below ? 'contradicted' : 'inconclusive';
  return below ? 'supported' : above ? 'contradicted' : 'inconclusive';
}

// A claim is the conjunction of its tests.
export function claimVerdictOf(verdicts) {
  if (verdicts.includes('contradicted')) return 'contradicted';
  if (verdicts.includes('not evaluated')) return 'not evaluated';
  return verdicts.every((v) => v === 'supported') ? 'supported' : 'inconclusive';
}

function checkTest(c, t, p) {
  c.oneOf(...c.field(t, 'compare', p), COMPARES);
  c.oneOf(...c.field(t, 'aggregate', p), ['mean', 'iqm', 'median']);
  const verdict = c.oneOf(...c.field(t, 'verdict', p), VERDICTS);
  c.string(...c.field(t, 'summary', p));
  if (verdict === 'not evaluated') {
    c.string(...c.field(t, 'reason', p));
    return verdict;
  }
  c.string(...c.field(t, 'statement', p));
  const [value, vp] = c.field(t, 'value', p);
  const { lo, hi } = checkInterval(c, value, vp);
  const boundary = c.number(...c.field(t, 'boundary', p));
  const side = c.oneOf(...c.field(t, 'claimed_side', p), ['above', 'below']);
  const unit = c.oneOf(...c.field(t, 'unit', p), ['seed', 'episode']);
  const seeds = c.number(...c.field(t, 'seeds', p), { min: 1, integer: true });
  c.number(...c.field(t, 'episodes', p), { min: 1, integer: true });
  const fewest = c.number(...c.field(t, 'fewest_seeds', p), { min: 1, integer: true });
  if (fewest > seeds) c.err(`${p}.fewest_seeds`, `${fewest} exceeds the test's ${seeds} seeds`);
  if ((unit === 'seed') !== (fewest >= 2)) c.err(`${p}.unit`, `unit "${unit}" with fewest_seeds ${fewest} (episodes are the unit below two seeds)`);
  c.nullable(...c.field(t, 'probability_of_improvement', p), (v, q) => checkInterval(c, v, q, { nullable: true, min: 0, max: 1 }));
  const [figures, fp] = c.field(t, 'figures', p);
  c.array(figures, fp, 1).forEach((f, k) => checkFigure(c, f, `${fp}[${k}]`));
  const expected = verdictOf(lo, hi, boundary, side);
  if (verdict !== expected) c.err(`${p}.verdict`, `"${verdict}", but the interval [${lo}, ${hi}] against ${boundary} (claimed ${side}) gives "${expected}"`);
  return verdict;
}

// claims.json: the claims module's results_json (experiments/claims/src/output.cpp).
// persona_claims.json has the same format (the personas stage's claims).
function checkClaims(doc, file = 'claims.json') {
  const c = checker(file);
  // The old format (a list of {claim, paper, ours, holds}: one seed's point estimates) is no longer read.
  if (Array.isArray(doc)) c.err('', 'a list (the old claims format); expected the claims module\'s results {statistics, claims}');
  const [stats, sp] = c.field(doc, 'statistics', '');
  c.string(...c.field(stats, 'claims_file', sp));
  c.number(...c.field(stats, 'resamples', sp), { min: 1, integer: true });
  const confidence = c.number(...c.field(stats, 'confidence', sp), { min: 0, max: 1 });
  if (confidence === 0 || confidence === 1) c.err(`${sp}.confidence`, 'expected a value strictly between 0 and 1');
  c.number(...c.field(stats, 'seed', sp), { integer: true });
  c.string(...c.field(stats, 'method', sp));
  const [claims, cp] = c.field(doc, 'claims', '');
  const ids = new Set();
  c.array(claims, cp).forEach((r, k) => {
    const p = `${cp}[${k}]`;
    const id = c.string(...c.field(r, 'id', p));
    if (ids.has(id)) c.err(`${p}.id`, `second claim with id ${id}`);
    ids.add(id);
    c.string(...c.field(r, 'claim', p));
    c.string(...c.field(r, 'paper', p));
    const verdict = c.oneOf(...c.field(r, 'verdict', p), VERDICTS);
    c.string(...c.field(r, 'ours', p), false);
    const holds = c.nullable(...c.field(r, 'holds', p), c.bool);
    const [tests, tp] = c.field(r, 'tests', p);
    const verdicts = c.array(tests, tp, 1).map((t, j) => checkTest(c, t, `${tp}[${j}]`));
    if (verdict !== claimVerdictOf(verdicts)) c.err(`${p}.verdict`, `"${verdict}", but its tests give "${claimVerdictOf(verdicts)}"`);
    const expected = verdict === 'supported' ? true : verdict === 'contradicted' ? false : null;
    if (holds !== expected) c.err(`${p}.holds`, `${holds} does not match the verdict "${verdict}"`);
  });
  return { statistics: stats, claims };
}

// aggregates.json: the claims module's aggregates_json (experiments/claims/src/aggregates.cpp).
function checkAggregates(doc) {
  const c = checker('aggregates.json');
  const [stats, sp] = c.field(doc, 'statistics', '');
  c.number(...c.field(stats, 'resamples', sp), { min: 1, integer: true });
  c.number(...c.field(stats, 'confidence', sp), { min: 0, max: 1 });
  c.number(...c.field(stats, 'seed', sp), { integer: true });
  const [rows, rp] = c.field(doc, 'rows', '');
  const seen = new Set();
  c.array(rows, rp).forEach((r, k) => {
    const p = `${rp}[${k}]`;
    const config = c.string(...c.field(r, 'config', p));
    const population = c.oneOf(...c.field(r, 'population', p), ['random', 'scenario']);
    const metric = c.string(...c.field(r, 'metric', p));
    const unit = c.oneOf(...c.field(r, 'unit', p), ['seed', 'episode']);
    const seeds = c.number(...c.field(r, 'seeds', p), { min: 1, integer: true });
    c.number(...c.field(r, 'episodes', p), { min: 1, integer: true });
    if ((unit === 'seed') !== (seeds >= 2)) c.err(`${p}.unit`, `unit "${unit}" with ${seeds} seeds (episodes are the unit below two seeds)`);
    checkInterval(c, ...c.field(r, 'mean', p), { nullable: true });
    checkInterval(c, ...c.field(r, 'iqm', p), { nullable: true });
    const tStar = c.nullable(...c.field(r, 't_star', p), (v, q) => checkInterval(c, v, q, { nullable: true, min: 0, max: 1 }));
    // t* stands beside every f(t*): f alone rewards leaving the demonstration at once.
    if (metric === 'f_t_star_m' && tStar === null) c.err(`${p}.t_star`, 'f(t*) without the t* of the same episodes');
    const key = JSON.stringify([config, population, metric]);
    if (seen.has(key)) c.err(p, `duplicate row for config ${config}, population ${population}, metric ${metric}`);
    seen.add(key);
  });
  return doc;
}

// learning_curves.json: the validations during training (runner/pipeline/src/report.cpp
// reads them from the train jobs' validation.csv); empty when no training validated.
function checkLearningCurves(rows) {
  const c = checker('learning_curves.json');
  const seen = new Set();
  c.array(rows, '').forEach((r, k) => {
    const p = `[${k}]`;
    const config = c.string(...c.field(r, 'config', p));
    const seed = c.number(...c.field(r, 'seed', p), { integer: true, min: 0 });
    const step = c.number(...c.field(r, 'step', p), { integer: true, min: 0 });
    const split = c.oneOf(...c.field(r, 'split', p), ['random', 'scenario']);
    c.number(...c.field(r, 'episodes', p), { integer: true, min: 1 });
    let sum = 0;
    for (const outcome of ['success', 'collision', 'timeout']) sum += c.number(...c.field(r, outcome, p), { min: 0, max: 1 });
    // validation.csv holds 4 decimals.
    if (Math.abs(sum - 1) > 3e-4) c.err(p, `success + collision + timeout = ${sum}, expected 1`);
    c.number(...c.field(r, 'mean_speed_mps', p), { min: 0 });
    c.number(...c.field(r, 'mean_return', p));
    const key = JSON.stringify([config, seed, step, split]);
    if (seen.has(key)) c.err(p, `duplicate row for config ${config}, seed ${seed}, step ${step}, split ${split}`);
    seen.add(key);
  });
  return rows;
}

// The training seed of a rates or frechet row (eval/NAME/seedI), required.
function checkSeeds(file, rows) {
  const c = checker(file);
  rows.forEach((r, k) => {
    const has = Object.prototype.hasOwnProperty.call(r, 'seed');
    if (!has) c.err(`[${k}].seed`, 'field is missing (the training seed)');
    else c.number(r.seed, `[${k}].seed`, { integer: true });
  });
}

export const PERSONA_METRICS = ['side_agreement', 'clearance_error_m', 'min_human_distance_m', 'f_t_star_m', 't_star', 'frechet_m', 'success'];
const SHARE_METRICS = ['side_agreement', 't_star', 'success'];
const SIDES = ['left', 'right', 'not_passed'];

// persona_matrix.json: the personas stage's cross-evaluation (runner/pipeline/src/stages/personas.cpp).
function checkPersonaMatrix(doc) {
  const c = checker('persona_matrix.json');
  c.object(doc, '');
  const names = (key) => {
    const [v, p] = c.field(doc, key, '');
    const seen = new Set();
    c.array(v, p, 1).forEach((n, k) => {
      c.string(n, `${p}[${k}]`);
      if (seen.has(n)) c.err(`${p}[${k}]`, `${JSON.stringify(n)} listed twice`);
      seen.add(n);
    });
    return seen;
  };
  const rows = names('rows'), columns = names('columns'), scenarios = names('scenarios');
  const known = (set, what) => (v, p) => {
    c.string(v, p);
    if (!set.has(v)) c.err(p, `${JSON.stringify(v)} is not one of the ${what} (${[...set].join(', ')})`);
    return v;
  };
  const [obstacles, op] = c.field(doc, 'obstacles', '');
  c.object(obstacles, op);
  for (const sc of Object.keys(obstacles).sort()) {
    const p = `${op}.${sc}`;
    known(scenarios, 'scenarios')(sc, p);
    c.string(...c.field(obstacles[sc], 'name', p));
    c.point(...c.field(obstacles[sc], 'centre', p));
  }
  const [stats, sp] = c.field(doc, 'statistics', '');
  c.number(...c.field(stats, 'resamples', sp), { min: 1, integer: true });
  const confidence = c.number(...c.field(stats, 'confidence', sp), { min: 0, max: 1 });
  if (confidence === 0 || confidence === 1) c.err(`${sp}.confidence`, 'expected a value strictly between 0 and 1');
  c.number(...c.field(stats, 'seed', sp), { integer: true });
  const [cells, cp] = c.field(doc, 'cells', '');
  const seen = new Set();
  c.array(cells, cp, 1).forEach((r, k) => {
    const p = `${cp}[${k}]`;
    const row = known(rows, 'rows')(...c.field(r, 'row', p));
    const column = known(columns, 'columns')(...c.field(r, 'column', p));
    const scenario = c.nullable(...c.field(r, 'scenario', p), known(scenarios, 'scenarios'));
    const metric = c.oneOf(...c.field(r, 'metric', p), PERSONA_METRICS);
    const unit = c.oneOf(...c.field(r, 'unit', p), ['seed', 'episode']);
    const seeds = c.number(...c.field(r, 'seeds', p), { min: 1, integer: true });
    c.number(...c.field(r, 'episodes', p), { min: 1, integer: true });
    if ((unit === 'seed') !== (seeds >= 2)) c.err(`${p}.unit`, `unit "${unit}" with ${seeds} seeds (episodes are the unit below two seeds)`);
    const share = SHARE_METRICS.includes(metric);
    // Shares lie in [0, 1], distances are >= 0.
    checkInterval(c, ...c.field(r, 'mean', p), { nullable: true, min: 0, max: share ? 1 : Infinity });
    const key = JSON.stringify([row, column, scenario, metric]);
    if (seen.has(key)) c.err(p, `second cell for row ${row}, column ${column}, scenario ${scenario}, metric ${metric}`);
    seen.add(key);
  });
  const side = (v, p) => c.oneOf(v, p, SIDES);
  const [refs, rp] = c.field(doc, 'references', '');
  c.array(refs, rp, 1).forEach((r, k) => {
    const p = `${rp}[${k}]`;
    known(columns, 'columns')(...c.field(r, 'persona', p));
    known(scenarios, 'scenarios')(...c.field(r, 'scenario', p));
    c.string(...c.field(r, 'file', p));
    side(...c.field(r, 'side', p));
    c.nullable(...c.field(r, 'obstacle_side', p), side);
    c.number(...c.field(r, 'closest_m', p), { min: 0 });
    c.polyline(...c.field(r, 'drawn', p), 2);
  });
  const [episodes, ep] = c.field(doc, 'episodes', '');
  c.array(episodes, ep).forEach((e, k) => {
    const p = `${ep}[${k}]`;
    known(rows, 'rows')(...c.field(e, 'row', p));
    // The training seed, as the runner writes it (a string) or a number.
    const [seed, seedP] = c.field(e, 'seed', p);
    if (typeof seed === 'string') { if (!/^\d+$/.test(seed)) c.err(seedP, `expected a training seed index, got ${JSON.stringify(seed)}`); } else c.number(seed, seedP, { min: 0, integer: true });
    known(scenarios, 'scenarios')(...c.field(e, 'scenario', p));
    c.string(...c.field(e, 'file', p));
    c.oneOf(...c.field(e, 'outcome', p), ['success', 'collision', 'timeout']);
    side(...c.field(e, 'side', p));
    c.nullable(...c.field(e, 'obstacle_side', p), side);
    c.number(...c.field(e, 'closest_m', p), { min: 0 });
  });
  return doc;
}

// The persona cross-evaluation: both files or neither.
function loadPersonas(dir) {
  const has = ['persona_matrix.json', 'persona_claims.json'].map((f) => existsSync(join(dir, f)));
  if (!has[0] && !has[1]) return null;
  if (has[0] !== has[1]) {
    const [present, missing] = has[0] ? ['persona_matrix.json', 'persona_claims.json'] : ['persona_claims.json', 'persona_matrix.json'];
    throw new InputError(missing, '', `file is missing in ${dir}, but ${present} is there (the personas stage writes both)`);
  }
  return {
    matrix: checkPersonaMatrix(readJson(dir, 'persona_matrix.json')),
    claims: checkClaims(readJson(dir, 'persona_claims.json'), 'persona_claims.json'),
  };
}

// Loads every input; throws InputError on the first problem found.
export function loadAnalysis(dir) {
  const run = checkRun(readJson(dir, 'run.json'));
  const claims = checkClaims(readJson(dir, 'claims.json'));
  const rates = readJson(dir, 'rates.json');
  checkSeeds('rates.json', checker('rates.json').array(rates, '', 1));
  const frechet = readJson(dir, 'frechet.json');
  checkSeeds('frechet.json', checker('frechet.json').array(frechet, ''));
  return {
    run,
    claims,
    rates: checkRates(rates),
    frechet: checkFrechet(frechet, run.frechet),
    social: checkSocial(readJson(dir, 'social.json')),
    trajectories: checkTrajectories(readJson(dir, 'trajectories.json')),
    aggregates: checkAggregates(readJson(dir, 'aggregates.json')),
    learningCurves: checkLearningCurves(readJson(dir, 'learning_curves.json')),
    // null without a cross-evaluation (persona_matrix.json and persona_claims.json absent).
    personas: loadPersonas(dir),
  };
}
