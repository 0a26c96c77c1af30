"""Report how far a prototype's default figure lies from the posed base mesh.

Run::

    python docs/fitting/fit_error.py posed.npz humevo/data/detailed-prototype.json

Meshes the default genome at 5 mm voxels (rest pose, blend graph on) and prints the
distances from points on the base mesh to the nearest vertex of the iso-surface and back
(mean, median, 90th percentile; the head, its face, the neck, shoulders, chest, waist,
crotch, hands, feet, upper arms, forearms, thighs, knees and calves apart), leaving out
the armpits, where re-posing the arms tears the base mesh.
"""

from __future__ import annotations

import json
import sys

import numpy as np
from scipy.spatial import cKDTree

import humevo

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from fit_region import surface_points  # noqa: E402


def main(argv):
    if len(argv) != 3:
        print("usage: fit_error.py POSED.npz PROTOTYPE.json", file=sys.stderr)
        return 2
    posed = dict(np.load(argv[1]))
    with open(argv[2], encoding="utf-8") as f:
        model = humevo.Model.from_data(prototype=json.load(f),
                                       designer=humevo.load_designer_data("detailed"))
    verts = np.asarray(humevo.mesh(humevo.default_genome(), model=model,
                                   resolution="export").vertices)
    pts, nrm = surface_points(posed, 200_000, np.random.default_rng(0))
    pit = (np.abs(pts[:, 0]) > 0.10) & (np.abs(pts[:, 0]) < 0.26) & (pts[:, 1] > 1.22) \
        & (pts[:, 1] < 1.40)
    pts, nrm = pts[~pit], nrm[~pit]
    # The face's own skin: not the mouth, nostrils and eye holes, which face into the head.
    outward = ((pts - [0.0, 1.63, 0.05]) * nrm).sum(axis=1) > 0
    there = cKDTree(verts).query(pts)[0] * 1000
    back = cKDTree(pts).query(verts)[0] * 1000
    print(f"base mesh -> surface: mean {there.mean():.1f} mm, median {np.median(there):.1f}, "
          f"90th percentile {np.percentile(there, 90):.1f}")
    x, y, z = np.abs(pts[:, 0]), pts[:, 1], pts[:, 2]
    face = (y > 1.50) & (y < 1.67) & (z > 0.09) & (x < 0.06) & outward
    for name, m in (("head", y > 1.48), ("face", face),
                    ("neck", (y > 1.40) & (y < 1.50) & (x < 0.08)),
                    ("shoulders", (y > 1.30) & (y < 1.48) & (x > 0.08) & (x < 0.30)),
                    ("chest", (y > 1.15) & (y < 1.40) & (x < 0.16) & (z > 0.0)),
                    ("waist", (y > 0.95) & (y < 1.15) & (x < 0.20)),
                    ("crotch", (y > 0.80) & (y < 0.95) & (x < 0.08) & (z > 0.02)),
                    ("hands", x > 0.68), ("feet", y < 0.12),
                    ("upper arms", (x > 0.30) & (x < 0.47) & (y > 1.25)),
                    ("forearms", (x > 0.47) & (x < 0.68) & (y > 1.25)),
                    ("thighs", (y > 0.56) & (y < 0.80) & (x > 0.03)),
                    ("knees", (y > 0.40) & (y < 0.56) & (x > 0.03)),
                    ("calves", (y > 0.12) & (y < 0.40) & (x > 0.03))):
        print(f"  {name}: mean {there[m].mean():.1f} mm, median {np.median(there[m]):.1f}")
    print(f"surface -> base mesh: mean {back.mean():.1f} mm, "
          f"90th percentile {np.percentile(back, 90):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
