"""Replace a lofted stack of balls by an evenly spaced, smoothly varying one, fitted to the mesh.

Run::

    python docs/fitting/smooth_stack.py posed.npz IN.json OUT.json \
        --stack thigh_84,thigh_80,...,thigh_48 --count 10 --hold pelvis,calf \
        --box 0.50 0.86 0.3 --length 0.085

A stack fitted ball by ball (``fit_region.py``) follows the base mesh closely, but its
spacing and radii jump from ball to ball, and the surface they sum to swells and dips
every few centimetres: shaded, bands across the limb. Here the stack is ``--count`` balls
evenly spaced on the line through its first and last centres, whose centres bow off that
line by a quadratic in the stack's length t (0 to 1), whose radii across the stack are exp
of a cubic in t and whose radius along it (the world axis along which its ends differ
most; the balls' own rotations are small) is one value, at least ``--length`` (metres).
Those few coefficients (and the centres and radii of the segment's other balls but those
named in ``--keep``, as in ``fit_region.py``) are fitted by least squares of the blended
field to the base mesh inside ``--box`` (y from, y to, largest |x|) and beyond ``--xmin``
(|x|), with ``fit_region.py``'s targets and loss, the ``--hold`` segments adding their
field. The new balls keep the first ball's segment, group, rotation and strength and are
named by the stack's name and their place along that axis in cm.
"""

from __future__ import annotations

import argparse
import copy
import json
import sys
import time

import numpy as np
from scipy.optimize import minimize

sys.path.insert(0, __file__.rsplit("/", 1)[0])
from fit_region import Region, targets  # noqa: E402
from write_prototype import layout  # noqa: E402

DEGREE = 3  # of the girth radii's log in t


def _basis(t, degree):
    return np.stack([t ** k for k in range(degree + 1)], axis=1)


def _axes(ends):
    """The stack's main axis (0, 1 or 2: where its ends differ most) and the other two."""
    along = int(np.argmax(np.abs(ends[1] - ends[0])))
    return along, [k for k in range(3) if k != along]


def seed_stack(balls, count, length):
    """Coefficients of the smooth stack closest to ``balls`` (dicts with centre and radii).

    Returns
    -------
    ends : ndarray of shape (2, 3)
    coef : dict
        ``bow`` (2, 2): the bow off the line along the two axes across the stack, times
        t(1 - t) and t^2(1 - t); ``girth`` (2, DEGREE + 1): log radii across the stack;
        ``length``: log radius along it.
    """
    c = np.array([b["center"] for b in balls])
    r = np.array([b["radii"] for b in balls])
    ends = c[[0, -1]]
    t = (c - ends[0]) @ (ends[1] - ends[0]) / np.sum((ends[1] - ends[0]) ** 2)
    off = c - (ends[0] + np.outer(t, ends[1] - ends[0]))
    bow_basis = np.stack([t * (1 - t), t * t * (1 - t)], axis=1)
    along, across = _axes(ends)
    bow = np.linalg.lstsq(bow_basis, off[:, across], rcond=None)[0].T
    girth = np.linalg.lstsq(_basis(t, DEGREE), np.log(r[:, across]), rcond=None)[0].T
    return ends, {"bow": bow, "girth": girth,
                  "length": np.log(max(length, float(np.exp(np.log(r[:, along]).mean()))))}


def stack_balls(ends, coef, count):
    """Centres (count, 3) and radii (count, 3) of the stack at evenly spaced t."""
    t = np.linspace(0.0, 1.0, count)
    centres = ends[0] + np.outer(t, ends[1] - ends[0])
    along, across = _axes(ends)
    centres[:, across] += np.stack([t * (1 - t), t * t * (1 - t)], axis=1) @ coef["bow"].T
    radii = np.empty((count, 3))
    radii[:, across] = np.exp(_basis(t, DEGREE) @ coef["girth"].T)
    radii[:, along] = np.exp(coef["length"])
    return centres, radii


def _pack(coef):
    return np.concatenate([coef["bow"].ravel(), coef["girth"].ravel(), [coef["length"]]])


