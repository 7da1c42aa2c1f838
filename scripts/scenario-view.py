#!/usr/bin/env python3
"""Where a run's demonstration-scenario episodes fail: per configuration and
scenario, the final evaluation's success over its episodes and for every
training seed, the failures by kind (a collision by what it hit, a timeout),
and the robot's mean speed over the episode's first 1.5 s
(flat_hall_crossing's demonstrations wait that long before they drive).

    scripts/scenario-view.py RUN_DIR [--config NAME]

Only the scenario evaluations without ablation (eval/CFG/seedI/scenarios).
"""
import json
import math
import sys
from collections import Counter, defaultdict

from run_artifacts import planned_artifacts

CONTROL_STEP_S = 0.1  # world2d::kControlDt_s
OPENING_STEPS = 15    # 1.5 s


def opening_speed_mps(points):
    k = min(OPENING_STEPS, len(points) - 1)
    if k <= 0:
        return 0.0
    return sum(math.dist(points[i][:2], points[i + 1][:2]) for i in range(k)) / (k * CONTROL_STEP_S)


def collect(run_dir, only_config):
    episodes = defaultdict(lambda: defaultdict(list))  # (config, scenario) -> seed -> episodes
    for artifact in planned_artifacts(run_dir, "eval"):
        meta = json.loads((artifact / "meta.json").read_text())
        parts = meta["name"].split("/")
        if len(parts) != 4 or parts[3] != "scenarios" or meta["params"].get("ablation"):
            continue
        config, seed = parts[1], parts[2]
        if only_config and config != only_config:
            continue
        for e in json.loads((artifact / "episodes.json").read_text()):
            episodes[(config, e["scenario"])][seed].append(e)
    return episodes


def failure_kind(e):
    return e["collided_with"] if e["outcome"] == "collision" else e["outcome"]


def main(argv):
    if not argv or argv[0].startswith("-"):
        sys.exit(__doc__)
    only_config = argv[argv.index("--config") + 1] if "--config" in argv else None
    for (config, scenario), seeds in sorted(collect(argv[0], only_config).items()):
        every = [e for s in seeds.values() for e in s]
        success = "  ".join(f"{s}:{sum(e['outcome'] == 'success' for e in seeds[s]) / len(seeds[s]):.2f}"
                            for s in sorted(seeds))
        failures = Counter(failure_kind(e) for e in every if e["outcome"] != "success")
        speed = sum(opening_speed_mps(e["robot"]) for e in every) / len(every)
        pooled = sum(e["outcome"] == "success" for e in every) / len(every)
        print(f"{config:12s} {scenario:24s} success {pooled:.2f} ({success})  first 1.5 s {speed:.2f} m/s  "
              f"failures of {len(every)}: " + (", ".join(f"{k} {n}" for k, n in failures.most_common()) or "none"))


if __name__ == "__main__":
    main(sys.argv[1:])
