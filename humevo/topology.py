"""Keep a sampled body one closed surface of genus 0 (no specks, no handles).

The blend graph keeps groups that are not paired apart in the field itself (see
:mod:`humevo.field`), but a grid sees a gap only where a sample falls in it: two fingers
closer than a voxel, or an arm resting on a heavy belly, are inside at neighbouring
samples, and marching cubes joins them into a handle; a fingertip thinner than a voxel
can leave a few inside samples cut off from the body, a speck. The mesher mends both.
Before meshing, `clear_specks` sets outside the small pieces of inside samples around
the thin metaballs (`thin_boxes`). If the mesh is still not one sphere-like piece (its
Euler characteristic is not 2, or it has more than one piece: a speck's +2 can hide a
handle's -2), every inside sample is labelled with the group whose carved field is
largest there (`dominant_groups`), and wherever two neighbouring inside samples (among
the 26 around each) belong to groups that are not paired, the weaker one is set just
outside (`separate`); the figure is meshed again and its specks dropped (`drop_specks`).
Handles can also close within a group or between paired ones (a thumb's tip touching
the palm between samples, an elbow bone touching the forearm twice): the boxes that hold
them are found by the genus of the surface in each (`patch_topology`, `handle_boxes`),
and in them single samples that open a handle without separating anything are set just
outside (`cut_handles`). Only figures that need it pay for the labels and re-meshing.
"""

from __future__ import annotations

from functools import lru_cache

import numpy as np

from .body import Bodies
from .field import Grid, _far_matrix, ball_boxes

#: How far below the iso-level a separating sample is set, as a fraction of the level:
#: just outside, so the surfaces on either side stay where they were but do not join.
GAP = 0.05

#: The 13 offsets that, with their opposites, reach the 26 neighbours of a sample.
_OFFSETS = [(a, b, c) for a in (-1, 0, 1) for b in (-1, 0, 1) for c in (-1, 0, 1)
            if (a, b, c) > (0, 0, 0)]


def is_sphere(verts: np.ndarray, faces: np.ndarray) -> bool:
    """Whether a closed triangle mesh has Euler characteristic 2 (``V - F / 2``)."""
    return len(verts) - len(faces) // 2 == 2


def dominant_groups(parts: dict, shape) -> np.ndarray:
    """Index of the group with the largest carved field at each sample.

    Parameters
    ----------
    parts : dict
        Group -> ``(lo, hi, field)``, each group's carved field in its sample box, as
        `humevo.field.sample` gives them.
    shape : tuple of 3 int
        The grid's shape.

    Returns
    -------
    ndarray of int16
        The blend group (``bodies.ball_group``'s numbering) whose field, less the fields
        of the groups it is not paired with, is largest there; -1 where no group reaches.
    """
    best = np.zeros(shape, dtype=np.float32)
    label = np.full(shape, -1, dtype=np.int16)
    for g, (glo, ghi, part) in parts.items():
        box = tuple(slice(glo[a], ghi[a]) for a in range(3))
        view, lab = best[box], label[box]
        more = part > view
        view[more] = part[more]
        lab[more] = g
    return label


def separate(field: np.ndarray, label: np.ndarray, far: np.ndarray, level: float,
             near: np.ndarray | None = None) -> int:
    """Set just outside, in place, the weaker of every two neighbouring inside samples
    whose groups are not paired (``far[g, h]``); returns how many samples were set.

    ``field`` must be C-contiguous with no inside sample on its faces but the first X
    plane (`humevo.field.grid_for` pads every grid by two samples). ``near``, a mask of
    the grid, may say where such pairs can be (one sample of each pair is in it)."""
    flat, lab = field.reshape(-1), label.reshape(-1)
    where = None if near is None else near.reshape(-1)
    _, ny, nz = field.shape
    low = np.float32(level * (1.0 - GAP))
    n = 0
    for _ in range(4):  # setting a sample outside makes no new pair; a few passes suffice
        ins = np.flatnonzero(flat > level if where is None else (flat > level) & where)
        lab_ins = lab[ins]
        changed = 0
        for a, b, c in _OFFSETS:
            q = ins + (a * ny * nz + b * nz + c)
            cand = np.flatnonzero((lab[q] != lab_ins) & (flat[q] > level))
            if not len(cand):
                continue
            p, q = ins[cand], q[cand]
            gp, gq = lab[p], lab[q]
            hit = (gp >= 0) & (gq >= 0) & (flat[p] > level)
            hit[hit] = far[gp[hit], gq[hit]]
            if not hit.any():
                continue
            p, q = p[hit], q[hit]
            weaker = np.where(flat[p] <= flat[q], p, q)
            flat[weaker] = np.minimum(flat[weaker], low)
            changed += len(weaker)
        n += changed
        if not changed:
            break
    return n


