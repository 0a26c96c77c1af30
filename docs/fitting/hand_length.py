"""Give the detailed prototype's hands back the base mesh's own length.

Run::

    python docs/fitting/hand_length.py IN.json OUT.json

``base_mesh.py`` lengthens each arm by 1.09 for an arm span of about the stature, and
until this step the hand, turned with the arm, was lengthened with it: the fitted hands came
out 9 % longer than the mesh's for the same width, long and thin beside it. This maps every
ball of the hand segment through the inverse stretch along the arm (x) about the wrist
joint: centres move towards the wrist, and each ellipsoid becomes the exact ellipsoid of
the mapped shape (new radii and rotation), so fingers keep their tilt and taper. Writes the
shipped layout (one metaball a line). Run it once: it shortens again each time.
"""

from __future__ import annotations

import sys

import numpy as np

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from fit_region import euler  # noqa: E402
from write_prototype import edit_file  # noqa: E402

STRETCH = 1.09  # base_mesh.py's span_scale


def euler_deg(rot: np.ndarray) -> list[float]:
    """``rotation_deg`` (x, y, z) of a rotation matrix ``Rz Ry Rx``."""
    ry = np.arcsin(-np.clip(rot[2, 0], -1.0, 1.0))
    rx = np.arctan2(rot[2, 1], rot[2, 2])
    rz = np.arctan2(rot[1, 0], rot[0, 0])
    return [round(float(np.degrees(a)), 1) for a in (rx, ry, rz)]


def shorten(ball: dict, wrist: np.ndarray, factor: float) -> dict:
    """``ball`` mapped by x -> wrist_x + factor * (x - wrist_x)."""
    s = np.diag([factor, 1.0, 1.0])
    rot = euler(ball.get("rotation_deg", [0.0, 0.0, 0.0]))
    shape = s @ rot @ np.diag(ball["radii"])  # maps the unit sphere onto the new ellipsoid
    values, vectors = np.linalg.eigh(shape @ shape.T)
    # keep each radius with the axis it was nearest (the JSON's radii keep their meaning)
    order = [int(np.argmax(np.abs(vectors.T @ rot[:, k]))) for k in range(3)]
    if sorted(order) != [0, 1, 2]:
        raise ValueError(f"{ball['name']}: axes of the shortened ball are ambiguous")
    new_rot = vectors[:, order] * np.sign(np.sum(vectors[:, order] * rot, axis=0))
    if np.linalg.det(new_rot) < 0:
        raise ValueError(f"{ball['name']}: shortened rotation is a reflection")
    out = dict(ball)
    centre = wrist + s @ (np.asarray(ball["center"], float) - wrist)
    out["center"] = [round(float(v), 4) for v in centre]
    out["radii"] = [round(float(v), 4) for v in np.sqrt(values[order])]
    if "rotation_deg" in ball or not np.allclose(new_rot, np.eye(3), atol=1e-6):
        out["rotation_deg"] = euler_deg(new_rot)
    return out


def edit(doc: dict, factor: float = 1.0 / STRETCH) -> dict:
    hand = next(s for s in doc["segments"] if s["name"] == "hand")
    wrist = np.asarray(hand["joint_position"], float)
    doc["metaballs"] = [shorten(m, wrist, factor) if m["segment"] == "hand" else m
                        for m in doc["metaballs"]]
    return doc


def main(argv):
    return edit_file(argv, edit, "hand_length.py")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
