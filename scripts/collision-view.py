#!/usr/bin/env python3
"""Issue 14's collision diagnosis: for every furniture collision of an eval
artifact, the point of the furniture nearest the robot's last position (where
it hit), and whether that point lay inside the camera's horizontal field of
view k steps before the collision.

    scripts/collision-view.py EVAL_ARTIFACT_DIR [SCENES_DIR]   (default experiments/scenes)
"""
import collections
import json
import pathlib
import sys

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from scene_geometry import bearing_deg, furniture_polygon, load_scene, nearest_point  # noqa: E402

STEPS_BEFORE = (1, 3, 5, 10, 20)


def main(artifact, scenes_dir="experiments/scenes"):
    artifact = pathlib.Path(artifact)
    meta = json.loads((artifact / "meta.json").read_text())
    half_fov = meta["params"]["camera_hfov_deg"] / 2
    scenes = {}
    seen = collections.Counter()
    contact_bearings, heights = [], collections.Counter()
    for e in json.loads((artifact / "episodes.json").read_text()):
        if e["collided_with"] != "furniture":
            continue
        if e["scene"] not in scenes:
            scenes[e["scene"]] = load_scene(scenes_dir, e["scene"])
        last = e["robot"][-1]
        _, contact, block = min((nearest_point(last, furniture_polygon(b)) + (b,) for b in scenes[e["scene"]]["furniture"]),
                                key=lambda x: x[0])
        heights[block["height_m"]] += 1
        contact_bearings.append(abs(bearing_deg(last, e["robot_yaw"][-1], contact)))
        for k in STEPS_BEFORE:
            i = len(e["robot"]) - 1 - k
            if i >= 0 and abs(bearing_deg(e["robot"][i], e["robot_yaw"][i], contact)) <= half_fov:
                seen[k] += 1
    n = len(contact_bearings)
    print(f"{meta['name']}: {n} furniture collisions, horizontal FOV {2 * half_fov:.0f} deg")
    if n == 0:
        return
    for k in STEPS_BEFORE:
        print(f"  contact point in view {k:2d} steps before: {seen[k] / n:.2f}")
    contact_bearings.sort()
    quartiles = [round(contact_bearings[int(q * (n - 1))]) for q in (0.25, 0.5, 0.75)]
    outside = sum(b > half_fov for b in contact_bearings) / n
    print(f"  bearing of the contact point from the heading at the collision: quartiles {quartiles} deg, outside the FOV {outside:.2f}")
    print("  heights of the furniture hit (m: collisions):", ", ".join(f"{h}: {c}" for h, c in sorted(heights.items())))


if __name__ == "__main__":
    main(*sys.argv[1:])
