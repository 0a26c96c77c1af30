"""Fit the metaballs of some segments of a prototype to the posed base mesh.

Run::

    python docs/fitting/fit_region.py posed.npz IN.json OUT.json \
        --segments head --hold neck --box 1.50 1.80 0.2 \
        --weak nose_tip=0.5,1.2 --weak chin=0.5,1.2

``posed.npz`` comes from ``base_mesh.py``. The balls of ``--segments`` move (centres and
radii; rotations stay), those of ``--hold`` add their field but stay, and so do the balls
named in ``--keep`` (of a fitted segment: the toes, whose clefts a fit that knows no carving
would fill). A ``--weak`` ball gets that strength and its radii that factor before the fit,
and more room (centre within 15 mm, radii 0.4-2.5 times the seed, against 8 mm and
0.6-1.7); ``--shift NAME=dx,dy,dz`` moves a ball's seed first (metres). The fit is least
squares of the blended field (`humevo`'s kernel and blend graph, the prototype's own ``blend``) to
the iso-level at points on the base mesh inside ``--box`` (y from, y to, largest |x|), with
one-sided penalties just inside (the field above the level) and outside (below it), a small
pull towards the seed, and every ball's bottom kept above y = 0; L-BFGS-B with the
analytic gradient. Prints the loss of each round. The rest of the document is copied.
"""

from __future__ import annotations

import argparse
import copy
import json
import time

import numpy as np
from scipy.optimize import minimize
from scipy.spatial import cKDTree

ISO = 0.25
SIDED = ("shoulder", "upper_arm", "forearm", "hand", "thigh", "calf", "foot")
MIRROR = np.diag([-1.0, 1.0, 1.0])


def euler(deg):
    """humevo's ball rotation from ``rotation_deg``: Rz Ry Rx."""
    rx, ry, rz = np.radians(deg)
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    return (np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
            @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
            @ np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]]))


def support_factor(strength):
    """Support radius over visible radius of a ball of this strength (the JSON's radii
    are visible radii)."""
    ratio = np.clip(ISO / strength, 0, 1 - 1e-9) if strength > 0 else 0.0
    return 1 / np.sqrt(1 - np.cbrt(ratio))


def surface_points(posed, n, rng):
    """``n`` area-weighted points on the posed base mesh and their normals, leaving out
    triangles the re-posing stretched or squashed more than twice."""
    tri = np.concatenate([posed["F"][:, [0, 1, 2]], posed["F"][:, [0, 2, 3]]])
    a, b = posed["P"][tri], posed["P0"][tri]
    cross = np.cross(a[:, 1] - a[:, 0], a[:, 2] - a[:, 0])
    area = np.linalg.norm(cross, axis=1) / 2
    area0 = np.linalg.norm(np.cross(b[:, 1] - b[:, 0], b[:, 2] - b[:, 0]), axis=1) / 2
    ok = (area / (area0 + 1e-12) > 0.5) & (area / (area0 + 1e-12) < 2.0)
    p = area * ok / (area * ok).sum()
    idx = rng.choice(len(tri), n, p=p)
    u = rng.random((n, 2))
    flip = u.sum(1) > 1
    u[flip] = 1 - u[flip]
    pts = a[idx, 0] + u[:, :1] * (a[idx, 1] - a[idx, 0]) + u[:, 1:] * (a[idx, 2] - a[idx, 0])
    return pts, cross[idx] / (2 * area[idx, None] + 1e-15)


