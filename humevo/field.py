"""The implicit field of placed metaballs, sampled on a grid (compact kernels, paper 2.1)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .body import Bodies


@dataclass(frozen=True, slots=True, eq=False)
class Grid:
    """A regular grid: sample (i, j, k) sits at ``origin + voxel * (i, j, k)``."""

    origin: np.ndarray  # (3,) metres
    voxel: float
    shape: tuple[int, int, int]

    def axis(self, a: int) -> np.ndarray:
        return (self.origin[a] + self.voxel * np.arange(self.shape[a])).astype(np.float32)


def kernel(r2):
    """Soft-object kernel of squared normalised radius: ``(1 - r^2)^3`` inside, 0 outside."""
    t = np.maximum(1.0 - np.asarray(r2), 0.0)
    return t * t * t


def grid_for(bodies: Bodies, i: int, voxel: float, pad: int = 2, *, half: bool = False) -> Grid:
    """Smallest grid of spacing ``voxel`` that holds figure ``i``'s support boxes, padded.

    Samples sit at integer multiples of ``voxel``, so X = 0 is a sample plane. With
    ``half``, the grid covers only X >= -voxel: the right half of a symmetric figure
    plus one plane beyond the mirror plane for central gradients there.
    """
    lo = (bodies.centers[i] - bodies.half_extent[i]).min(axis=0)
    hi = (bodies.centers[i] + bodies.half_extent[i]).max(axis=0)
    start = np.floor(lo / voxel) - pad
    if half:
        start[0] = -1.0
    stop = np.ceil(hi / voxel) + pad
    shape = tuple(int(v) for v in (stop - start + 1))
    return Grid(origin=start * voxel, voxel=float(voxel), shape=shape)


def ball_boxes(bodies: Bodies, i: int, grid: Grid) -> tuple[np.ndarray, np.ndarray]:
    """Sample-index boxes ``[lo, hi)`` of figure ``i``'s metaball supports, each (B, 3)."""
    c = bodies.centers[i]
    e = bodies.half_extent[i]
    lo = np.maximum(np.ceil((c - e - grid.origin) / grid.voxel).astype(np.intp), 0)
    hi = np.minimum(np.floor((c + e - grid.origin) / grid.voxel).astype(np.intp) + 1,
                    np.array(grid.shape))
    return lo, hi


def sample(bodies: Bodies, i: int, grid: Grid, parts: dict | None = None) -> np.ndarray:
    """Field of figure ``i`` on ``grid``, float32, larger inside.

    Each metaball is evaluated only inside its own support box; outside it the
    kernel is exactly zero, so the result equals the dense field. With a blend graph
    (``bodies.cliques``), each group's balls are summed in the group's box, the positive
    parts of the fields of the groups it is not paired with are subtracted there
    (clipped at 0), and each clique's groups are summed and maxed into the field in the
    clique's box (see :func:`combine`). A ``parts`` dict receives each group's carved
    field: group -> (lo, hi, field in that box).
    """
    field = np.zeros(grid.shape, dtype=np.float32)
    lo, hi = ball_boxes(bodies, i, grid)
    nonempty = np.all(hi > lo, axis=1)
    add = _ball_adder(bodies, i, grid, lo, hi, np.flatnonzero(nonempty).tolist())
    if bodies.blends_all:
        for b in np.flatnonzero(nonempty).tolist():
            add(b, field, (0, 0, 0), lo[b], hi[b])
        return field
    # Each group's balls summed in the group's box: g -> (lo, hi, field), boxes as lists.
    balls = np.flatnonzero(nonempty)
    group = np.asarray(bodies.ball_group)[balls]
    order = np.argsort(group, kind="stable")  # each group's balls in the order given
    balls, group = balls[order], group[order]
    first = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
    glos = np.minimum.reduceat(lo[balls], first).tolist()
    ghis = np.maximum.reduceat(hi[balls], first).tolist()
    ends = np.r_[first[1:], len(balls)].tolist()
    balls_l, lo_l, hi_l = balls.tolist(), lo.tolist(), hi.tolist()
    boxes: dict[int, tuple[list[int], list[int], np.ndarray]] = {}
    for g, start, end, glo, ghi in zip(group[first].tolist(), first.tolist(), ends, glos, ghis,
                                       strict=True):
        part = np.zeros((ghi[0] - glo[0], ghi[1] - glo[1], ghi[2] - glo[2]), dtype=np.float32)
        for b in balls_l[start:end]:
            add(b, part, glo, lo_l[b], hi_l[b])
        boxes[g] = (glo, ghi, part)
    boxes = _carve(boxes, bodies.cliques, _signed_groups(bodies))
    if parts is not None:
        parts.update(boxes)
    for clique in bodies.cliques:
        inside = [boxes[g] for g in clique if g in boxes]
        if not inside:
            continue
        if len(inside) == 1:
            clo, chi, acc = inside[0]
        else:
            clo = list(map(min, *(m[0] for m in inside)))
            chi = list(map(max, *(m[1] for m in inside)))
            acc = np.zeros((chi[0] - clo[0], chi[1] - clo[1], chi[2] - clo[2]), np.float32)
            for glo, ghi, part in inside:
                acc[glo[0] - clo[0]:ghi[0] - clo[0], glo[1] - clo[1]:ghi[1] - clo[1],
                    glo[2] - clo[2]:ghi[2] - clo[2]] += part
        view = field[clo[0]:chi[0], clo[1]:chi[1], clo[2]:chi[2]]
        np.maximum(view, acc, out=view)  # cliques meet where they are apart: a union
    return field


