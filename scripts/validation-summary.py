#!/usr/bin/env python3
"""Issue 14's diagnosis table: the validation records (validation.csv) of
every train artifact of one or more run folders, per controller, at the last
validation (the step budget) and as the curve of the random-mode success.

    scripts/validation-summary.py RUN_DIR [RUN_DIR...]
"""
import csv
import json
import pathlib
import sys
from collections import defaultdict

from run_artifacts import planned_artifacts


def trainings(run_dir):
    for artifact in planned_artifacts(run_dir, "train"):
        meta_file = artifact / "meta.json"
        meta = json.loads(meta_file.read_text())
        curve = meta_file.parent / "validation.csv"
        if curve.exists():
            yield meta, list(csv.DictReader(curve.open()))


def main(run_dirs):
    groups = defaultdict(list)
    for run_dir in run_dirs:
        for meta, rows in trainings(run_dir):
            name = meta["name"]  # train/CONTROLLER/seedI
            groups[(run_dir, name.split("/")[1])].append((name.split("/")[2], rows))
    for (run_dir, controller), seeds in sorted(groups.items()):
        print(f"{run_dir} {controller}:")
        for split in ("random", "scenario"):
            finals = []
            for seed, rows in seeds:
                mine = [r for r in rows if r["split"] == split]
                if not mine:
                    continue
                last = mine[-1]
                finals.append(last)
                curve = " ".join(f"{int(r['step']) // 1000}k:{float(r['success']):.2f}" for r in mine)
                print(f"  {seed} {split:8s} n={last['episodes']:>3s} success {float(last['success']):.2f} "
                      f"collision {float(last['collision']):.2f} timeout {float(last['timeout']):.2f} "
                      f"speed {float(last['mean_speed_mps']):.2f} m/s | {curve}")
            if len(finals) > 1:
                mean = lambda k: sum(float(r[k]) for r in finals) / len(finals)
                print(f"  mean  {split:8s}       success {mean('success'):.2f} collision {mean('collision'):.2f} "
                      f"timeout {mean('timeout'):.2f} speed {mean('mean_speed_mps'):.2f} m/s")


if __name__ == "__main__":
    main(sys.argv[1:])
