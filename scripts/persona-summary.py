#!/usr/bin/env python3
"""Issue 33's tables of a run with a personas stage (experiments/personas.toml):
the cross-evaluation matrix (rows: the controller, columns: the persona its
scenario episodes are measured against), pooled and per scenario, for side
agreement and f(t*) with their bootstrap intervals over the training seeds;
per row and scenario, the share of episodes passing on each persona's side
(the ambition: at least 0.8 on its own persona's side where the personas
differ in side); and every claim's verdict from persona_claims.json.

    scripts/persona-summary.py RUN_DIR

Reads what the personas stage wrote (runner/pipeline/README.md, "personas");
computes nothing but the shares of the episode list.
"""
import json
import sys
from collections import defaultdict

from run_artifacts import planned_artifacts


def cell_text(cell):
    if cell is None:
        return "-"
    mean = cell["mean"]
    lo, hi = mean["ci"]
    return f"{mean['point']:.2f} ({lo:.2f}-{hi:.2f})"


def matrix(m, metric, scenario):
    cells = {(c["row"], c["column"]): c for c in m["cells"] if c["metric"] == metric and c["scenario"] == scenario}
    if not cells:
        return []
    lines = ["| trained on \\ measured against | " + " | ".join(m["columns"]) + " |",
             "| --- |" + " --- |" * len(m["columns"])]
    for row in m["rows"]:
        lines.append(f"| {row} | " + " | ".join(cell_text(cells.get((row, col))) for col in m["columns"]) + " |")
    return lines


def side_shares(m):
    """(row, scenario) -> {persona: share of the row's episodes on that persona's
    side}: of the person and, where the scenario names one, of the obstacle,
    as the stage's side_agreement counts it."""
    persona_side = {}
    for r in m["references"]:
        persona_side[(r["persona"], r["scenario"], r["file"])] = (r["side"], r["obstacle_side"])
    counts = defaultdict(lambda: defaultdict(int))
    totals = defaultdict(int)
    for e in m["episodes"]:
        key = (e["row"], e["scenario"])
        totals[key] += 1
        for persona in m["columns"]:
            if persona_side.get((persona, e["scenario"], e["file"])) == (e["side"], e["obstacle_side"]):
                counts[key][persona] += 1
    return {k: {p: counts[k][p] / totals[k] for p in m["columns"]} for k in totals}


def main(run_dir):
    artifacts = list(planned_artifacts(run_dir, "personas"))
    if not artifacts:
        sys.exit(f"{run_dir}: no finished personas job in index.json")
    m = json.loads((artifacts[0] / "persona_matrix.json").read_text())
    out = []
    for metric, title in (("side_agreement", "side agreement"), ("f_t_star_m", "f(t*) in m"),
                          ("clearance_error_m", "clearance error in m"), ("success", "success")):
        out += [f"### {title}, pooled over the scenarios", ""] + matrix(m, metric, None) + [""]
    for scenario in m["scenarios"]:
        for metric, title in (("side_agreement", "side agreement"), ("f_t_star_m", "f(t*) in m")):
            lines = matrix(m, metric, scenario)
            if lines:
                out += [f"### {scenario}: {title}", ""] + lines + [""]
    shares = side_shares(m)
    out += ["### share of each row's episodes on each persona's side", "",
            "| row | scenario | " + " | ".join(m["columns"]) + " |", "| --- | --- |" + " --- |" * len(m["columns"])]
    for (row, scenario), share in sorted(shares.items()):
        out.append(f"| {row} | {scenario} | " + " | ".join(f"{share[p]:.2f}" for p in m["columns"]) + " |")
    claims_file = artifacts[0] / "persona_claims.json"
    if claims_file.exists():
        claims = json.loads(claims_file.read_text())["claims"]
        verdicts = defaultdict(int)
        out += ["", "### claims", "", "| id | verdict | ours |", "| --- | --- | --- |"]
        for c in claims:
            verdicts[c["verdict"]] += 1
            out.append(f"| {c['id']} | {c['verdict']} | {c['ours']} |")
        out += ["", ", ".join(f"{n} {v}" for v, n in sorted(verdicts.items()))]
    print("\n".join(out))


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    main(sys.argv[1])