def _unpack(p):
    return {"bow": p[:4].reshape(2, 2), "girth": p[4:4 + 2 * (DEGREE + 1)].reshape(2, -1),
            "length": p[-1]}


def _jacobian(ends, count):
    """d(centres, log radii) / d(coefficients) of the stack: a constant matrix."""
    along, (a, b) = _axes(ends)
    t = np.linspace(0.0, 1.0, count)
    n_p = 4 + 2 * (DEGREE + 1) + 1
    jc, jr = np.zeros((count, 3, n_p)), np.zeros((count, 3, n_p))
    b1, b2 = t * (1 - t), t * t * (1 - t)
    jc[:, a, 0], jc[:, a, 1], jc[:, b, 2], jc[:, b, 3] = b1, b2, b1, b2
    basis = _basis(t, DEGREE)
    jr[:, a, 4:4 + DEGREE + 1] = basis
    jr[:, b, 4 + DEGREE + 1:4 + 2 * (DEGREE + 1)] = basis
    jr[:, along, -1] = 1.0
    return jc, jr


def replace_stack(doc, names, ends, coef, count):
    """A copy of ``doc`` with the balls ``names`` replaced by the smooth stack."""
    out = copy.deepcopy(doc)
    first = next(m for m in out["metaballs"] if m["name"] == names[0])
    at = out["metaballs"].index(first)
    out["metaballs"] = [m for m in out["metaballs"] if m["name"] not in names]
    prefix = names[0].rsplit("_", 1)[0]
    centres, radii = stack_balls(ends, coef, count)
    new = []
    for c, r in zip(centres, radii, strict=True):
        ball = {k: v for k, v in first.items() if k not in ("name", "center", "radii")}
        new.append({"name": f"{prefix}_{round(abs(c[_axes(ends)[0]]) * 100)}", **ball,
                    "center": [round(float(v), 4) for v in c],
                    "radii": [round(float(v), 4) for v in r]})
    if len({b["name"] for b in new}) != count:
        raise ValueError(f"--count {count} puts two balls within 1 cm of each other")
    out["metaballs"][at:at] = new
    return out


