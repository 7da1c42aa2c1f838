#!/usr/bin/env python3
"""Does a shorter training rank controllers the way the full one does?
Issue 39 asks this before a search is made cheaper by training less. From a
run's report tables: per configuration, the validation success after S steps
(random human modes, mean over the training seeds; the validation nearest S)
against the final evaluation's success (random modes, mean over the seeds),
and Spearman's rank correlation over the configurations for each S.

    scripts/rank-short-vs-full.py RUN_DIR [--steps 30000,60000,...] [--split random|scenario]

The configurations differ in their state spaces, not in hyperparameters, so
this is a proxy for the search's candidates; with few configurations one
swapped pair moves the correlation a lot (the table shows each ranking).
"""
import argparse
import csv
import pathlib
from collections import defaultdict


def ranks(values):
    """Average ranks (1 = smallest), ties sharing the mean of their places."""
    order = sorted(range(len(values)), key=lambda i: values[i])
    r = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            r[order[k]] = (i + j) / 2 + 1
        i = j + 1
    return r


def spearman(a, b):
    ra, rb = ranks(a), ranks(b)
    ma, mb = sum(ra) / len(ra), sum(rb) / len(rb)
    cov = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    va = sum((x - ma) ** 2 for x in ra)
    vb = sum((y - mb) ** 2 for y in rb)
    return cov / (va * vb) ** 0.5 if va and vb else float("nan")


def final_success(tables, split):
    out = {}
    with open(tables / "aggregates.csv") as f:
        for row in csv.DictReader(f):
            if row["metric"] == "success" and row["population"] == split:
                out[row["config"]] = float(row["mean"])
    return out


def validation_at(tables, split, step):
    """Mean over seeds of each seed's validation nearest `step`."""
    per_seed = defaultdict(dict)
    with open(tables / "learning_curves.csv") as f:
        for row in csv.DictReader(f):
            if row["split"] == split:
                per_seed[(row["config"], row["seed"])][int(row["step"])] = float(row["success"])
    means = defaultdict(list)
    for (config, _), curve in per_seed.items():
        nearest = min(curve, key=lambda s: abs(s - step))
        means[config].append(curve[nearest])
    return {c: sum(v) / len(v) for c, v in means.items()}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("run")
    ap.add_argument("--steps", default="30000,60000,90000,120000,150000")
    ap.add_argument("--split", default="random", choices=["random", "scenario"])
    args = ap.parse_args()
    tables = pathlib.Path(args.run) / "report" / "tables"
    final = final_success(tables, args.split)
    print(f"final evaluation ({args.split}):", ", ".join(f"{c} {v:.3f}" for c, v in sorted(final.items(), key=lambda kv: -kv[1])))
    print(f"| validation at | Spearman vs final | ranking (best first) |")
    print(f"| --- | --- | --- |")
    for step in (int(s) for s in args.steps.split(",")):
        short = validation_at(tables, args.split, step)
        configs = sorted(set(short) & set(final))
        rho = spearman([short[c] for c in configs], [final[c] for c in configs])
        ranking = ", ".join(f"{c} {short[c]:.2f}" for c in sorted(configs, key=lambda c: -short[c]))
        print(f"| {step} | {rho:+.2f} | {ranking} |")


if __name__ == "__main__":
    main()
