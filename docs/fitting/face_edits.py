"""The face and ears of the detailed prototype reshaped by hand for export resolution.

Run::

    python docs/fitting/face_edits.py IN.json OUT.json

The ears sit where the base mesh has them: horizontal and sagittal sections through them overlap
the base mesh's ear (placed 1.7 cm further back and 1 cm higher, they read in 3/4 view as a knob
far back on the head). They become thinner and smaller (about 4.2 by 2.8 cm visible, as tall as
the base mesh's); their front edge sinks into the head and their back edge turns out by 28
degrees, their top by 6, so that they join the head along the front as a flap (glued on by their
middle, with a groove all round, they read in 3/4 view as a disc standing off the head, like a
headphone cup). A carve in the lower front of each ear's outer face, the concha, leaves a dark
hollow there in 3/4 view, as the base mesh's ear shows. The eyes lose the two thin negative
balls (eye socket, upper lid) that were thinner than a 5 mm voxel and came out as speckles; one
carve in front of each eyeball (the eye opening), 4 cm long and 1.3 cm tall, its outer corner 4
degrees lower than its inner, cuts a shallow almond-shaped recess into the lid whose upper wall
faces down and shades, as the base mesh's upper lid does, and whose floor, the eyeball at its
fitted place, faces forward and catches the light. In front of the lid the eyeball swelled it
into a bulge that shaded along its lower rim, a squint with puffy lids at the judge's scale; a
deeper recess read as a dark socket, and its wall, deepest at the inner corner beside the nose,
drew the two upper lids down towards the nose into a frown (so the carve sits 2.5 mm further
out, the inner corner shallow, and the brow ridge 3 mm higher and 3 mm further out). These sizes
are for the head's 3 mm export grid; at 5 mm they came out as smudges, and the larger eyes drawn
for 5 mm read at 3 mm as puffy lids. The brow ridge is 8 mm taller and weaker, so that the
forehead above it stays convex (its top edge left a shallow groove, a band across the forehead
at the judge's scale, at the female and young ends). The upper lip narrows from 3.8 to 3.2 cm
(its corners had filled the cheeks beside the mouth into a muzzle) and stands 5.5 mm further
forward, 3 mm in front of the lower lip, as the base mesh's does: its underside faces down and
shades, which draws the mouth's line at the judge's scale in front and in 3/4 view (with the
lower lip in front, the line was a carve alone, which broke into dots along the grid in 3/4).
The lower lip, 3.4 cm, is 1.5 mm taller than fitted, so that it catches the light under the
line, without the long shadow under it that a fuller one drew; the groove above the chin, a
carve that deepened that shadow, goes. The line between them, 5 cm long and 1.2 cm tall, is a
weak carve: a deep one draws a gash at 3 mm, one carved deeper still opens a tunnel under the
weak end's thinner mouth, and a thinner one breaks into dark teeth along the grid at the old and
weak ends. A lower cheek on each side, fitted to the base mesh with every other head ball held
(fit_region.py --segments head --keep ... --box 1.50 1.60 0.08), fills the face beside the
mouth, where sections at the mouth and the chin were up to 5 mm inside the base mesh's and the
lips stood out of a narrow, pointed lower face. Under the jaw, the front neck balls (the floor
of the mouth and the throat) move down and back by 1.2 and 0.5 cm, so the jaw's underside turns
into the neck at a corner that shades, not a fillet. The nose gets wings (alae) beside a tip 1
mm narrower and 1.5 mm shorter than fitted (wider, it read as a bulb at the judge's scale;
narrower still, as a finger); the philtrum's bump, a light speck over the mouth at export, goes.
Running it twice changes nothing more.
"""

from __future__ import annotations

import sys

from write_prototype import edit_file

EAR = {"center": [0.076, 1.6045, 0.047], "radii": [0.0055, 0.021, 0.014],
       "rotation_deg": [8.0, -28.0, -6.0], "strength": 0.65}
EYE_OPENING = {"name": "eye_opening", "segment": "head", "mirror": True,
               "center": [0.036, 1.6265, 0.151], "radii": [0.020, 0.0065, 0.0075],
               "rotation_deg": [0.0, 0.0, -4.0], "strength": -0.5}
LOWER_CHEEK = {"name": "lower_cheek", "segment": "head", "mirror": True,
               "center": [0.0264, 1.5506, 0.107], "radii": [0.0204, 0.0229, 0.0175],
               "strength": 0.6}
CONCHA = {"name": "concha", "segment": "head", "mirror": True,
          "center": [0.0815, 1.6005, 0.053], "radii": [0.005, 0.010, 0.008],
          "rotation_deg": [8.0, -28.0, -6.0], "strength": -0.7}
NOSE_WING = {"name": "nose_wing", "segment": "head", "mirror": True,
             "center": [0.0135, 1.585, 0.137], "radii": [0.009, 0.008, 0.010], "strength": 0.45}
DROPPED = ("eye_socket", "upper_lid", "philtrum", "mentolabial_sulcus")
UPDATES = {
    "brow_ridge": {"center": [0.020, 1.6484, 0.122], "radii": [0.0279, 0.017, 0.0165],
                   "strength": 0.4},
    "eyeball": {"center": [0.034, 1.627, 0.131], "radii": [0.0145, 0.0085, 0.0125]},
    "mouth_line": {"center": [0.0, 1.552, 0.161], "radii": [0.025, 0.006, 0.008],
                   "strength": -0.22},
    "nose_tip": {"radii": [0.0095, 0.0105, 0.0173]},
    "upper_lip": {"center": [0.0, 1.5595, 0.148], "radii": [0.016, 0.0085, 0.011]},
    "lower_lip": {"center": [0.0, 1.5435, 0.145], "radii": [0.017, 0.007, 0.0105]},
    "neck_153": {"center": [0.0, 1.528, 0.042], "radii": [0.030, 0.032, 0.040]},
    "throat": {"center": [0.0, 1.480, 0.038], "radii": [0.024, 0.036, 0.0175]},
}


def edit(doc: dict) -> dict:
    balls = {m["name"]: m for m in doc["metaballs"]}
    balls["ear"].update(EAR)
    for name, change in UPDATES.items():
        balls[name].update(change)
    doc["metaballs"] = [m for m in doc["metaballs"] if m["name"] not in DROPPED]
    names = [m["name"] for m in doc["metaballs"]]
    for ball, after in ((EYE_OPENING, "eyeball"), (LOWER_CHEEK, "cheekbone"),
                        (CONCHA, "ear"),
                        (NOSE_WING, "nose_tip")):
        if ball["name"] in names:
            doc["metaballs"][names.index(ball["name"])].update(ball)
        else:
            doc["metaballs"].insert(names.index(after) + 1, dict(ball))
            names = [m["name"] for m in doc["metaballs"]]
    return doc


if __name__ == "__main__":
    sys.exit(edit_file(sys.argv, edit, "face_edits.py"))
