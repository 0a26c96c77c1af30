"""The face and ears of the detailed prototype reshaped by hand for export resolution.

Run::

    python docs/fitting/face_edits.py IN.json OUT.json

The ears move 3 cm forward to where the base mesh has them (their centre over the jaw's
hinge, not behind it), become thinner and smaller (about 5 by 2.6 cm visible) and lie
closer to the skull: their back edge turns out by 12 degrees, their top by 6. The eyes
lose the two thin negative balls (eye socket, upper lid) that were thinner than a 5 mm
voxel and came out as speckles; one wider, shallower carve in front of each eyeball (the
eye opening) leaves an almond-shaped dip whose lower rim shades. Running it twice changes
nothing more.
"""

from __future__ import annotations

import sys

from write_prototype import edit_file

EAR = {"center": [0.080, 1.616, 0.034], "radii": [0.005, 0.026, 0.013],
       "rotation_deg": [8.0, -12.0, -6.0], "strength": 0.65}
EYE_OPENING = {"name": "eye_opening", "segment": "head", "mirror": True,
               "center": [0.033, 1.627, 0.152], "radii": [0.014, 0.006, 0.007],
               "strength": -0.5}
DROPPED = ("eye_socket", "upper_lid")


def edit(doc: dict) -> dict:
    balls = {m["name"]: m for m in doc["metaballs"]}
    balls["ear"].update(EAR)
    doc["metaballs"] = [m for m in doc["metaballs"] if m["name"] not in DROPPED]
    names = [m["name"] for m in doc["metaballs"]]
    if EYE_OPENING["name"] not in names:
        doc["metaballs"].insert(names.index("eyeball") + 1, dict(EYE_OPENING))
    return doc


if __name__ == "__main__":
    sys.exit(edit_file(sys.argv, edit, "face_edits.py"))