#: How strongly a group recedes from groups it is not paired with (its field less this
#: times theirs); 1 or more leaves a gap wherever no shared neighbour joins them.
CARVE = 1.5


@lru_cache(maxsize=64)
def far_groups(cliques: tuple[tuple[int, ...], ...]) -> tuple[tuple[int, ...], ...]:
    """For each group, the groups it is not paired with (shares no clique with)."""
    n = 1 + max((g for c in cliques for g in c), default=-1)
    near = [set() for _ in range(n)]
    for c in cliques:
        for g in c:
            near[g].update(c)
    return tuple(tuple(h for h in range(n) if h not in near[g]) for g in range(n))


@lru_cache(maxsize=64)
def _far_matrix(cliques: tuple[tuple[int, ...], ...]) -> np.ndarray:
    far = far_groups(cliques)
    m = np.zeros((len(far), len(far)), dtype=bool)
    for g, hs in enumerate(far):
        m[g, list(hs)] = True
    return m


def _signed_groups(bodies: Bodies) -> frozenset[int]:
    """Groups with a negative-strength ball (whose fields may be below 0)."""
    return frozenset(np.asarray(bodies.ball_group)[bodies.strength < 0].tolist())


def _carve(boxes: dict, cliques, signed=frozenset()) -> dict:
    """Each group's field minus CARVE times the (positive part of the) fields of the
    groups it is not paired with, clipped at 0, in its own box: unpaired groups recede
    from each other and never touch. Boxes are ``(lo, hi, field)`` with ``lo``, ``hi``
    lists of 3 sample indices; ``signed`` names the groups whose fields may be negative
    (elsewhere the positive part is the field itself)."""
    keys = list(boxes)
    lo = np.array([boxes[g][0] for g in keys])
    hi = np.array([boxes[g][1] for g in keys])
    a = np.maximum(lo[:, None], lo[None])  # each pair's overlap, (K, K, 3)
    z = np.minimum(hi[:, None], hi[None])
    pairs = np.argwhere(np.all(a < z, -1) & _far_matrix(cliques)[np.ix_(keys, keys)])
    out = dict(boxes)
    carved: dict[int, np.ndarray] = {}
    if not len(pairs):
        return out
    i, j = pairs[:, 0], pairs[:, 1]
    a, z = a[i, j], z[i, j]
    # each overlap in the carved group's box and in the other's, as lists: one pass of
    # index arithmetic for every pair (a figure has some thirty, most of a few samples)
    spans = zip(pairs.tolist(), (a - lo[i]).tolist(), (z - lo[i]).tolist(),
                (a - lo[j]).tolist(), (z - lo[j]).tolist(), strict=True)
    for (gi, hj), m0, m1, t0, t1 in spans:
        g, h = keys[gi], keys[hj]
        c = carved.get(g)
        if c is None:
            c = carved[g] = boxes[g][2].copy()
        theirs = boxes[h][2][t0[0]:t1[0], t0[1]:t1[1], t0[2]:t1[2]]
        if h in signed:  # a carving (negative) ball pushes nothing outward
            theirs = np.maximum(theirs, 0.0)
        c[m0[0]:m1[0], m0[1]:m1[1], m0[2]:m1[2]] -= CARVE * theirs
    for g, c in carved.items():
        np.maximum(c, 0.0, out=c)
        out[g] = (boxes[g][0], boxes[g][1], c)
    return out


