"""Finer detail where it is needed: a region of a figure meshed on a finer grid and
stitched into the body's mesh.

A face at 5 mm voxels is a few samples across an eye; the prototype may ask for a finer
grid round a part of the body (its top-level ``"detail"`` entries). Each entry names a
cut plane across a segment, through the point a fraction ``at`` of the way from one joint
to another, with its normal along them; everything beyond the plane (on the second
joint's side) is meshed again at the entry's ``voxel`` in a box that holds it, and the
two meshes are cut along the plane and joined by a strip of triangles between their
rims::

    "detail": [{"name": "head", "cut": ["vc7", "skullbase", 0.5],
                "voxel": 0.003, "up_to": 0.006}]

An entry applies to meshes whose voxel is coarser than its own and at most ``up_to``
(so the 1.8 cm preview is never refined). Where the result would not be one closed
piece of genus 0 (a rim that is not one loop, a strip that does not close), the body's
own mesh is kept: refining never costs a figure its topology.
"""

from __future__ import annotations

import numpy as np

from .field import Grid, sample
from .topology import pieces

#: Fine samples added round the region's box on every side.
_PAD = 3
#: The coarse mesh's vertices this far (metres) below the cut plane still size the box.
_MARGIN = 0.02


def detail_specs(prototype_data: dict, voxel: float) -> list[dict]:
    """The prototype's ``"detail"`` entries that apply to meshes of ``voxel`` metres.

    Raises ``ValueError`` naming the entry for one without positive ``voxel`` and
    ``up_to`` numbers or without a ``cut`` of two joint names and a fraction.
    """
    specs = prototype_data.get("detail") or []
    if not isinstance(specs, list):
        raise ValueError(f"detail must be a list of entries, got {specs!r}")
    for spec in specs:
        name = spec.get("name", "?") if isinstance(spec, dict) else "?"
        ok = isinstance(spec, dict) and all(
            isinstance(spec.get(k), (int, float)) and spec[k] > 0 for k in ("voxel", "up_to"))
        cut = spec.get("cut") if ok else None
        ok = ok and isinstance(cut, list) and len(cut) == 3 and all(
            isinstance(j, str) for j in cut[:2]) and isinstance(cut[2], (int, float))
        if not ok:
            raise ValueError(f"detail {name!r}: expected voxel and up_to in metres and cut as "
                             f"[joint, joint, fraction], got {spec!r}")
    return [s for s in specs if float(s["voxel"]) < voxel <= float(s["up_to"])]


def cut_plane(bodies, i: int, joint_names, spec: dict) -> tuple[np.ndarray, np.ndarray]:
    """Point and unit normal of ``spec``'s cut plane for figure ``i``."""
    a_name, b_name, at = spec["cut"]
    for joint in (a_name, b_name):
        if joint not in joint_names:
            raise ValueError(f"detail {spec.get('name', '?')!r}: cut joint must be one of "
                             f"{', '.join(joint_names)}, got {joint!r}")
    a = bodies.joints[i, joint_names.index(a_name)]
    b = bodies.joints[i, joint_names.index(b_name)]
    normal = (b - a) / np.linalg.norm(b - a)
    return a + float(at) * (b - a), normal


def refined(mesh, bodies, i: int, joint_names, spec: dict):
    """``mesh`` (figure ``i``) with the region beyond ``spec``'s plane meshed at
    ``spec["voxel"]``, as ``(vertices, faces, normals)``; ``None`` where the stitched
    mesh would not be one closed genus-0 piece."""
    from .mesher import mesh_field  # the mesher calls this module

    point, normal = cut_plane(bodies, i, joint_names, spec)
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    beyond = verts[(verts - point) @ normal > -_MARGIN]
    if len(beyond) == 0:
        return None
    h = float(spec["voxel"])
    start = np.floor(beyond.min(axis=0) / h) - _PAD
    stop = np.ceil(beyond.max(axis=0) / h) + _PAD
    if bodies.symmetric:
        start[0] = -1.0  # the X >= 0 half, joined to its mirror image
    grid = Grid(origin=start * h, voxel=h, shape=tuple(int(n) for n in stop - start + 1))
    fine = mesh_field(sample(bodies, i, grid), grid, bodies.iso_level,
                      mirror=bodies.symmetric)
    low = _cut(verts, np.asarray(mesh.faces), np.asarray(mesh.normals), point, -normal)
    high = _cut(np.asarray(fine.vertices, np.float64), np.asarray(fine.faces),
                np.asarray(fine.normals), point, normal)
    return _stitch(low, high, normal)