#: A piece of the mesh with fewer vertices than this fraction of the largest piece's is
#: a speck (a fingertip's few samples: 6 to 20 vertices beside a body's thousands).
SPECK = 0.02


def drop_specks(verts, faces, normals):
    """The triangle mesh without its specks: pieces under `SPECK` of the largest."""
    count, piece = _pieces(faces, len(verts))
    if count == 1:
        return verts, faces, normals
    size = np.bincount(piece)
    keep = (size >= SPECK * size.max())[piece]
    if keep.all():
        return verts, faces, normals
    index = (np.cumsum(keep) - 1).astype(faces.dtype)
    return verts[keep], index[faces[keep[faces[:, 0]]]], normals[keep]


def thin_boxes(bodies: Bodies, i: int, grid: Grid, balls=None) -> list:
    """Sample boxes ``(lo, hi)``, one a blend group, around figure ``i``'s thin
    metaballs: those whose thinnest support radius is under a voxel (fingers, toes,
    ears at ``preview``), the only parts that can leave specks. ``balls``: the
    metaballs' sample boxes, `humevo.field.ball_boxes` (computed when not given)."""
    lo, hi = ball_boxes(bodies, i, grid) if balls is None else balls
    # each row of a ball's local_from_world is one of its axes over that support radius
    thinnest = 1.0 / np.linalg.norm(bodies.local_from_world[i], axis=2).max(axis=1)
    thin = np.flatnonzero((thinnest < grid.voxel) & (bodies.strength > 0)
                          & np.all(hi > lo, axis=1))
    if not len(thin):
        return []
    group = np.zeros(len(thin), int) if bodies.ball_group is None \
        else np.asarray(bodies.ball_group)[thin]
    order = np.argsort(group, kind="stable")
    group = group[order]
    first = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])  # each group's first
    glo = np.maximum(np.minimum.reduceat(lo[thin[order]], first) - 2, 0)
    ghi = np.minimum(np.maximum.reduceat(hi[thin[order]], first) + 2, np.array(grid.shape))
    return list(zip(glo.tolist(), ghi.tolist(), strict=True))


@lru_cache(maxsize=1)
def _faces() -> np.ndarray:
    """Face connectivity of samples (scipy.ndimage.label's default, made once: made on
    every call it was a fifth of the call)."""
    from scipy import ndimage

    return ndimage.generate_binary_structure(3, 1)


def clear_specks(field: np.ndarray, boxes, level: float) -> int:
    """Set just outside, in place, the specks of ``field``, and return how many samples
    were set. A speck is a piece of face-connected inside samples that lies in one of
    ``boxes`` without reaching its faces (so it is a piece of the whole grid, too) and
    holds under `SPECK` of all the inside samples."""
    from scipy import ndimage

    n, total = 0, None
    low = np.float32(level * (1.0 - GAP))
    for lo, hi in boxes:
        box = tuple(slice(lo[a], hi[a]) for a in range(3))
        view = field[box]
        pieces, count = ndimage.label(view > level, _faces())
        if count < 2:
            continue
        speck = np.ones(count + 1, bool)
        speck[0] = False
        for face in (pieces[0], pieces[-1], pieces[:, 0], pieces[:, -1], pieces[:, :, 0],
                     pieces[:, :, -1]):
            speck[face] = False  # pieces that reach the box's faces
        if not speck.any():
            continue
        if total is None:
            total = int(np.count_nonzero(field > level))
        speck &= np.bincount(pieces.ravel(), minlength=count + 1) < SPECK * total
        if speck.any():
            mask = speck[pieces]
            view[mask] = np.minimum(view[mask], low)
            n += int(mask.sum())
    return n


