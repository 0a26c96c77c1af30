"""Fit named metaballs to the base mesh in two poses at once: the rest pose and its own A-pose.

Run::

    python docs/fitting/fit_poses.py posed.npz IN.json OUT.json \
        --balls deltoid,deltoid_front,deltoid_rear,shoulder_top,axillary_fold \
        --box 1.20 1.50 0.05 0.26 --arm-down 50

``posed.npz`` comes from ``base_mesh.py``: ``P`` is the mesh turned into the rest pose (arms
out), ``P0`` the mesh as it was made, arms lowered. ``fit_region.py`` fits the rest pose
alone and leaves out the armpits, which the turning tears; the shoulder then looks right
with the arms out and shows seams once the arms come down (the shoulder balls stay with the
shoulder, the arm's turn with the arm). Here each ball's centre and radii (rotations stay)
are fitted by least squares of the blended field to the iso-level at points on both meshes
inside the box (y from, y to, x from, x to; left side), the figure placed by humevo itself:
in the rest pose against ``P`` (the torn armpit left out) and, against ``P0``, in the pose
with each shoulder joint turned ``--arm-down`` degrees down, which lays humevo's arm along
the mesh's own. As in ``fit_region.py``, points just inside the skin should be above the
level and points just outside below it; centres move at most 12 mm and radii stay within
0.6-1.6 times their start (``--radii``). Mirrored balls move with their left one. The
default genome is used; the rest of the document is copied.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys

import numpy as np
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

import humevo
from humevo.field import ball_kernel, combine, kernel

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from fit_region import OFFSETS, offset_targets  # noqa: E402

ISO = 0.25
MIRROR = np.array([-1.0, 1.0, 1.0])


def surface(verts, quads, box, rng, n, torn=False):
    """Area-weighted points and unit normals on the quads' triangles inside ``box``."""
    tri = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
    a = verts[tri]
    cross = np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0])
    area = np.linalg.norm(cross, axis=1) / 2
    idx = np.random.default_rng(rng).choice(len(tri), 20 * n, p=area / area.sum())
    u = np.random.default_rng(rng + 1).random((len(idx), 2))
    u[u.sum(1) > 1] = 1 - u[u.sum(1) > 1]
    pts = a[idx, 0] + u[:, :1] * (a[idx, 1] - a[idx, 0]) + u[:, 1:] * (a[idx, 2] - a[idx, 0])
    nrm = cross[idx] / (2 * area[idx, None] + 1e-15)
    ylo, yhi, xlo, xhi = box
    keep = (pts[:, 1] > ylo) & (pts[:, 1] < yhi) & (pts[:, 0] > xlo) & (pts[:, 0] < xhi)
    if torn:  # fit_region.py's armpit box: the rest pose tears the mesh there
        keep &= ~((pts[:, 0] > 0.10) & (pts[:, 0] < 0.26) & (pts[:, 1] > 1.22)
                  & (pts[:, 1] < 1.40))
    pts, nrm = pts[keep][:n], nrm[keep][:n]
    tree = cKDTree(verts)
    return offset_targets(pts, nrm, tree, OFFSETS[:4], clear=0.7)


class Posed:
    """One pose's placement of the default figure, the fixed balls' group fields at the
    target points, and how to place the fitted balls from their rest-pose parameters."""

    def __init__(self, model, pose, data, fitted):
        self.bodies = humevo.place(humevo.default_genome(), model, pose=pose)
        self.pts, self.kind, self.w = data
        self.model = model
        self.fitted = fitted  # list of (left index, mirror index or None)
        moving = {b for pair in fitted for b in pair if b is not None}
        self.raw = {}
        near = self.bodies.half_extent[0]
        for b in range(model.n_balls):
            if b in moving:
                continue
            c = self.bodies.centers[0, b]
            if np.any(np.abs(self.pts - c) > near[b], axis=1).all():  # reaches no point
                continue
            g = int(model.ball_group[b])
            f = ball_kernel(self.bodies, 0, b, self.pts)
            self.raw[g] = self.raw.get(g, 0.0) + f
        self.rep = {int(g): int(b) for b, g in enumerate(model.ball_group)}

    def place(self, b, centre, radii):
        """World centre and local-from-world map of ball ``b`` given rest-pose values."""
        m, bd = self.model, self.bodies
        s = int(m.ball_segment[b])
        rot, scale = bd.world_from_segment[0, s], bd.segment_scale[0, s]
        world = bd.joints[0, s] + rot @ (scale * (centre - m.joint_rest[s]))
        support = radii * m.support_factor[b]
        return world, np.linalg.inv((rot * scale) @ (m.ball_rotation[b] * support))

    def field(self, theta):
        raw = dict(self.raw)
        for k, (left, right) in enumerate(self.fitted):
            centre, radii = theta[6 * k:6 * k + 3], np.exp(theta[6 * k + 3:6 * k + 6])
            for b, c in ((left, centre), (right, centre * MIRROR)):
                if b is None:
                    continue
                world, lfw = self.place(b, c, radii)
                u = (self.pts - world) @ lfw.T
                g = int(self.model.ball_group[b])
                raw[g] = raw.get(g, 0.0) + self.model.ball_strength[b] * kernel((u * u).sum(1))
        total = combine(self.bodies, [(self.rep[g], np.broadcast_to(f, (len(self.pts),)))
                                      for g, f in raw.items()])
        return total

    def residuals(self, theta):
        f = self.field(theta)
        e = np.where(self.kind == 0, f - ISO,
                     np.where(self.kind == 1, np.minimum(f - ISO - 0.02, 0.0),
                              np.maximum(f - ISO + 0.02, 0.0)))
        return np.sqrt(self.w) * e