def _cut(verts, faces, normals, point, normal):
    """The part of a mesh on the side of the plane that ``normal`` points to, its
    triangles that cross the plane split there (new vertices on the plane, normals
    interpolated), as ``(vertices, faces, normals, rim)``: ``rim`` holds the cut's
    edges on the plane, each in the direction its face runs along it."""
    d = (verts - point) @ normal
    d = np.where(np.abs(d) < 1e-9, 1e-9, d)  # no vertex exactly on the plane
    keep = d > 0
    k = keep[faces]
    n_keep = k.sum(axis=1)
    whole = faces[n_keep == 3]
    # crossing edges: each gets one new vertex, shared by the two faces on it
    cross = faces[(n_keep == 1) | (n_keep == 2)]
    edges = np.concatenate([cross[:, [0, 1]], cross[:, [1, 2]], cross[:, [2, 0]]])
    edges = edges[keep[edges[:, 0]] != keep[edges[:, 1]]]
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    a, b = edges[:, 0], edges[:, 1]
    t = (d[a] / (d[a] - d[b]))[:, None]
    new_v = verts[a] + t * (verts[b] - verts[a])
    new_n = normals[a] + t * (normals[b] - normals[a])
    new_n /= np.maximum(np.linalg.norm(new_n, axis=1, keepdims=True), 1e-12)
    n = len(verts)
    lookup = {(int(p), int(q)): n + j for j, (p, q) in enumerate(edges.tolist())}

    def on(p, q):
        return lookup[(p, q) if p < q else (q, p)]

    tris, rim = [], []
    for f, kf in zip(cross.tolist(), keep[cross].tolist(), strict=True):
        # rotate so that the lone vertex (kept or dropped) comes first; winding stays
        lone = kf.index(True) if sum(kf) == 1 else kf.index(False)
        p, q, r = f[lone:] + f[:lone]
        pq, pr = on(p, q), on(p, r)
        if sum(kf) == 1:
            tris.append((p, pq, pr))
            rim.append((pq, pr))
        else:
            tris += [(pq, q, r), (pq, r, pr)]
            rim.append((pr, pq))
    faces = np.concatenate([whole, np.array(tris, dtype=whole.dtype).reshape(-1, 3)])
    verts = np.concatenate([verts, new_v])
    normals = np.concatenate([normals, new_n])
    # drop the vertices no face uses
    used = np.zeros(len(verts), dtype=bool)
    used[faces.ravel()] = True
    remap = np.cumsum(used) - 1
    rim = remap[np.array(rim, dtype=np.int64).reshape(-1, 2)]
    return verts[used], remap[faces], normals[used], rim


def _rim(edges) -> list[int] | None:
    """The rim edges ``edges`` (each (from, to)) as one loop of vertices; ``None``
    unless they make exactly one loop."""
    if len(edges) < 3 or len(np.unique(edges[:, 0])) != len(edges):
        return None
    step = dict(edges.tolist())
    loop = [int(edges[0, 0])]
    while len(loop) <= len(edges):
        nxt = step.get(loop[-1])
        if nxt is None:
            return None
        if nxt == loop[0]:
            break
        loop.append(nxt)
    return loop if len(loop) == len(edges) else None


def _stitch(low, high, normal):
    """Join the part below the plane and the part above it by a strip between their
    rims; ``None`` unless the result is one closed piece of genus 0."""
    (v0, f0, n0, e0), (v1, f1, n1, e1) = low, high
    rim0, rim1 = _rim(e0), _rim(e1)
    if rim0 is None or rim1 is None:
        return None
    off = len(v0)
    verts = np.concatenate([v0, v1])
    normals = np.concatenate([n0, n1])
    # angles round the rims' centre in the plane
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
    a = np.array(rim0)
    b = np.array(rim1[::-1]) + off  # the upper rim runs the other way: walk it backwards
    centre = verts[np.concatenate([a, b])].mean(axis=0)

    def angles(loop):
        rel = verts[loop] - centre
        return np.unwrap(np.arctan2(rel @ w, rel @ u))

    ta, tb = angles(a), angles(b)
    if (ta[-1] - ta[0]) * (tb[-1] - tb[0]) <= 0:
        return None  # the rims do not turn the same way round the centre
    sign = 1.0 if ta[-1] > ta[0] else -1.0  # walk both so that the angle grows
    a, ta = _from_smallest(a, sign * ta)
    b, tb = _from_smallest(b, sign * tb)
    ta, tb = np.append(ta, 2 * np.pi + ta[0]), np.append(tb, 2 * np.pi + tb[0])
    a, b = np.append(a, a[0]), np.append(b, b[0])
    strip = []
    i = j = 0
    while i < len(a) - 1 or j < len(b) - 1:
        if j == len(b) - 1 or (i < len(a) - 1 and ta[i + 1] <= tb[j + 1]):
            strip.append((a[i + 1], a[i], b[j]))
            i += 1
        else:
            strip.append((b[j], b[j + 1], a[i]))
            j += 1
    faces = np.concatenate([f0, f1 + off, np.array(strip, dtype=np.int64)])
    # The part below is a closed body cut along one loop: one disc, closed but for its rim.
    # The fine part must be one disc too (no speck, no opening beyond the rim): then the
    # strip closes the two into one sphere.
    if len(verts) - len(faces) // 2 != 2 or len(faces) % 2:
        return None
    if pieces(f1, len(v1)) != 1 or not _closed(f1, e1):
        return None
    return (verts.astype(np.float32), faces.astype(np.uint32), normals.astype(np.float32))


def _from_smallest(loop, t):
    """``loop`` started at its smallest angle in [0, 2 pi), and its angles from there,
    made to grow along it (a rim that doubles back a little keeps its order)."""
    k = int(np.argmin(np.mod(t, 2 * np.pi)))
    loop, t = np.roll(loop, -k), np.roll(t, -k)
    t = t - t[0] + np.mod(t[0], 2 * np.pi)
    return loop, np.maximum.accumulate(t) + 1e-9 * np.arange(len(t))


def _closed(faces, rim) -> bool:
    """Whether every directed edge of ``faces`` has its twin once, the ``rim`` edges'
    twins being the strip's: a surface closed but for its rim, consistently wound."""
    directed = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]],
                               rim[:, ::-1]])
    m = int(faces.max()) + 1
    key = np.sort(directed[:, 0] * m + directed[:, 1])
    twin = np.sort(directed[:, 1] * m + directed[:, 0])
    return bool(np.all(np.diff(key) > 0) and np.array_equal(key, twin))


__all__ = ["cut_plane", "detail_specs", "refined"]
