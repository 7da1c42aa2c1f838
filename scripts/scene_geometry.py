"""Scene geometry shared by issue 14's diagnosis scripts: furniture outlines
from a scene file, the nearest point of a polygon, and bearings in the robot's
frame."""
import math
import pathlib
import tomllib


def load_scene(scenes_dir, name):
    return tomllib.loads(pathlib.Path(scenes_dir, name + ".toml").read_text())


def furniture_polygon(block):
    if "polygon" in block:
        return [tuple(p) for p in block["polygon"]]
    box = block["box"]
    (cx, cy), (w, h) = box["center"], box["size"]
    yaw = math.radians(box.get("yaw_deg", 0.0))
    c, s = math.cos(yaw), math.sin(yaw)
    return [(cx + c * x - s * y, cy + s * x + c * y) for x, y in ((-w / 2, -h / 2), (w / 2, -h / 2), (w / 2, h / 2), (-w / 2, h / 2))]


def nearest_point(p, polygon):
    """(distance, point) of the polygon's outline nearest p."""
    best = (math.inf, None)
    for a, b in zip(polygon, polygon[1:] + polygon[:1]):
        dx, dy = b[0] - a[0], b[1] - a[1]
        t = max(0.0, min(1.0, ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / (dx * dx + dy * dy)))
        q = (a[0] + t * dx, a[1] + t * dy)
        best = min(best, (math.dist(p, q), q))
    return best


def bearing_deg(frm, yaw, to):
    """Bearing of `to` seen from `frm` with heading `yaw`, in (-180, 180]."""
    a = math.atan2(to[1] - frm[1], to[0] - frm[0]) - yaw
    return math.degrees((a + math.pi) % (2 * math.pi) - math.pi)


def segments_cross(p, q, a, b):
    def side(u, v, w):
        return (v[0] - u[0]) * (w[1] - u[1]) - (v[1] - u[1]) * (w[0] - u[0])
    return side(p, q, a) * side(p, q, b) < 0 and side(a, b, p) * side(a, b, q) < 0


def segment_blocked(p, q, polygon):
    """Whether the straight segment p-q crosses the polygon's outline."""
    return any(segments_cross(p, q, a, b) for a, b in zip(polygon, polygon[1:] + polygon[:1]))