def targets(posed, box, rng, n=400_000):
    """Points where the field should be the level (kind 0), above it (1) or below (2)."""
    pts, nrm = surface_points(posed, n, rng)
    head_c = np.array([0.0, 1.63, 0.05])  # the mouth, eye holes and ear backs face inwards
    inner = (pts[:, 1] > 1.49) & (np.abs(pts[:, 0]) < 0.1) & (((pts - head_c) * nrm).sum(1) < 0)
    inner |= ((np.abs(pts[:, 0]) < 0.045) & (pts[:, 1] > 1.50) & (pts[:, 1] < 1.605)
              & (pts[:, 2] > 0.03) & (pts[:, 2] < 0.15))
    inner |= ((np.abs(pts[:, 0]) > 0.012) & (np.abs(pts[:, 0]) < 0.052) & (pts[:, 1] > 1.607)
              & (pts[:, 1] < 1.642) & (pts[:, 2] > 0.10) & (pts[:, 2] < 0.152))
    pit = (np.abs(pts[:, 0]) > 0.10) & (np.abs(pts[:, 0]) < 0.26) & (pts[:, 1] > 1.22) \
        & (pts[:, 1] < 1.40)  # the armpits, torn by the re-posing
    pts, nrm = pts[~inner], nrm[~inner]
    tree = cKDTree(pts)
    ylo, yhi, xmax = box
    keep = ~pit[~inner] & (pts[:, 0] > -0.004) & (pts[:, 1] > ylo) & (pts[:, 1] < yhi) \
        & (np.abs(pts[:, 0]) < xmax)
    on, normal = pts[keep], nrm[keep]
    sel = rng.choice(len(on), min(len(on), 60_000), replace=False)
    on, normal = on[sel], normal[sel]
    return offset_targets(on, normal, tree, OFFSETS, clear=0.75)


#: Offsets along the normal (metres), the kind of target there (1 inside, 2 outside) and
#: its weight: the points just inside and outside the surface that `targets` adds.
OFFSETS = ((-0.0025, 1, 0.5), (-0.008, 1, 0.3), (0.003, 2, 0.5), (0.01, 2, 0.5),
           (0.025, 2, 0.5))


def offset_targets(on, normal, tree, offsets, clear):
    """Surface points ``on`` (kind 0, weight 1) and, for each ``(delta, kind, weight)`` of
    ``offsets``, the points ``delta`` along their ``normal`` that are at least ``clear``
    times ``|delta|`` from every surface point in ``tree`` (not nearer another part of
    the mesh): points, kinds and weights."""
    out_p, out_k, out_w = [on], [np.zeros(len(on), int)], [np.ones(len(on))]
    for delta, kind, w in offsets:
        q = on + delta * normal
        ok = tree.query(q)[0] > clear * abs(delta)
        out_p.append(q[ok])
        out_k.append(np.full(ok.sum(), kind))
        out_w.append(np.full(ok.sum(), w))
    return np.concatenate(out_p), np.concatenate(out_k), np.concatenate(out_w)


def cliques_of(names, blend):
    """Maximal cliques of the blend graph over the side-prefixed group names."""
    adj = {n: set() for n in names}
    for a, b in blend:
        for x in (a, "l_" + a, "r_" + a):
            for y in (b, "l_" + b, "r_" + b):
                same_side = x[:2] == y[:2] or x[:2] not in ("l_", "r_") or y[:2] not in ("l_", "r_")
                if x in adj and y in adj and x != y and same_side:
                    adj[x].add(y)
                    adj[y].add(x)
    out = []

    def grow(r, p, x):
        if not p and not x:
            out.append(sorted(r))
            return
        for v in list(p):
            grow(r | {v}, p & adj[v], x & adj[v])
            p, x = p - {v}, x | {v}

    grow(set(), set(names), set())
    return out


