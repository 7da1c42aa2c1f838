"""Success per configuration with its intervals, from a run's analysis job:
a PNG (matplotlib, Agg) and the table printed.

  PYTHONPATH=build/python /usr/bin/python3 examples/python/analyse_run.py RUN_DIR \
      [--out success.png] [--size 1400x900]

The mean and its bootstrap interval are the analysis job's (aggregates.json
through pernav.run_tables): across training seeds where the run has two or
more, else across episodes (its `unit` column says which). Each training
seed's own success share (its rates rows, weighted by episodes) is a dot.
Writes only the PNG."""

import argparse
import collections
import sys

try:
    import matplotlib
except ImportError:
    sys.exit("analyse_run.py: matplotlib is not importable: install Debian's python3-matplotlib "
             "(scripts/install-deps.sh)")
matplotlib.use("Agg")  # no display: the PNG only
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402

import pernav  # noqa: E402

POPULATIONS = ("random", "scenario")


def success_rows(tables):
    """{(config, population): aggregate row} of the success metric."""
    return {(r["config"], r["population"]): r for r in tables["aggregates"] if r["metric"] == "success"}


def per_seed(tables):
    """{(config, population): {seed: success share}} from the rates rows."""
    sums = collections.defaultdict(lambda: [0.0, 0])
    for r in tables["rates"]:
        key = (r["config"], "random" if r["scenario"] is None else "scenario", r["seed"])
        sums[key][0] += r["success"] * r["episodes"]
        sums[key][1] += r["episodes"]
    out = collections.defaultdict(dict)
    for (config, population, seed), (s, n) in sums.items():
        out[(config, population)][seed] = s / n
    return out


def print_table(rows, seeds):
    print(f"{'config':<32} {'population':<10} {'unit':<8} {'seeds':>5} {'episodes':>8} "
          f"{'success':>8} {'ci_low':>8} {'ci_high':>8}  per seed")
    for (config, population), r in sorted(rows.items()):
        lo, hi = r["mean"]["ci"]
        by_seed = " ".join(f"{seed}:{v:.4f}" for seed, v in sorted(seeds[(config, population)].items()))
        print(f"{config:<32} {population:<10} {r['unit']:<8} {r['seeds']:>5} {r['episodes']:>8} "
              f"{r['mean']['point']:>8.4f} {lo:>8.4f} {hi:>8.4f}  {by_seed}")


def plot(rows, seeds, out, width, height, dpi, title):
    configs = sorted({c for c, _ in rows})
    fig, axes = plt.subplots(1, len(POPULATIONS), figsize=(width / dpi, height / dpi), dpi=dpi, sharey=True)
    for ax, population in zip(axes, POPULATIONS):
        for y, config in enumerate(configs):
            r = rows.get((config, population))
            if r is None:
                ax.text(0.5, y, "not evaluated", ha="center", va="center", fontsize=8, color="0.6", style="italic")
                continue
            m = r["mean"]["point"]
            lo, hi = r["mean"]["ci"]
            ax.errorbar(m, y, xerr=[[m - lo], [hi - m]], fmt="o", color="C0", ecolor="C0", capsize=4, markersize=6,
                        zorder=3)
            s = list(seeds[(config, population)].values())
            ax.scatter(s, [y + 0.22] * len(s), s=14, color="C1", zorder=2)
            n = f"{r['seeds']} seeds" if r["unit"] == "seed" else f"{r['episodes']} episodes"
            ax.text(hi + 0.03, y, f"{m:.2f}  ({n})", va="center", fontsize=8, color="0.25")
        ax.set_title(f"{population} episodes", fontsize=11)
        ax.set_xlim(-0.05, 1.05)
        ax.set_xlabel("success share")
        ax.grid(axis="x", color="0.9")
        ax.set_yticks(range(len(configs)))
        ax.set_yticklabels(configs, fontsize=9)
    units = sorted({r["unit"] for r in rows.values()})
    axes[0].invert_yaxis()  # shared: the first configuration on top in both
    handles = [Line2D([], [], marker="o", color="C0", label="mean with its bootstrap interval"),
               Line2D([], [], marker="o", color="C1", linestyle="", markersize=4, label="one training seed")]
    fig.legend(handles=handles, loc="lower center", ncol=2, frameon=False, fontsize=9)
    fig.suptitle(f"{title}: success per configuration (interval across {' / '.join(u + 's' for u in units)})",
                 fontsize=12)
    fig.subplots_adjust(left=0.2, right=0.98, top=0.9, bottom=0.14, wspace=0.08)
    fig.savefig(out, dpi=dpi)  # no tight bbox: the PNG is exactly width x height
    plt.close(fig)


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run_dir")
    p.add_argument("--out", default="success.png")
    p.add_argument("--size", default="1400x900", help="the PNG's width x height in pixels")
    p.add_argument("--dpi", type=int, default=100)
    a = p.parse_args()
    width, height = (int(v) for v in a.size.lower().split("x"))

    tables = pernav.run_tables(a.run_dir)
    rows, seeds = success_rows(tables), per_seed(tables)
    if not rows:
        raise ValueError(f"analyse_run: {a.run_dir}'s analysis has no success aggregates")
    print_table(rows, seeds)
    plot(rows, seeds, a.out, width, height, a.dpi, a.run_dir.rstrip("/").split("/")[-1])
    print(f"analyse_run: wrote {a.out} ({width} x {height} px)")


if __name__ == "__main__":
    main()
