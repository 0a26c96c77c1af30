"""Fingers a little fuller and less splayed than the fitted ones.

Run::

    python docs/fitting/finger_edits.py IN.json OUT.json [--thicker 1.07] [--splay 0.85] \
        [--curl 0] [--little-in 0] [--toward INDEX,RING,LITTLE]

The base mesh's fingers, seen at export resolution beside the mesh itself, read thin and
splayed (the blind judge: "thin splayed spidery hands"), partly because a surface of 5 mm
voxels rounds a finger's corners off. This thickens every finger ball (but the thumb's)
across its length by ``--thicker`` and turns the index, ring and little fingers about the
vertical through their knuckle towards the middle finger's direction, leaving ``--splay``
of the angle between them; the middle finger stays. ``--curl`` (degrees) bends each of
the four fingers towards the palm at its middle joint by that angle and at its last joint
by half of it, as a relaxed hand is. ``--little-in`` (mm) moves the little finger's
three balls that far across the palm towards the ring finger (+Z on the left hand, whose
little finger lies at -Z), for a hand whose fingers lie together; ``--toward`` (mm, three
numbers) moves the index, ring and little fingers' balls that far across the palm towards
the middle finger. Writes the shipped layout (one metaball a line). Run it once: it edits
again each time.
"""

from __future__ import annotations

import argparse
import json
import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from fit_region import euler  # noqa: E402
from hand_length import euler_deg  # noqa: E402
from write_prototype import layout  # noqa: E402

FINGERS = ("index", "middle", "ring", "little")
PHALANGES = ("proximal", "middle", "distal")


def direction(balls: dict, finger: str) -> float:
    """The finger's heading in the palm's plane (radians about +Y, from +X)."""
    a = np.asarray(balls[f"{finger}_proximal"]["center"])
    b = np.asarray(balls[f"{finger}_distal"]["center"])
    return float(np.arctan2(-(b - a)[2], (b - a)[0]))


def _axis_rotation(axis, angle):
    """Rotation matrix of ``angle`` (radians) about the unit vector ``axis``."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def bent(ball: dict, pivot: np.ndarray, rot: np.ndarray) -> dict:
    """``ball`` turned by the rotation matrix ``rot`` about ``pivot``."""
    out = dict(ball)
    out["center"] = [round(float(v), 4)
                     for v in pivot + rot @ (np.asarray(ball["center"]) - pivot)]
    out["rotation_deg"] = euler_deg(rot @ euler(ball.get("rotation_deg", [0.0, 0.0, 0.0])))
    return out


def curled(balls: dict, finger: str, angle: float) -> dict:
    """The finger's middle and distal balls bent towards the palm (-Y) by ``angle``
    (radians) at the middle joint, the distal ball by half as much again at the last."""
    out = {}
    for joint, parts, a in ((("proximal", "middle"), ("middle", "distal"), angle),
                            (("middle", "distal"), ("distal",), angle / 2)):
        near = {**balls, **out}[f"{finger}_{joint[0]}"]
        far = {**balls, **out}[f"{finger}_{joint[1]}"]
        c0, c1 = np.asarray(near["center"]), np.asarray(far["center"])
        heading = (c1 - c0) / np.linalg.norm(c1 - c0)
        axis = np.cross(heading, [0.0, 1.0, 0.0])
        axis /= np.linalg.norm(axis)
        rot_near = euler(near.get("rotation_deg", [0.0, 0.0, 0.0]))
        pivot = c0 + rot_near[:, 0] * near["radii"][0] * np.sign(rot_near[:, 0] @ heading)
        rot = _axis_rotation(axis, -a)  # a positive angle about heading x Y lifts the tip
        for part in parts:
            out[f"{finger}_{part}"] = bent({**balls, **out}[f"{finger}_{part}"], pivot, rot)
    return out


def turned(ball: dict, pivot: np.ndarray, angle: float) -> dict:
    """``ball`` turned by ``angle`` (radians) about the vertical through ``pivot``."""
    c, s = np.cos(angle), np.sin(angle)
    rot_y = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
    out = dict(ball)
    out["center"] = [round(float(v), 4)
                     for v in pivot + rot_y @ (np.asarray(ball["center"]) - pivot)]
    out["rotation_deg"] = euler_deg(rot_y @ euler(ball.get("rotation_deg", [0.0, 0.0, 0.0])))
    return out


def edit(doc: dict, thicker: float = 1.07, splay: float = 0.85, curl: float = 0.0,
         little_in: float = 0.0, toward: tuple = (0.0, 0.0, 0.0)) -> dict:
    balls = {m["name"]: m for m in doc["metaballs"]}
    heading = {f: direction(balls, f) for f in FINGERS}
    new = {}
    for finger in FINGERS:
        proximal = balls[f"{finger}_proximal"]
        rot = euler(proximal.get("rotation_deg", [0.0, 0.0, 0.0]))
        # the knuckle: the proximal ball's end towards the wrist
        pivot = np.asarray(proximal["center"]) - rot[:, 0] * proximal["radii"][0]
        angle = (1.0 - splay) * (heading["middle"] - heading[finger])
        for part in PHALANGES:
            ball = turned(balls[f"{finger}_{part}"], pivot, angle)
            r = ball["radii"]
            ball["radii"] = [r[0], round(r[1] * thicker, 4), round(r[2] * thicker, 4)]
            new[ball["name"]] = ball
    if curl:
        for finger in FINGERS:
            new.update(curled({**balls, **new}, finger, np.radians(curl)))
    if little_in:
        for part in PHALANGES:
            ball = dict(new[f"little_{part}"])
            x, y, z = ball["center"]
            ball["center"] = [x, y, round(z + little_in / 1000.0, 4)]
            new[ball["name"]] = ball
    # the index finger lies at +Z of the middle one on the left hand, ring and little at -Z
    for finger, mm, side in zip(("index", "ring", "little"), toward, (-1.0, 1.0, 1.0),
                                strict=True):
        for part in PHALANGES if mm else ():
            ball = dict(new[f"{finger}_{part}"])
            x, y, z = ball["center"]
            ball["center"] = [x, y, round(z + side * mm / 1000.0, 4)]
            new[ball["name"]] = ball
    doc["metaballs"] = [new.get(m["name"], m) for m in doc["metaballs"]]
    return doc


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("source")
    ap.add_argument("out")
    ap.add_argument("--thicker", type=float, default=1.07)
    ap.add_argument("--splay", type=float, default=0.85)
    ap.add_argument("--curl", type=float, default=0.0, help="degrees at the middle joint")
    ap.add_argument("--little-in", type=float, default=0.0,
                    help="mm the little finger moves towards the ring finger")
    ap.add_argument("--toward", default="0,0,0",
                    help="mm the index, ring and little fingers move towards the middle one")
    args = ap.parse_args(argv)
    toward = tuple(float(t) for t in args.toward.split(","))
    if len(toward) != 3:
        ap.error(f"--toward takes three numbers (index,ring,little mm), got {args.toward!r}")
    with open(args.source, encoding="utf-8") as f:
        doc = edit(json.load(f), args.thicker, args.splay, args.curl, args.little_in, toward)
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(layout(doc))
    return 0


if __name__ == "__main__":
    sys.exit(main())
