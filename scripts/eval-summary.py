#!/usr/bin/env python3
"""Issue 14's table of a run: per configuration, the final evaluation's
success, collision and timeout rates, the share of episodes that ended on
furniture, and mean speed on the random human modes (1-4) and on the
demonstration scenarios (mode 5, no ablation), and on random episodes in the
held-out scenes (eval.scenes), for every training seed, then
the mean and the range over the seeds.

    scripts/eval-summary.py RUN_DIR [--markdown]

Mean speed is path length over driving time (steps times the 0.1 s control
step), per episode, averaged over the episodes.
"""
import json
import math
import pathlib
import sys
from collections import defaultdict

from run_artifacts import planned_artifacts

CONTROL_STEP_S = 0.1  # world2d::kControlDt_s


def path_length_m(points):
    return sum(math.dist(a[:2], b[:2]) for a, b in zip(points, points[1:]))


def population(name, params):
    """'random' for eval/CFG/seedI, 'scenario' for eval/CFG/seedI/scenarios,
    'held_out' for eval/CFG/seedI/held_out (random episodes in eval.scenes),
    else None."""
    parts = name.split("/")
    if params.get("ablation"):
        return None
    if len(parts) == 3:
        return "random"
    if len(parts) == 4 and parts[3] == "scenarios":
        return "scenario"
    if len(parts) == 4 and parts[3] == "held_out":
        return "held_out"
    return None


def rates(episodes):
    n = len(episodes)
    share = lambda outcome: sum(e["outcome"] == outcome for e in episodes) / n
    speeds = [path_length_m(e["robot"]) / (e["steps"] * CONTROL_STEP_S) for e in episodes if e["steps"] > 0]
    return {"episodes": n, "success": share("success"), "collision": share("collision"),
            "timeout": share("timeout"),
            "furniture": sum(e["collided_with"] == "furniture" for e in episodes) / n,
            "speed": sum(speeds) / len(speeds)}


def collect(run_dir):
    table = defaultdict(dict)  # (config, population) -> seed -> rates
    for artifact in planned_artifacts(run_dir, "eval"):
        meta_file = artifact / "meta.json"
        meta = json.loads(meta_file.read_text())
        pop = population(meta["name"], meta["params"])
        if pop is None:
            continue
        config, seed = meta["name"].split("/")[1:3]
        episodes = json.loads((meta_file.parent / "episodes.json").read_text())
        if pop in ("random", "held_out"):
            episodes = [e for e in episodes if e["human_mode"] in (1, 2, 3, 4)]
        table[(config, pop)][seed] = rates(episodes)
    return table


def main(argv):
    if not argv or argv[0].startswith("-"):
        sys.exit(__doc__)
    markdown = "--markdown" in argv[1:]
    table = collect(argv[0])
    keys = ("success", "collision", "timeout", "furniture", "speed")
    if markdown:
        print("| config | population | seeds | episodes per seed | " + " | ".join(
            f"{k} mean (range)" for k in keys) + " |")
        print("| --- | --- | --- | --- | " + " | ".join("---" for _ in keys) + " |")
    for (config, pop), seeds in sorted(table.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        rows = [seeds[s] for s in sorted(seeds)]
        cell = lambda k: (f"{sum(r[k] for r in rows) / len(rows):.2f} "
                          f"({min(r[k] for r in rows):.2f}-{max(r[k] for r in rows):.2f})")
        if markdown:
            print(f"| {config} | {pop} | {len(rows)} | {rows[0]['episodes']} | "
                  + " | ".join(cell(k) for k in keys) + " |")
        else:
            per_seed = "  ".join(f"{s}:{seeds[s]['success']:.2f}" for s in sorted(seeds))
            print(f"{config:12s} {pop:8s} " + "  ".join(f"{k} {cell(k)}" for k in keys) + f"  | success {per_seed}")


if __name__ == "__main__":
    main(sys.argv[1:])
