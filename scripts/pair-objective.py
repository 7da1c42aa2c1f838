#!/usr/bin/env python3
"""The objective of one `runner tune` evaluation per training seed and per
pair of seeds (issue 39: the objective's noise), from the analysis/seedI
artifacts the evaluation made, pooled as tune.cpp's seed_parts pools them
(random-mode rates over the controller's rows, episode-weighted; success on
the validation scenarios; the mean f(t*) and Fréchet distance per scenario).

    scripts/pair-objective.py RUN_DIR MANIFEST [EVALUATION]

The weights are MANIFEST's [tune.objective] table, which must be written out
(tune.toml does). With four seeds it prints seeds {0, 1} against {2, 3}:
the same point under two disjoint pairs of training seeds.
"""
import json
import pathlib
import sys
import tomllib


def seed_parts(artifact, controller):
    n = {"random": 0, "scenario": 0, "frechet": 0}
    sums = {"success": 0.0, "collision": 0.0, "timeout": 0.0, "scenario_success": 0.0,
            "f_t_star_m": 0.0, "frechet_m": 0.0}
    for r in json.loads((artifact / "rates.json").read_text()):
        if r["config"] != controller:
            continue
        if r["scenario"] is None:
            n["random"] += r["episodes"]
            for k in ("success", "collision", "timeout"):
                sums[k] += r["episodes"] * r[k]
        else:
            n["scenario"] += r["episodes"]
            sums["scenario_success"] += r["episodes"] * r["success"]
    for f in json.loads((artifact / "frechet.json").read_text()):
        if f["config"] == controller:
            n["frechet"] += 1
            sums["f_t_star_m"] += f["f_t_star_m"]
            sums["frechet_m"] += f["frechet_m"]
    count = {"scenario_success": n["scenario"], "f_t_star_m": n["frechet"], "frechet_m": n["frechet"]}
    return {k: s / count.get(k, n["random"]) for k, s in sums.items() if count.get(k, n["random"]) > 0}


def main(argv):
    if len(argv) < 2:
        sys.exit(__doc__)
    run, manifest = pathlib.Path(argv[0]), tomllib.loads(pathlib.Path(argv[1]).read_text())
    tune = manifest.get("tune", {})
    if "objective" not in tune or "controller" not in tune:
        sys.exit(f"{argv[1]}: write [tune.objective] and tune.controller out; this script does not know their defaults")
    weights, controller = tune["objective"], tune["controller"]
    evaluation = json.loads((run / "tune" / "trace.json").read_text())["evaluations"][int(argv[2]) if len(argv) > 2 else 0]
    keys = set(evaluation["job_keys"])
    parts = {}
    for meta_file in run.glob("artifacts/analysis/*/meta.json"):
        meta = json.loads(meta_file.read_text())
        if meta["key"] in keys and meta["name"].startswith("analysis/seed"):
            parts[int(meta["name"][len("analysis/seed"):])] = seed_parts(meta_file.parent, controller)
    objective = lambda seeds: sum(w * sum(parts[s][k] for s in seeds) / len(seeds) for k, w in weights.items())
    for s in sorted(parts):
        print(f"seed {s}: objective {objective([s]):.4f}  " + "  ".join(f"{k} {parts[s][k]:.4f}" for k in weights))
    print(f"all {len(parts)} seeds: objective {objective(sorted(parts)):.4f} (the trace: {evaluation['objective']:.4f})")
    if len(parts) == 4:
        a, b = objective([0, 1]), objective([2, 3])
        print(f"seeds {{0, 1}}: {a:.4f}  seeds {{2, 3}}: {b:.4f}  difference {a - b:+.4f}")


if __name__ == "__main__":
    main(sys.argv[1:])