def _ball_adder(bodies: Bodies, i: int, grid: Grid, lo: np.ndarray, hi: np.ndarray,
                balls: list[int]):
    """A function ``add(b, target, offset, lo, hi)`` adding ball ``b``'s kernel over the
    sample box ``[lo, hi)`` into ``target``, whose sample (0, 0, 0) is grid sample
    ``offset``. Only ``balls`` (whose boxes ``lo``, ``hi`` are not empty) may be added.

    Small balls are evaluated up front in batches padded to a common box (balls alike
    in size together), so that a figure of many small balls costs a few array
    operations per batch rather than per ball; larger ones (and superquadrics, and
    small ones with fewer than ``_BATCH_MIN`` alike) one by one when they are added.
    The arithmetic is the same, operation for operation, either way, so batching
    changes no bit of the field.
    """
    inv = bodies.local_from_world[i]
    q = np.einsum("bki,bkj->bij", inv, inv)  # r^2 = d^T Q d
    # An axis-aligned ball drops its (tiny) cross terms: products with exact zeros then
    # leave the sum of the three squares, as the aligned formula computes it.
    aligned = np.abs(q[:, [0, 0, 1], [1, 2, 2]]).max(axis=1) < 1e-12
    q[aligned] *= np.eye(3)
    q9 = q.reshape(-1, 9)
    exps = bodies.exponent[i]
    size = hi - lo
    kernels: dict[int, np.ndarray] = {}
    # Batch classes of the balls given, as whole arrays (a Python loop over a figure's
    # couple of hundred balls cost more than the batches' arithmetic at coarse voxels).
    idx = np.asarray(balls, dtype=np.intp)
    side = size[idx].max(axis=1)
    small = (side <= _BATCH_SIDES[-1]) & (exps[idx] == 2.0)
    klass = np.searchsorted(_BATCH_SIDES, side)  # the first class whose bound holds it
    strength = bodies.strength
    unit = strength == 1.0
    for c in range(len(_BATCH_SIDES)):
        batch = idx[small & (klass == c)]
        if len(batch) < _BATCH_MIN:
            continue  # evaluated one by one when added
        sizes = size[batch]
        pad = sizes.max(axis=0)
        k = _quadric_kernels(grid, lo[batch], pad,
                             bodies.centers[i][batch].astype(np.float32),
                             (q9[batch][:, [0, 1, 2, 4, 5, 8]] * _QUAD_WEIGHTS).astype(np.float32),
                             None if unit[batch].all() else strength[batch].astype(np.float32))
        for j, (b, s) in enumerate(zip(batch.tolist(), sizes.tolist(), strict=True)):
            kernels[b] = k[j, :s[0], :s[1], :s[2]]

    # One ball at a time: Python floats, as scalar maths on them is far cheaper than on
    # NumPy scalars.
    axes = [grid.axis(a) for a in range(3)]
    centers = bodies.centers[i]

    def one(b: int, l0, h) -> np.ndarray:
        cx, cy, cz = centers[b].tolist()
        dx = axes[0][l0[0]:h[0]] - cx
        dy = axes[1][l0[1]:h[1]] - cy
        dz = axes[2][l0[2]:h[2]] - cz
        e = float(exps[b])
        if e != 2.0:
            r2 = _superquadric(inv[b].astype(np.float32), dx, dy, dz, e)
        elif aligned[b]:
            qxx, _, _, _, qyy, _, _, _, qzz = q9[b].tolist()
            r2 = (qxx * dx * dx)[:, None, None] + (qyy * dy * dy)[None, :, None]
            r2 = r2 + (qzz * dz * dz)[None, None, :]
        else:
            r2 = _quadratic(q9[b].tolist(), dx, dy, dz)
        # (1 - r2)^3 clipped at the support; products, not powers (faster).
        np.subtract(1.0, r2, out=r2)
        np.maximum(r2, 0.0, out=r2)
        k = r2 * r2
        k *= r2
        if not unit[b]:
            k *= float(strength[b])
        return k

    def add(b: int, target: np.ndarray, offset, l0, h) -> None:
        k = kernels.get(b)
        if k is None:
            k = one(b, l0, h)
        a0, a1, a2 = l0[0] - offset[0], l0[1] - offset[1], l0[2] - offset[2]
        s0, s1, s2 = k.shape
        view = target[a0:a0 + s0, a1:a1 + s1, a2:a2 + s2]
        np.add(view, k, out=view)

    return add