def fit(doc, posed, names, count, segment_hold, box, length, keep=(), xmin=0.0, iterations=80,
        seed=0):
    """``doc`` with the stack ``names`` made smooth and fitted, and the final loss."""
    by_name = {m["name"]: m for m in doc["metaballs"]}
    missing = [n for n in names if n not in by_name]
    if missing:
        raise ValueError(f"--stack names balls the prototype lacks: {', '.join(missing)}")
    segment = by_name[names[0]]["segment"]
    ends, coef = seed_stack([by_name[n] for n in names], count, length)
    work = replace_stack(doc, names, ends, coef, count)
    stack_names = [m["name"] for m in work["metaballs"]
                   if m["name"].startswith(names[0].rsplit("_", 1)[0] + "_")
                   and m["segment"] == segment]
    region = Region(work, [segment], segment_hold, {}, keep=keep)
    data = targets(posed, box, np.random.default_rng(seed))
    beyond = np.abs(data[0][:, 0]) >= xmin
    data = tuple(a[beyond] for a in data)
    balls, nb = region.balls, len(region.balls)
    index = {b["name"]: i for i, b in enumerate(balls)}
    stack = np.array([index[n] for n in stack_names])
    free = [i for i, b in enumerate(balls) if not b["held"] and i not in set(stack)]
    theta0 = np.concatenate([np.array([b["center"] for b in balls]).ravel(),
                             np.log(np.array([b["radii"] for b in balls])).ravel()])
    jc, jr = _jacobian(ends, count)
    p0 = _pack(coef)
    base = theta0.copy()

    def theta_of(x):
        theta = base.copy()
        centres, radii = stack_balls(ends, _unpack(x[:len(p0)]), count)
        for k, i in enumerate(stack):
            theta[3 * i:3 * i + 3] = centres[k]
            theta[3 * nb + 3 * i:3 * nb + 3 * i + 3] = np.log(radii[k])
        for k, i in enumerate(free):
            theta[3 * i:3 * i + 3] = x[len(p0) + 6 * k:len(p0) + 6 * k + 3]
            theta[3 * nb + 3 * i:3 * nb + 3 * i + 3] = x[len(p0) + 6 * k + 3:len(p0) + 6 * k + 6]
        return theta

    def loss(x, cand):
        theta = theta_of(x)
        value, grad = region.loss(theta, data, cand, theta, 0.0)
        g_c, g_r = grad[:3 * nb].reshape(nb, 3), grad[3 * nb:].reshape(nb, 3)
        gp = (np.einsum("kcp,kc->p", jc, g_c[stack]) + np.einsum("kcp,kc->p", jr, g_r[stack]))
        gf = np.concatenate([np.concatenate([g_c[i], g_r[i]]) for i in free]) if free \
            else np.zeros(0)
        # a pull of the free balls towards their seeds, as fit_region.py's
        lam = 2.0e-7 * len(data[0])
        d = x[len(p0):] - x0[len(p0):]
        return value + lam * (d * d).sum(), np.concatenate([gp, gf + 2 * lam * d])

    x0 = np.concatenate([p0] + [np.concatenate([theta0[3 * i:3 * i + 3],
                                                theta0[3 * nb + 3 * i:3 * nb + 3 * i + 3]])
                                for i in free])
    bounds = [(None, None)] * (len(p0) - 1) + [(np.log(length), np.log(0.2))]
    for i in free:
        bounds += [(v - 0.008, v + 0.008) for v in theta0[3 * i:3 * i + 3]]
        radii = theta0[3 * nb + 3 * i:3 * nb + 3 * i + 3]
        bounds += [(v + np.log(0.6), v + np.log(1.7)) for v in radii]
    x = x0
    for _ in range(2):
        cand = region.candidates(theta_of(x), data[0])
        res = minimize(loss, x, args=(cand,), jac=True, method="L-BFGS-B", bounds=bounds,
                       options=dict(maxiter=iterations))
        x = res.x
    out = replace_stack(doc, names, ends, _unpack(x[:len(p0)]), count)
    theta = theta_of(x)
    for m in out["metaballs"]:
        i = index.get(m["name"])
        if i is not None and i in free:
            m["center"] = [round(float(v), 4) for v in theta[3 * i:3 * i + 3]]
            radii = np.exp(theta[3 * nb + 3 * i:3 * nb + 3 * i + 3])
            m["radii"] = [round(float(v), 4) for v in radii]
    return out, float(res.fun)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("posed", help="posed base mesh, from base_mesh.py")
    ap.add_argument("source", help="prototype JSON to start from")
    ap.add_argument("out", help="prototype JSON to write, one ball per line")
    ap.add_argument("--stack", required=True, help="comma-separated balls of the stack, in order")
    ap.add_argument("--count", type=int, required=True, help="balls in the new stack")
    ap.add_argument("--hold", default="", help="comma-separated segments that add field only")
    ap.add_argument("--box", nargs=3, type=float, required=True, metavar=("YLO", "YHI", "XMAX"))
    ap.add_argument("--length", type=float, default=0.0, help="least length radius, metres")
    ap.add_argument("--keep", default="", help="comma-separated balls of the segment that stay")
    ap.add_argument("--xmin", type=float, default=0.0, help="least |x| of the targets, metres")
    args = ap.parse_args(argv)
    if args.count < 2:
        ap.error(f"--count must be at least 2, got {args.count}")
    doc = json.load(open(args.source, encoding="utf-8"))
    posed = dict(np.load(args.posed))
    start = time.time()
    try:
        out, value = fit(doc, posed, args.stack.split(","), args.count,
                         [s for s in args.hold.split(",") if s], args.box, args.length,
                         keep=[s for s in args.keep.split(",") if s], xmin=args.xmin)
    except ValueError as err:
        ap.exit(2, f"smooth_stack.py: {err}\n")
    print(f"loss {value:.2f} ({time.time() - start:.0f} s)")
    with open(args.out, "w", encoding="utf-8") as f:
        f.write(layout(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