def fitted_pairs(model, names):
    """(left ball index, its mirror's index or None) of each named prototype ball."""
    index = {n: i for i, n in enumerate(model.ball_names)}
    out = []
    for name in names:
        if name in index:
            out.append((index[name], None))
        elif "l_" + name in index:
            out.append((index["l_" + name], index["r_" + name]))
        else:
            raise SystemExit(f"fit_poses.py: no metaball named {name!r}")
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("posed", help="posed base mesh, from base_mesh.py")
    ap.add_argument("source", help="prototype JSON to start from")
    ap.add_argument("out", help="prototype JSON to write (any layout; see write_prototype.py)")
    ap.add_argument("--balls", required=True, help="comma-separated metaballs to fit")
    ap.add_argument("--box", nargs=4, type=float, required=True,
                    metavar=("YLO", "YHI", "XLO", "XHI"))
    ap.add_argument("--arm-down", type=float, default=50.0,
                    help="degrees each shoulder turns down to meet the mesh's own pose")
    ap.add_argument("--points", type=int, default=6000, help="surface points per pose")
    ap.add_argument("--radii", nargs=2, type=float, default=(0.6, 1.6), metavar=("LO", "HI"),
                    help="the radii stay within these factors of their start")
    ap.add_argument("--keep-length", action="store_true",
                    help="hold each ball's radius along its own y axis (a stack's overlap)")
    args = ap.parse_args(argv)
    posed = dict(np.load(args.posed))
    with open(args.source, encoding="utf-8") as f:
        doc = json.load(f)
    model = humevo.Model.from_data(prototype=doc, designer=humevo.load_designer_data("detailed"))
    names = args.balls.split(",")
    pairs = fitted_pairs(model, names)
    down = {"l_shoulder": [0.0, 0.0, -args.arm_down], "r_shoulder": [0.0, 0.0, args.arm_down]}
    poses = [Posed(model, None, surface(posed["P"], posed["F"], args.box, 0, args.points,
                                        torn=True), pairs),
             Posed(model, down, surface(posed["P0"], posed["F"], args.box, 2, args.points),
                   pairs)]
    theta0 = np.concatenate([np.concatenate([model.ball_center[b], np.log(model.ball_radii[b])])
                             for b, _ in pairs])
    r_lo, r_hi = np.log(args.radii[0]), np.log(args.radii[1])
    lo = theta0 - np.tile([0.012] * 3 + [-r_lo] * 3, len(pairs))
    hi = theta0 + np.tile([0.012] * 3 + [r_hi] * 3, len(pairs))
    if args.keep_length:
        for k in range(len(pairs)):
            lo[6 * k + 4], hi[6 * k + 4] = theta0[6 * k + 4] - 1e-9, theta0[6 * k + 4] + 1e-9
    for k, (_, right) in enumerate(pairs):  # a ball on the midline stays there
        if right is None and abs(theta0[6 * k]) < 1e-9:
            lo[6 * k], hi[6 * k] = -1e-9, 1e-9
    reg = 0.02

    def residuals(theta):
        return np.concatenate([p.residuals(theta) for p in poses] + [reg * (theta - theta0)])

    r0 = residuals(theta0)
    res = least_squares(residuals, np.clip(theta0, lo, hi), bounds=(lo, hi), max_nfev=40,
                        diff_step=1e-3)
    print(f"loss {0.5 * (r0 ** 2).sum():.3f} -> {res.cost:.3f} "
          f"({res.nfev} evaluations; per pose "
          + ", ".join(f"{0.5 * (p.residuals(theta0) ** 2).sum():.3f} -> "
                      f"{0.5 * (p.residuals(res.x) ** 2).sum():.3f}" for p in poses) + ")")
    out = copy.deepcopy(doc)
    found = {n: k for k, n in enumerate(names)}
    for m in out["metaballs"]:
        k = found.get(m["name"])
        if k is None:
            continue
        m["center"] = [round(float(v), 4) for v in res.x[6 * k:6 * k + 3]]
        m["radii"] = [round(float(v), 4) for v in np.exp(res.x[6 * k + 3:6 * k + 6])]
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(out, f)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
