#!/usr/bin/env python3
"""The objective of one `runner tune` evaluation per training seed and per
pair of seeds (issue 39: the objective's noise), from the seed objectives
its trace.json records. The objective is a weighted sum of per-seed means,
so a set of seeds' objective is the mean of their seed objectives.

    scripts/pair-objective.py RUN_DIR [EVALUATION]

With four seeds it prints seeds {0, 1} against {2, 3}: the same point under
two disjoint pairs of training seeds. A trace written before seed objectives
were recorded gains them when `runner tune` runs again in RUN_DIR while the
seeds' analysis artifacts are still there.
"""
import json
import pathlib
import sys


def main(argv):
    if not argv:
        sys.exit(__doc__)
    trace_file = pathlib.Path(argv[0]) / "tune" / "trace.json"
    evaluations = json.loads(trace_file.read_text())["evaluations"]
    index = int(argv[1]) if len(argv) > 1 else 0
    evaluation = evaluations[index]
    seeds = evaluation.get("seed_objectives", [])
    if not seeds:
        sys.exit(f"{trace_file}: evaluation {index} has no seed_objectives; run runner tune again in this folder")
    mean = lambda chosen: sum(seeds[s] for s in chosen) / len(chosen)
    for s, objective in enumerate(seeds):
        print(f"seed {s}: objective {objective:.4f}")
    print(f"all {len(seeds)} seeds: objective {mean(range(len(seeds))):.4f} (the trace: {evaluation['objective']:.4f})")
    if len(seeds) == 4:
        a, b = mean([0, 1]), mean([2, 3])
        print(f"seeds {{0, 1}}: {a:.4f}  seeds {{2, 3}}: {b:.4f}  difference {a - b:+.4f}")


if __name__ == "__main__":
    main(sys.argv[1:])