class Region:
    """The balls of a fit, each with its mirror image where it has one."""

    def __init__(self, doc, segments, hold, weak, shift=None, keep=()):
        self.balls = []
        for m in doc["metaballs"]:
            if m["segment"] not in segments + hold:
                continue
            b = dict(name=m["name"], segment=m["segment"], center=np.array(m["center"], float),
                     radii=np.array(m["radii"], float), R=euler(m.get("rotation_deg", [0, 0, 0])),
                     s=float(m.get("strength", 1.0)), group=m.get("group", m["segment"]),
                     sided=m["segment"] in SIDED, mirror=bool(m.get("mirror")),
                     held=m["segment"] in hold or m["name"] in keep, weak=m["name"] in weak)
            if b["weak"]:
                b["s"], factor = weak[m["name"]]
                b["radii"] = b["radii"] * factor
            b["center"] = b["center"] + np.asarray((shift or {}).get(m["name"], (0, 0, 0)))
            b["sf"] = support_factor(b["s"])
            self.balls.append(b)
        self.full = [(i, mir) for i, b in enumerate(self.balls)
                     for mir in ((False, True) if b["sided"] or b["mirror"] else (False,))]
        self.names = [self.group(i, mir) for i, mir in self.full]
        self.cliques = cliques_of(sorted(set(self.names)), doc["blend"])

    def group(self, i, mir):
        b = self.balls[i]
        sided = b["sided"] or (b["mirror"] and b["group"] != b["segment"])
        return (("r_" if mir else "l_") + b["group"]) if sided else b["group"]

    def field(self, theta, pts, cand):
        """The blended field at ``pts`` and, per ball, what its gradient needs."""
        nb = len(self.balls)
        centres, log_r = theta[:3 * nb].reshape(nb, 3), theta[3 * nb:].reshape(nb, 3)
        per_group, parts = {}, []
        for (i, mir), idx, g in zip(self.full, cand, self.names, strict=True):
            b = self.balls[i]
            rot, c = b["R"], centres[i]
            if mir:
                rot, c = MIRROR @ rot @ MIRROR, MIRROR @ c
            a = np.exp(log_r[i]) * b["sf"]
            u = (pts[idx] - c) @ rot
            q = u / a
            r2 = (q * q).sum(1)
            m = r2 < 1
            idx, u, q, t = idx[m], u[m], q[m], 1 - r2[m]
            per_group.setdefault(g, np.zeros(len(pts)))[idx] += b["s"] * t ** 3
            parts.append((idx, u, q, t, rot, a, mir, g))
        sums = np.stack([sum(per_group[g] for g in c if g in per_group) + np.zeros(len(pts))
                         for c in self.cliques])
        best = sums.argmax(0)
        masks = {g: np.isin(best, [k for k, c in enumerate(self.cliques) if g in c])
                 for g in per_group}
        return sums[best, np.arange(len(pts))], parts, masks

    def loss(self, theta, data, cand, theta0, lam):
        pts, kind, w = data
        f, parts, masks = self.field(theta, pts, cand)
        g, total = np.zeros_like(f), 0.0
        for k, e in ((0, f - ISO), (1, np.minimum(f - ISO - 0.02, 0)),
                     (2, np.maximum(f - ISO + 0.02, 0))):
            s = kind == k
            total += (w[s] * e[s] ** 2).sum()
            g[s] = 2 * w[s] * e[s]
        nb = len(self.balls)
        g_c, g_r = np.zeros((nb, 3)), np.zeros((nb, 3))
        for (i, mir), (idx, u, q, t, rot, a, _, grp) in zip(self.full, parts, strict=True):
            d = -3 * self.balls[i]["s"] * t * t * g[idx] * masks[grp][idx]
            gc = -2 * ((d[:, None] * (u / (a * a))).sum(0)) @ rot.T
            g_c[i] += MIRROR @ gc if mir else gc
            g_r[i] += -2 * (d[:, None] * q * q).sum(0)
        for i, b in enumerate(self.balls):  # every ball's visible bottom above the floor
            if b["s"] <= 0:
                continue
            r = np.exp(theta[3 * nb + 3 * i:3 * nb + 3 * i + 3])
            h = np.sqrt(((b["R"][1] * r) ** 2).sum())
            bottom = theta[3 * i + 1] - h
            if bottom < 0:
                total += 1e4 * bottom ** 2
                g_c[i, 1] += 2e4 * bottom
                g_r[i] += 2e4 * bottom * (-(b["R"][1] * r) ** 2 / h)
        d = theta - theta0
        grad = np.concatenate([g_c.ravel(), g_r.ravel()]) + 2 * lam * d
        for i, b in enumerate(self.balls):
            if not (b["sided"] or b["mirror"]):
                grad[3 * i] = 0.0  # centre balls stay on x = 0
        return total + lam * (d * d).sum(), grad

    def candidates(self, theta, pts):
        nb = len(self.balls)
        centres, log_r = theta[:3 * nb].reshape(nb, 3), theta[3 * nb:].reshape(nb, 3)
        out = []
        for i, mir in self.full:
            c = centres[i] * (np.array([-1, 1, 1]) if mir else 1)
            reach = np.exp(log_r[i]).max() * self.balls[i]["sf"] * 1.3 + 0.01
            out.append(np.flatnonzero(np.all(np.abs(pts - c) < reach, axis=1)))
        return out