def separated_field(bodies: Bodies, field: np.ndarray, parts: dict) -> np.ndarray:
    """A copy of a figure's sampled ``field`` in which groups that are not paired never
    have neighbouring inside samples (see `separate`); ``parts`` as `dominant_groups`."""
    out = field.copy()
    # a sample within float32 reach of the level puts the surface on it, and the several
    # edges through it give coincident vertices: nudge such samples just outside
    level = np.float32(bodies.iso_level)
    out[np.abs(out - level) < 1e-5] = level - np.float32(1e-5)
    if not bodies.blends_all:
        far = _far_matrix(bodies.cliques)
        # a sample of group g beside one of h lies in g's box and within a sample of h's
        keys = list(parts)
        glo = np.array([parts[g][0] for g in keys])
        ghi = np.array([parts[g][1] for g in keys])
        lo = np.maximum(np.maximum(glo[:, None], glo[None]) - 1, 0)
        hi = np.minimum(ghi[:, None], ghi[None]) + 1
        pairs = np.all(lo < hi, axis=-1) & far[np.ix_(keys, keys)]
        near = np.zeros(field.shape, bool)
        for j, k in np.argwhere(np.triu(pairs)).tolist():
            a, z = lo[j, k], hi[j, k]
            near[a[0]:z[0], a[1]:z[1], a[2]:z[2]] = True
        separate(out, dominant_groups(parts, field.shape), far, bodies.iso_level, near)
    return out


def _surface(field: np.ndarray, level: float):
    """Marching cubes' vertex count, faces and unique edges (``a * V + b``, ``a < b``) with
    how many triangles share each; None where ``field`` has no surface."""
    from skimage.measure import marching_cubes

    if min(field.shape) < 2 or not (field.max() > level > field.min()):
        return None
    verts, faces, _, _ = marching_cubes(field, level=level)
    if not len(faces):
        return None
    n = len(verts)
    a, b = faces.ravel(), faces[:, [1, 2, 0]].ravel()
    key = np.minimum(a, b).astype(np.int64) * n + np.maximum(a, b)
    edges, count = np.unique(key, return_counts=True)
    return n, faces, edges, count


def euler(field: np.ndarray, level: float) -> int:
    """Euler characteristic ``V - E + F`` of the ``level`` surface that marching cubes
    makes in ``field`` (a box cut out of a grid: open where it leaves the box); 0 where
    there is none."""
    s = _surface(field, level)
    return 0 if s is None else s[0] - len(s[2]) + len(s[1])


