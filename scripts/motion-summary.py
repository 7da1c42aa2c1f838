#!/usr/bin/env python3
"""Issue 14's look at the actor's output: how fast the evaluated robot drives
and turns, from the paths in a run's eval artifacts (positions and headings
every 0.1 s step), in the last 5 steps before a wall or furniture collision
and over every step of the successful episodes, and how often its speed is
at the 0.5 m/s limit (the actor's tanh at its bound).

    scripts/motion-summary.py RUN_DIR [JOB_NAME_PART ...]

Only the random-mode evaluation jobs (eval/CONFIG/seedK) whose name contains
one of the given parts (default: all of them)."""
import json
import math
import pathlib
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from run_artifacts import planned_artifacts  # noqa: E402

STEP_S = 0.1
BEFORE_COLLISION = 5


def speeds_and_turn_rates(episode, last=None):
    robot, yaw = episode["robot"], episode["robot_yaw"]
    first = 1 if last is None else max(1, len(robot) - last)
    out = []
    for i in range(first, len(robot)):
        turn = (yaw[i] - yaw[i - 1] + math.pi) % (2 * math.pi) - math.pi
        out.append((math.dist(robot[i], robot[i - 1]) / STEP_S, abs(turn) / STEP_S))
    return out


def quantile(values, q):
    values = sorted(values)
    return values[min(len(values) - 1, int(q * len(values)))]


def summary(name, episodes):
    before = [x for e in episodes if e["outcome"] == "collision" and e["collided_with"] != "human"
              for x in speeds_and_turn_rates(e, BEFORE_COLLISION)]
    success = [x for e in episodes if e["outcome"] == "success" for x in speeds_and_turn_rates(e)]
    # From the third step on: the first ones still accelerate from rest.
    every = [v for e in episodes for v, _ in speeds_and_turn_rates(e)[2:]]
    if not before or not success or not every:
        return f"{name}: too few episodes"
    def part(label, xs):
        v, w = [x[0] for x in xs], [x[1] for x in xs]
        return (f"{label}: speed median {statistics.median(v):.2f} m/s, turn rate median "
                f"{statistics.median(w):.2f} p90 {quantile(w, 0.9):.2f} rad/s")
    at_limit = sum(v >= 0.49 for v in every) / len(every)
    near_limit = sum(v >= 0.45 for v in every) / len(every)
    return (f"{name}\n  {part(f'last {BEFORE_COLLISION} steps before a furniture/wall collision', before)}\n"
            f"  {part('every step of a successful episode', success)}\n"
            f"  steps at >= 0.49 m/s: {at_limit:.2f}, >= 0.45 m/s: {near_limit:.2f}")


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    run, parts = sys.argv[1], sys.argv[2:]
    for artifact in planned_artifacts(run, "eval"):
        name = json.loads((artifact / "meta.json").read_text())["name"]
        if not name.split("/")[-1].startswith("seed") or (parts and not any(p in name for p in parts)):
            continue
        print(summary(name, json.loads((artifact / "episodes.json").read_text())))


if __name__ == "__main__":
    main()