def fit(doc, posed, segments, hold, weak, box, shift=None, rounds=(60, 60), seed=0, keep=()):
    """A copy of ``doc`` with the balls of ``segments`` fitted (but those named in
    ``keep``); the losses of the rounds."""
    region = Region(doc, segments, hold, weak, shift, keep)
    data = targets(posed, box, np.random.default_rng(seed))
    balls, nb = region.balls, len(region.balls)
    theta0 = np.concatenate([np.array([b["center"] for b in balls]).ravel(),
                             np.log(np.array([b["radii"] for b in balls])).ravel()])
    move = np.repeat([0.015 if b["weak"] else 0.008 for b in balls], 3)
    r_lo = np.repeat([np.log(0.4) if b["weak"] else np.log(0.6) for b in balls], 3)
    r_hi = np.repeat([np.log(2.5) if b["weak"] else np.log(1.7) for b in balls], 3)
    lo = np.concatenate([theta0[:3 * nb] - move, theta0[3 * nb:] + r_lo])
    hi = np.concatenate([theta0[:3 * nb] + move, theta0[3 * nb:] + r_hi])
    for i, b in enumerate(balls):
        if not (b["sided"] or b["mirror"]):
            lo[3 * i] = hi[3 * i] = 0.0
        if b["held"] or b["s"] < 0:  # held and carving balls stay as they are
            for k in (3 * i, 3 * nb + 3 * i):
                lo[k:k + 3] = hi[k:k + 3] = theta0[k:k + 3]
    theta, losses = np.clip(theta0, lo, hi), []
    lam = 2.0e-7 * len(data[0])
    for iterations in rounds:
        cand = region.candidates(theta, data[0])
        res = minimize(region.loss, theta, args=(data, cand, theta0, lam), jac=True,
                       method="L-BFGS-B", bounds=list(zip(lo, hi, strict=True)),
                       options=dict(maxiter=iterations))
        theta = res.x
        losses.append(float(res.fun))
    out = copy.deepcopy(doc)
    found = {(b["name"], b["segment"]): i for i, b in enumerate(balls) if not b["held"]}
    for m in out["metaballs"]:
        i = found.get((m["name"], m["segment"]))
        if i is None:
            continue
        m["center"] = [round(float(v), 4) for v in theta[3 * i:3 * i + 3]]
        m["radii"] = [round(float(v), 4) for v in np.exp(theta[3 * nb + 3 * i:3 * nb + 3 * i + 3])]
        if balls[i]["s"] != 1.0:
            m["strength"] = balls[i]["s"]
    return out, losses


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("posed", help="posed base mesh, from base_mesh.py")
    ap.add_argument("source", help="prototype JSON to start from")
    ap.add_argument("out", help="prototype JSON to write (any layout; see write_prototype.py)")
    ap.add_argument("--segments", required=True, help="comma-separated segments to fit")
    ap.add_argument("--hold", default="", help="comma-separated segments that add field only")
    ap.add_argument("--keep", default="", help="comma-separated balls of those segments that stay")
    ap.add_argument("--box", nargs=3, type=float, required=True, metavar=("YLO", "YHI", "XMAX"))
    ap.add_argument("--weak", action="append", default=[], metavar="NAME=STRENGTH,SCALE")
    ap.add_argument("--shift", action="append", default=[], metavar="NAME=DX,DY,DZ")
    args = ap.parse_args(argv)
    shift = {n: [float(v) for v in d.split(",")] for n, d in (i.split("=") for i in args.shift)}
    weak = {}
    for item in args.weak:
        name, values = item.split("=")
        s, k = (float(v) for v in values.split(","))
        weak[name] = (s, k)
    doc = json.load(open(args.source, encoding="utf-8"))
    posed = dict(np.load(args.posed))
    start = time.time()
    out, losses = fit(doc, posed, args.segments.split(","), [s for s in args.hold.split(",") if s],
                      weak, args.box, shift, keep=[s for s in args.keep.split(",") if s])
    print(f"losses {', '.join(f'{v:.2f}' for v in losses)} ({time.time() - start:.0f} s)")
    with open(args.out, "w", encoding="utf-8") as f:
        json.dump(out, f, indent=1)


if __name__ == "__main__":
    main()
