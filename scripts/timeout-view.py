#!/usr/bin/env python3
"""Issue 14's look at the timeouts: in the random-mode evaluation episodes that
ran out of time, whether the robot had stalled (ended less than STALL_M from
where it was LAST_STEPS steps before), and if so whether it stood still (drove
and turned less than PARKED_M and PARKED_RAD in those steps: a deterministic
policy whose state no longer changes repeats its action) or turned in place
(more than one full turn), how many of the others turned more than a full
turn while they moved (circling), how far the goal was, how near the nearest
furniture was and where it lay, and whether furniture blocked the straight
line to the goal.

    scripts/timeout-view.py RUN_DIR [JOB_NAME_PART ...] [--scenes DIR]

Only the random-mode evaluation jobs (eval/CONFIG/seedK) whose name contains
one of the given parts (default: all of them). Walls are not counted as
furniture (a room's outline has doorways)."""
import json
import math
import pathlib
import statistics
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from run_artifacts import planned_artifacts  # noqa: E402
from scene_geometry import bearing_deg, furniture_polygon, load_scene, nearest_point, segment_blocked  # noqa: E402

LAST_STEPS = 50
STALL_M = 0.3
PARKED_M, PARKED_RAD = 0.05, 0.5
AHEAD_DEG = 45


def total_turn_rad(yaw):
    return sum(abs((b - a + math.pi) % (2 * math.pi) - math.pi) for a, b in zip(yaw, yaw[1:]))


def path_m(robot):
    return sum(math.dist(a, b) for a, b in zip(robot, robot[1:]))


def timeout_facts(e, polygons):
    robot, yaw = e["robot"], e["robot_yaw"]
    end, goal = robot[-1], e["goal"]
    first = max(0, len(robot) - 1 - LAST_STEPS)
    stalled = math.dist(robot[first], end) < STALL_M
    turn_rad = total_turn_rad(yaw[first:])
    clearance, point = min(nearest_point(end, p) for p in polygons)
    return {
        "stalled": stalled,
        "parked": stalled and path_m(robot[first:]) < PARKED_M and turn_rad < PARKED_RAD,
        "spinning": stalled and turn_rad > 2 * math.pi,
        "circling": not stalled and turn_rad > 2 * math.pi,
        "goal_m": math.dist(end, goal),
        "clearance_m": clearance,
        "nearest_ahead": abs(bearing_deg(end, yaw[-1], point)) <= AHEAD_DEG,
        "blocked": any(segment_blocked(end, goal, p) for p in polygons),
    }


def summary(name, episodes, scenes_dir):
    polygons = {}
    facts = []
    for e in episodes:
        if e["outcome"] != "timeout":
            continue
        if e["scene"] not in polygons:
            polygons[e["scene"]] = [furniture_polygon(b) for b in load_scene(scenes_dir, e["scene"])["furniture"]]
        facts.append(timeout_facts(e, polygons[e["scene"]]))
    if not facts:
        return f"{name}: 0 timeouts of {len(episodes)} episodes"
    stalled = [f for f in facts if f["stalled"]]
    def share(key, of):
        return f"{sum(f[key] for f in of) / len(of):.2f}" if of else "-"
    def median(key, of):
        return f"{statistics.median(f[key] for f in of):.2f}" if of else "-"
    return (f"{name}: {len(facts)} timeouts of {len(episodes)} episodes, {len(stalled)} stalled "
            f"(ended < {STALL_M} m from where it was {LAST_STEPS} steps before), "
            f"of them {sum(f['parked'] for f in facts)} standing still (< {PARKED_M} m, < {PARKED_RAD} rad), "
            f"{sum(f['spinning'] for f in facts)} turning in place (> 2 pi rad); "
            f"{sum(f['circling'] for f in facts)} of the others turned > 2 pi rad in those steps\n"
            f"  at the end, all timeouts / stalled: goal median {median('goal_m', facts)} / {median('goal_m', stalled)} m, "
            f"nearest furniture median {median('clearance_m', facts)} / {median('clearance_m', stalled)} m, "
            f"within +-{AHEAD_DEG} deg ahead {share('nearest_ahead', facts)} / {share('nearest_ahead', stalled)}, "
            f"straight line to the goal blocked by furniture {share('blocked', facts)} / {share('blocked', stalled)}")


def main():
    args = sys.argv[1:]
    scenes_dir = "experiments/scenes"
    if "--scenes" in args:
        i = args.index("--scenes")
        if i + 1 == len(args):
            sys.exit("timeout-view.py: --scenes needs a folder")
        scenes_dir = args[i + 1]
        del args[i:i + 2]
    if not args:
        sys.exit(__doc__)
    run, parts = args[0], args[1:]
    for artifact in planned_artifacts(run, "eval"):
        name = json.loads((artifact / "meta.json").read_text())["name"]
        if not name.split("/")[-1].startswith("seed") or (parts and not any(p in name for p in parts)):
            continue
        print(summary(name, json.loads((artifact / "episodes.json").read_text()), scenes_dir))


if __name__ == "__main__":
    main()