def patch_topology(field: np.ndarray, level: float) -> tuple[int, int, int]:
    """Euler characteristic, pieces and boundary loops of the ``level`` surface that
    marching cubes makes in ``field`` (a box cut out of a grid: the surface is open where
    it leaves the box).

    Returns
    -------
    euler, pieces, loops : int
        ``V - E + F`` of the surface, its connected pieces, and the closed curves of its
        boundary (edges on one triangle only); all 0 where there is no surface.
    """
    s = _surface(field, level)
    if s is None:
        return 0, 0, 0
    n, faces, edges, count = s
    rim = edges[count == 1]
    loops = 0
    if len(rim):
        ends, inverse = np.unique(np.concatenate([rim // n, rim % n]), return_inverse=True)
        loops = _components(inverse[:len(rim)], inverse[len(rim):], len(ends))
    return n - len(edges) + len(faces), pieces(faces, n), loops


def _components(a: np.ndarray, b: np.ndarray, n: int) -> int:
    """Connected components of the graph on ``n`` nodes with edges ``a[k] - b[k]``."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(len(a), np.int8), (a, b)), shape=(n, n)).tocsr()
    return connected_components(graph, directed=False)[0]


def merged(boxes: list) -> list:
    """Boxes ``(lo, hi)``, those that overlap merged into their bounding box (arrays)."""
    # Python ints: a figure has a few dozen boxes at coarse voxels, and a pair's test on
    # 3-element arrays cost more than the rest of its speck search
    out = [(list(map(int, lo)), list(map(int, hi))) for lo, hi in boxes]
    k = 0
    while k < len(out):
        lo, hi = out[k]
        for j in range(k + 1, len(out)):
            jlo, jhi = out[j]
            if max(lo[0], jlo[0]) < min(hi[0], jhi[0]) and max(lo[1], jlo[1]) < min(
                    hi[1], jhi[1]) and max(lo[2], jlo[2]) < min(hi[2], jhi[2]):
                out[k] = ([min(a, b) for a, b in zip(lo, jlo, strict=True)],
                          [max(a, b) for a, b in zip(hi, jhi, strict=True)])
                del out[j]
                break
        else:
            k += 1  # box k overlaps none after it (nor, merged, any before it)
    return [[np.array(lo, np.intp), np.array(hi, np.intp)] for lo, hi in out]


def handle_boxes(bodies: Bodies, field: np.ndarray, boxes, grow: int = 0, *,
                 merge: bool = True) -> list:
    """Of sample ``boxes`` (``(lo, hi)``), grown by ``grow`` samples and (with ``merge``)
    those that then overlap merged, the ones in which a figure's sampled ``field`` has handles, as
    ``(lo, hi, genus)``: the genus of the surface in a box is ``(2 pieces - boundary
    loops - Euler characteristic) / 2``."""
    top, start = np.array(field.shape), _start(bodies)
    grown = [(np.maximum(np.asarray(lo) - grow, start), np.minimum(np.asarray(hi) + grow, top))
             for lo, hi in boxes]
    out = []
    for lo, hi in merged(grown) if merge else grown:
        euler_, n, loops = patch_topology(
            field[tuple(slice(lo[a], hi[a]) for a in range(3))], bodies.iso_level)
        genus = (2 * n - loops - euler_) // 2
        if genus > 0:
            out.append((lo.tolist(), hi.tolist(), genus))
    return out


def _start(bodies: Bodies) -> np.ndarray:
    """The first sample of a box in a figure's grid: a half grid's mirror plane (sample
    plane 1) bounds its boxes, as the cells before it are not meshed."""
    return np.array([1 if bodies.symmetric else 0, 0, 0])


def cut_handles(field: np.ndarray, boxes, level: float, keeps=None) -> int:
    """Set just outside, in place, inside samples of ``field`` that open the handles of
    its surface in ``boxes`` (``(lo, hi, genus)``, as `handle_boxes` gives them: at most
    ``genus`` cuts a box); returns how many were cut.

    In each box the inside samples on the surface (with an outside sample among their 26
    neighbours) are tried weakest first. A sample is cut only if cutting it raises the
    Euler characteristic of the surface by 2 (told from the eight cells around it, the
    only ones whose triangles change) while the surface keeps its pieces: so the cut
    opens a handle and separates nothing. By default the surface in the box must keep its
    pieces and boundary loops (so the handle lies in the box); ``keeps(view)``, given the
    box's view of ``field`` after a cut, decides instead.
    """
    low = np.float32(level * (1.0 - GAP))
    cut = 0
    for lo, hi, genus in boxes:
        view = field[tuple(slice(lo[a], hi[a]) for a in range(3))]
        if min(view.shape) < 3:
            continue
        inside = view > level
        shape = tuple(n - 2 for n in view.shape)
        rim = np.zeros(shape, bool)
        for a, b, c in _OFFSETS:
            for s in (1, -1):
                rim |= ~inside[1 + s * a:1 + s * a + shape[0], 1 + s * b:1 + s * b + shape[1],
                               1 + s * c:1 + s * c + shape[2]]
        at = np.argwhere(inside[1:-1, 1:-1, 1:-1] & rim) + 1
        at = at[np.argsort(view[tuple(at.T)], kind="stable")].tolist()
        if keeps is None:
            before = patch_topology(view, level)[1:]
            keep = lambda v, before=before: patch_topology(v, level)[1:] == before  # noqa: E731
        else:
            keep = keeps
        opened = 0
        for x, y, z in at:
            near = view[x - 1:x + 2, y - 1:y + 2, z - 1:z + 2]
            was, old = euler(near, level), view[x, y, z]
            view[x, y, z] = low
            if euler(near, level) == was + 2 and keep(view):
                opened += 1
                if opened >= genus:
                    break
            else:
                view[x, y, z] = old
        cut += opened
    return cut


def pieces(faces: np.ndarray, n: int) -> int:
    """How many connected pieces a triangle mesh of ``n`` vertices has."""
    return _pieces(faces, n)[0]


def _pieces(faces: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """How many connected pieces a triangle mesh of ``n`` vertices has, and each
    vertex's piece."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    # a graph of triangles and vertices, each triangle's row its three corners: compressed
    # rows as they come, with no sort (and float64 data, which csgraph would convert to)
    m = len(faces)
    indptr = np.full(m + n + 1, 3 * m, np.int32)
    indptr[:m + 1] = np.arange(0, 3 * m + 1, 3, dtype=np.int32)
    indices = faces.ravel().astype(np.int32) + np.int32(m)
    graph = csr_matrix((np.ones(3 * m), indices, indptr), shape=(m + n, m + n))
    count, label = connected_components(graph, directed=True, connection="weak")
    return count, label[m:]