#: Balls whose boxes are at most this many samples along every axis are evaluated in
#: batches (see `_ball_adder`).
_BATCH_MAX_SIDE = 17
#: Fewer balls than this in a batch are evaluated one by one (a batch's arrays carry a
#: fourth axis, which costs more than it saves for a handful of balls).
_BATCH_MIN = 3
#: Upper bounds of the box sides (the longest side) that make one batch.
_BATCH_SIDES = (3, 5, 7, 10, 13, _BATCH_MAX_SIDE)


#: Q's six distinct entries (xx, xy, xz, yy, yz, zz), the cross terms doubled.
_QUAD_WEIGHTS = np.array([1.0, 2.0, 2.0, 1.0, 2.0, 1.0])


def _quadric_kernels(grid: Grid, lo: np.ndarray, pad, c32, q32, strength) -> np.ndarray:
    """Kernels of n ellipsoidal balls on boxes of ``pad`` samples from ``lo`` (n, 3),
    shape (n, *pad), float32. Samples past a ball's own box (or the grid) are outside
    its support (0). ``q32`` (n, 6) holds Q's entries as ``_QUAD_WEIGHTS`` weighs them;
    ``strength`` (n,) or None for all 1."""
    m = int(pad.max())
    # sample coordinates as grid.axis computes them, then relative to each centre
    d = (grid.origin[:, None] + grid.voxel * (lo[:, :, None] + np.arange(m))).astype(np.float32)
    d -= c32[:, :, None]
    dx, dy, dz = d[:, 0, :pad[0]], d[:, 1, :pad[1]], d[:, 2, :pad[2]]
    qxx, qxy, qxz, qyy, qyz, qzz = (q32[:, k, None] for k in range(6))
    # as _quadratic, with a leading batch axis
    a2 = (qxx * dx * dx)[:, :, None] + (qxy * dx)[:, :, None] * dy[:, None, :] \
        + (qyy * dy * dy)[:, None, :]
    b2 = (qxz * dx)[:, :, None] + (qyz * dy)[:, None, :]
    r2 = b2[:, :, :, None] * dz[:, None, None, :]
    r2 += a2[:, :, :, None]
    r2 += (qzz * dz * dz)[:, None, None, :]
    # (1 - r2)^3 clipped at the support; products, not powers (faster).
    np.subtract(1.0, r2, out=r2)
    np.maximum(r2, 0.0, out=r2)
    k = r2 * r2
    k *= r2
    if strength is not None:
        k *= strength[:, None, None, None]
    return k


def _quadratic(q, dx, dy, dz):
    """r^2 = d^T Q d on the grid (Q flattened row-major), built from separable pieces."""
    qxx, qxy, qxz, _, qyy, qyz, _, _, qzz = q
    a2 = (qxx * dx * dx)[:, None] + (2 * qxy * dx)[:, None] * dy[None, :] \
        + (qyy * dy * dy)[None, :]
    b2 = (2 * qxz * dx)[:, None] + (2 * qyz * dy)[None, :]
    r2 = b2[:, :, None] * dz[None, None, :]
    r2 += a2[:, :, None]
    r2 += (qzz * dz * dz)[None, None, :]
    return r2


