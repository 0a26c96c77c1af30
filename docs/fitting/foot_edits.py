"""The feet of the detailed prototype, rebuilt by hand after the legs were fitted.

Run::

    python docs/fitting/foot_edits.py IN.json OUT.json

Replaces every ball of the foot segment with the set below, placed on sections of the base
mesh's foot (heel, ankle, a raised inner arch, the outer edge on the ground, an instep that
rises into the ankle, the ball of the foot, and five toes graded down from the big toe, each
toe curled a little). The big toe is one blend group; the second and fourth toes are a
second (``toes_a``) and the third and fifth a third (``toes_b``): no toe shares a group with
its neighbour, each group is paired with the foot alone, so the clefts between the toes stay
open and no two toes join into a loop. Writes the shipped layout (one metaball a line).
Running it twice changes nothing more.
"""

from __future__ import annotations

import sys

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from write_prototype import edit_file  # noqa: E402

TOE_GROUPS = ("big_toe", "toes_a", "toes_b")

#: name, group (None: the segment), centre, visible radii (x width, y height, z length),
#: rotation (degrees about x, y, z: x tilts the front end down), strength (None: 1).
FOOT = (
    ("heel", None, (0.233, 0.040, -0.022), (0.028, 0.040, 0.030), None, None),
    ("ankle", None, (0.2372, 0.068, 0.01), (0.032, 0.036, 0.035), None, None),
    ("arch", None, (0.2243, 0.038, 0.054), (0.0241, 0.029, 0.052), None, None),
    ("lateral_foot", None, (0.2577, 0.027, 0.058), (0.0228, 0.025, 0.072), None, None),
    ("instep", None, (0.224, 0.050, 0.084), (0.034, 0.018, 0.06), (22.0, 0.0, 0.0), None),
    ("ball_of_foot", None, (0.228, 0.0195, 0.135), (0.041, 0.0205, 0.032), None, None),
    # the big toe reaches back over the ball of the foot and its tip is flatter, so its top
    # slopes down from the ball as the mesh's does (no bump at its root)
    ("big_toe", "big_toe", (0.201, 0.018, 0.157), (0.0125, 0.0145, 0.026), None, None),
    ("big_toe_tip", "big_toe", (0.203, 0.0125, 0.189), (0.012, 0.0105, 0.014), None, None),
    ("second_toe", "toes_a", (0.226, 0.017, 0.178), (0.0075, 0.011, 0.024), (10.0, 0.0, 0.0),
     None),
    ("third_toe", "toes_b", (0.243, 0.016, 0.170), (0.007, 0.010, 0.021), (12.0, 0.0, 0.0), None),
    ("fourth_toe", "toes_a", (0.258, 0.0145, 0.160), (0.0065, 0.0095, 0.018), (12.0, 0.0, 0.0),
     None),
    # the little toe reaches well back into the ball of the foot: shorter, it met the foot
    # in two places at some grid phases (a handle under it at export)
    ("little_toe", "toes_b", (0.273, 0.013, 0.147), (0.006, 0.009, 0.019), (12.0, -8.0, 0.0),
     None),
)


def ball(name, group, centre, radii, rotation, strength):
    out = {"name": name, "segment": "foot"}
    if group:
        out["group"] = group
    out["center"] = list(centre)
    out["radii"] = list(radii)
    if rotation:
        out["rotation_deg"] = list(rotation)
    if strength is not None:
        out["strength"] = strength
    return out


def edit(doc: dict) -> dict:
    balls = doc["metaballs"]
    first = next(i for i, m in enumerate(balls) if m["segment"] == "foot")
    rest = [m for m in balls if m["segment"] != "foot"]
    doc["metaballs"] = rest[:first] + [ball(*spec) for spec in FOOT] + rest[first:]
    old = {"big_toe", "toes", "little_toes"} | set(TOE_GROUPS)
    doc["blend"] = [p for p in doc["blend"] if not (p[0] == "foot" and p[1] in old)]
    doc["blend"] += [["foot", g] for g in TOE_GROUPS]
    return doc


def main(argv):
    return edit_file(argv, edit, "foot_edits.py")


if __name__ == "__main__":
    sys.exit(main(sys.argv))