def combine(bodies: Bodies, per_ball) -> np.ndarray:
    """Combine per-ball fields into the body field through the blend graph.

    Parameters
    ----------
    bodies : Bodies
    per_ball : iterable of (ball index, ndarray)
        Each ball's (strength-weighted) kernel values, all of one shape.

    Returns
    -------
    ndarray
        The plain sum when every ball blends; otherwise the maximum over the blend
        cliques of the sum over each clique's groups of the group's field, each group's
        field less CARVE times the positive part of the fields of the groups it is not
        paired with (clipped at 0): a negative (carving) ball adds to no other group.
    """
    if bodies.blends_all:
        total = None
        for _, f in per_ball:
            total = f.copy() if total is None else total + f
        return total
    raw: dict[int, np.ndarray] = {}
    for b, f in per_ball:
        g = int(bodies.ball_group[b])
        raw[g] = f.copy() if g not in raw else raw[g] + f
    far = far_groups(bodies.cliques)
    pos = {h: np.maximum(f, 0.0) for h, f in raw.items()}
    groups = {g: np.maximum(f - CARVE * sum((pos[h] for h in far[g] if h in pos), 0.0), 0.0)
              for g, f in raw.items()}
    total = None
    for clique in bodies.cliques:
        members = [groups[g] for g in clique if g in groups]
        if members:
            s = members[0] if len(members) == 1 else np.sum(members, axis=0)
            total = s if total is None else np.maximum(total, s)
    return total


def _superquadric(m, dx, dy, dz, e):
    """r^2 = (|u0|^e + |u1|^e + |u2|^e)^(2/e) with u = M d."""
    total = None
    for a in range(3):
        u = (m[a, 0] * dx)[:, None, None] + (m[a, 1] * dy)[None, :, None] \
            + (m[a, 2] * dz)[None, None, :]
        term = np.abs(u) ** e
        total = term if total is None else total + term
    return total ** (2.0 / e)


def field_at(bodies: Bodies, points: np.ndarray, balls=None) -> np.ndarray:
    """The field at arbitrary points, every figure at once.

    Parameters
    ----------
    bodies : Bodies
        N placed figures.
    points : ndarray of shape (N, M, 3)
        M points per figure, metres.
    balls : array of int, optional
        Only these metaballs contribute (default: all).

    Returns
    -------
    field : ndarray of shape (N, M), float64
    """
    if balls is None:
        balls = np.arange(bodies.centers.shape[1])

    def per_ball():
        for b in np.asarray(balls).tolist():
            d = points - bodies.centers[:, b, None, :]
            u = d @ np.swapaxes(bodies.local_from_world[:, b], -1, -2)  # (N, M, 3) ball coords
            e = bodies.exponent[:, b]
            r2 = (u * u).sum(-1)
            if np.any(e != 2.0):
                ee = e[:, None, None]
                r2 = np.where(e[:, None] == 2.0, r2,
                              (np.abs(u) ** ee).sum(-1) ** (2.0 / ee[..., 0]))
            yield b, bodies.strength[b] * kernel(r2)

    total = combine(bodies, per_ball())
    return np.zeros(points.shape[:2]) if total is None else total


def ball_kernel(bodies: Bodies, i: int, b: int, points: np.ndarray) -> np.ndarray:
    """Ball ``b``'s own term of figure ``i``'s field at ``points``.

    Parameters
    ----------
    bodies : Bodies
    i, b : int
        Which figure and which of its metaballs.
    points : ndarray of shape (P, 3)
        Metres.

    Returns
    -------
    ndarray of shape (P,), float64
        ``strength * kernel(r^2)``; 0 outside the ball's support.
    """
    u = (points - bodies.centers[i, b]) @ bodies.local_from_world[i, b].T  # ball coordinates
    e = float(bodies.exponent[i, b])
    r2 = (u * u).sum(-1) if e == 2.0 else (np.abs(u) ** e).sum(-1) ** (2.0 / e)
    return bodies.strength[b] * kernel(r2)


def sample_dense(bodies: Bodies, i: int, grid: Grid) -> np.ndarray:
    """Naive reference: every ball over the whole grid in float64 (for tests and benchmarks)."""
    x, y, z = np.meshgrid(*[grid.axis(a).astype(np.float64) for a in range(3)], indexing="ij")
    pts = np.stack([x, y, z], axis=-1)

    def per_ball():
        for b in range(bodies.centers.shape[1]):
            u = (pts - bodies.centers[i, b]) @ bodies.local_from_world[i, b].T
            e = bodies.exponent[i, b]
            r2 = (u * u).sum(axis=-1) if e == 2.0 else \
                (np.abs(u) ** e).sum(axis=-1) ** (2.0 / e)
            yield b, bodies.strength[b] * kernel(r2)

    return combine(bodies, per_ball())
