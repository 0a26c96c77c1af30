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
                "voxel": 0.003, "up_to": 0.006},
               {"name": "left hand", "cut": ["l_elbow", "l_wrist", 0.85], "radius": 0.06,
                "voxel": 0.003, "up_to": 0.006}]

An entry with a ``radius`` (metres) cuts only across a disc of that radius round the
line through the two joints: the region is the part of the body beyond the plane that
meets the plane inside the disc (a hand, but not the thigh it hangs beside, which the
plane may cross too); the rest of the body is kept as it is, wherever it lies.

An entry applies to meshes whose voxel is coarser than its own and at most ``up_to``
(so the 1.8 cm preview is never refined). Where a region's result would not be one
closed piece of genus 0 (a rim that is not one loop, a fine part with a handle or a
speck), the body's own mesh is kept there: refining never costs a figure its topology.
All the regions are cut out of the body's mesh and their fine parts put in in one pass,
so each further region costs its own size, not the body's.
"""

from __future__ import annotations

import numpy as np

from .field import Grid, sample
from .topology import pieces, separated_field

#: Fine samples added round the region's box on every side.
_PAD = 3
#: The coarse mesh's vertices this far (metres) below the cut plane still size the box.
_MARGIN = 0.02
#: Outside sample planes round a fine field that `humevo.topology.separated_field` needs.
_EDGE = 2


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
        radius = spec.get("radius")
        if radius is not None and not (isinstance(radius, (int, float)) and radius > 0):
            raise ValueError(f"detail {name!r}: radius must be a positive number of metres, "
                             f"got {radius!r}")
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


def refined(mesh, bodies, i: int, joint_names, specs: list[dict], *, sphere: bool = True):
    """``mesh`` (figure ``i``) with the region of each of ``specs`` (beyond its plane,
    within its disc where it gives a ``radius``) meshed at the entry's ``voxel`` and
    stitched in, as ``(vertices, faces, normals)``; ``None`` where no region was.

    ``mesh`` is one closed piece of genus 0 (``sphere``), and a region whose stitched
    mesh would not be keeps the body's own mesh. Without ``sphere``, ``mesh`` is any
    closed mesh, and the result is returned only where it is such a piece: the regions
    may hold all of the mesh's handles (fingers that touch between its samples).
    """
    faces = np.asarray(mesh.faces).astype(np.intp)  # bool arrays index fast by intp
    verts = np.asarray(mesh.vertices, dtype=np.float64)
    normals = np.asarray(mesh.normals)
    euler = len(verts) - len(faces) // 2
    if not specs or len(faces) % 2 or (sphere and euler != 2):
        return None
    taken = np.zeros(len(verts), dtype=bool)  # the vertices of the regions found so far
    parts = []
    for spec in specs:
        part = _part(verts, faces, normals, bodies, i, joint_names, spec, taken)
        if part is not None:
            parts.append(part)
            taken |= part[0]
            euler += part[-1]
    if not parts or euler != 2:
        return None
    out = _assemble(verts, faces, normals, parts, taken)
    if not sphere and pieces(out[1], len(out[0])) != 1:
        return None
    return out


def _part(verts, faces, normals, bodies, i, joint_names, spec, taken):
    """One region of `refined`, as ``(region, near, ids, low, fine, strip, euler)``: the
    coarse vertices it replaces, the faces that reach them, those faces' vertices ``ids``,
    the cut of those faces (`_cut`), the fine mesh beyond the plane (`_cut`), the strip
    between the two rims (indices into the low part's vertices, then the fine part's)
    and what it adds to the mesh's Euler characteristic; ``None`` where the fine part is
    not a disc stitched to the body along one rim."""
    from .mesher import mesh_field  # the mesher calls this module

    point, normal = cut_plane(bodies, i, joint_names, spec)
    radius = spec.get("radius")
    d = _height(verts, point, normal)
    region = _region(verts, faces, d, point, normal, radius)
    if region is None or (region & taken).any():
        return None
    near = _corners(region, faces) > 0
    near_faces = np.compress(near, faces, axis=0)  # several times faster than faces[near]
    if (_corners(taken, near_faces) > 0).any():
        return None  # a face between two regions
    box = d > -_MARGIN
    if radius is not None:
        below = np.flatnonzero(box & ~region)
        box[below] = _off_axis(verts[below], point, normal) < radius
    h = float(spec["voxel"])
    inbox = np.compress(box, verts, axis=0)
    start = np.floor(inbox.min(axis=0) / h) - _PAD
    stop = np.ceil(inbox.max(axis=0) / h) + _PAD
    # a region across X = 0 of a symmetric figure: its X >= 0 half, joined to its mirror
    mirror = bodies.symmetric and start[0] < 0 < stop[0]
    if mirror:
        start[0] = -1.0
    grid = Grid(origin=start * h, voxel=h, shape=tuple(int(n) for n in stop - start + 1))
    groups: dict = {}
    field = sample(bodies, i, grid, groups)
    high = _fine_part(mesh_field(field, grid, bodies.iso_level, mirror=mirror),
                      point, normal, radius)
    if high is None:
        # fingers that touch between fine samples make a handle: mesh again with the
        # groups that are not paired kept a sample apart, as the body's own mesher does
        field = _separated(bodies, field, groups)
        high = _fine_part(mesh_field(field, grid, bodies.iso_level, mirror=mirror),
                          point, normal, radius)
    if high is None:
        return None
    ids = np.unique(near_faces)
    low = _cut(verts[ids], np.searchsorted(ids, near_faces), normals[ids], d[ids],
               ~region[ids])
    rim0, rim1 = _rim(low[3]), _rim(high[3])
    if rim0 is None:
        return None
    # the upper rim runs the other way: walk it backwards
    strip = _strip(np.array(rim0), np.array(rim1[::-1]) + len(low[0]),
                   np.concatenate([low[0], high[0]]), normal)
    if strip is None or not _fans(np.concatenate([low[1], high[1] + len(low[0]), strip]),
                                  np.concatenate([rim0, np.array(rim1) + len(low[0])])):
        return None
    # what the region adds to the Euler characteristic (vertices less faces over 2): 0
    # for a disc put in for a disc, 2 for each handle of the body's mesh it takes away
    gain = 2 * ((low[4] < 0).sum() + len(high[0]) - region.sum()) \
        - (len(low[1]) + len(high[1]) + len(strip) - near.sum())
    if gain < 0 or gain % 4:
        return None
    return region, near, ids, low, high, strip, int(gain) // 2


def _fans(faces, centres) -> bool:
    """Whether the faces round each of ``centres`` make one fan, closed all the way
    round: a surface there, not two that touch at the vertex. Rims whose angles round
    the centre do not interleave (a cut that grazes the jaw folds its rim) make a strip
    that shuts the body and the region off from each other: two closed pieces that
    touch at a few rim vertices, which the Euler characteristic does not see."""
    corner = np.isin(faces, centres)
    rows, cols = np.nonzero(corner)
    f = faces[rows]
    centre = f[np.arange(len(rows)), cols]
    # each face (x, y, z) gives its corner x the link edge y -> z (and so on round)
    src = f[np.arange(len(rows)), (cols + 1) % 3]
    dst = f[np.arange(len(rows)), (cols + 2) % 3]
    order = np.argsort(centre, kind="stable")
    centre, src, dst = centre[order], src[order], dst[order]
    bounds = np.flatnonzero(np.diff(centre)) + 1
    for s, d in zip(np.split(src, bounds), np.split(dst, bounds), strict=True):
        step = dict(zip(s.tolist(), d.tolist(), strict=True))
        if len(step) != len(s):
            return False  # a link vertex with two successors
        v, n = int(s[0]), 1
        while step.get(v) != int(s[0]):
            v = step.get(v)
            n += 1
            if v is None or n > len(s):
                return False
        if n != len(s):
            return False  # more than one loop round the vertex
    return True


def _separated(bodies, field, groups):
    """`humevo.topology.separated_field` of a region's fine ``field``, whose box may end
    inside the body (the arm goes on past a hand's box): the field is padded with
    :data:`_EDGE` planes of outside samples on every face for it, and cropped back."""
    level = np.float32(bodies.iso_level)
    padded = np.pad(field, _EDGE, constant_values=min(0.0, float(level) - 1.0))
    shifted = {g: ([a + _EDGE for a in lo], [a + _EDGE for a in hi], part)
               for g, (lo, hi, part) in groups.items()}
    inner = (slice(_EDGE, -_EDGE),) * 3
    return separated_field(bodies, padded, shifted)[inner]


def _fine_part(fine, point, normal, radius):
    """The region of the ``fine`` mesh cut along the plane (`_cut`), or ``None`` unless
    it is one disc closed but for one rim loop, as the coarse region it replaces is."""
    verts = np.asarray(fine.vertices, np.float64)
    faces = np.asarray(fine.faces).astype(np.intp)
    d = _height(verts, point, normal)
    region = _region(verts, faces, d, point, normal, radius)
    if region is None:
        return None
    part = _cut(verts, faces, np.asarray(fine.normals), d, region)
    v, f, _, rim, _ = part
    edges = (3 * len(f) + len(rim)) // 2
    if _rim(rim) is None or len(v) - edges + len(f) != 1 or pieces(f, len(v)) != 1 \
            or not _closed(f, rim):
        return None
    return part


def _assemble(verts, faces, normals, parts, taken):
    """The body's mesh with each part of `_part` in place of its region."""
    kept = ~taken  # every part's region
    near = np.logical_or.reduce([p[1] for p in parts])
    index = np.cumsum(kept) - 1  # old vertex -> its place among the kept ones
    out_v, out_n = [np.compress(kept, verts, axis=0)], [np.compress(kept, normals, axis=0)]
    out_f = [index[np.compress(~near, faces, axis=0)]]
    n = int(kept.sum())
    for _, _, ids, (v, f, fn, _, source), (v1, f1, n1, _, _), strip, _ in parts:
        new = source < 0
        place = np.where(new, n + np.cumsum(new) - 1, index[ids[np.maximum(source, 0)]])
        n += int(new.sum())
        glob = np.concatenate([place, n + np.arange(len(v1))])  # low part, then fine part
        n += len(v1)
        out_v += [v[new], v1]
        out_n += [fn[new], n1]
        out_f += [glob[f], glob[f1 + len(v)], glob[strip]]
    # cast while joining (as astype would, without the float64 copy of the whole mesh)
    return (np.concatenate(out_v, dtype=np.float32),
            np.concatenate(out_f, dtype=np.uint32, casting="unsafe"),
            np.concatenate(out_n, dtype=np.float32))


def _corners(mask, faces):
    """How many of each face's corners ``mask`` holds."""
    m = mask.view(np.uint8)  # bytes add without a cast
    return m[faces[:, 0]] + m[faces[:, 1]] + m[faces[:, 2]]


def _height(verts, point, normal):
    """Signed distance of ``verts`` above the plane, never exactly 0."""
    d = (verts - point) @ normal
    return np.where(np.abs(d) < 1e-9, 1e-9, d)


def _off_axis(verts, point, normal):
    """Distance of ``verts`` from the line through ``point`` along ``normal``."""
    rel = verts - point
    return np.linalg.norm(rel - np.outer(rel @ normal, normal), axis=1)


def _region(verts, faces, d, point, normal, radius):
    """Which vertices the refined region holds: all above the plane without a
    ``radius``; with one, those above it in the pieces (joined by edges above the plane)
    that cross the plane within ``radius`` of the axis. ``None`` where that is no vertex,
    or where such a piece crosses the plane outside the disc too."""
    above = d > 0
    if radius is None:
        return above if above.any() else None
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    faces = np.compress(_corners(above, faces) > 0, faces, axis=0)
    ids = np.flatnonzero(above)
    local = np.cumsum(above) - 1  # a vertex above the plane -> its place in ids
    # The pieces, on a graph of these faces and the vertices above: each face joined to
    # its corners above (its two or three corners above are joined, as its edges join
    # them). Its rows come as they are, with no sort: a third of the time of a graph of
    # the edges (an arm's plane in a-pose has the legs above it).
    corner = above[faces]
    m, n = len(faces), len(ids)
    count = corner.view(np.uint8)
    indptr = np.full(m + n + 1, 0, np.int32)
    np.cumsum(count[:, 0] + count[:, 1] + count[:, 2], out=indptr[1:m + 1])
    indptr[m + 1:] = indptr[m]
    indices = (local[faces[corner]] + m).astype(np.int32)
    graph = csr_matrix((np.ones(len(indices)), indices, indptr), shape=(m + n, m + n))
    label = connected_components(graph, directed=True, connection="weak")[1][m:]
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    up = above[edges]
    cross = edges[up[:, 0] != up[:, 1]]
    top = np.where(above[cross[:, 0]], cross[:, 0], cross[:, 1])
    bottom = np.where(above[cross[:, 0]], cross[:, 1], cross[:, 0])
    t = (d[top] / (d[top] - d[bottom]))[:, None]
    at = verts[top] + t * (verts[bottom] - verts[top])
    inside = _off_axis(at, point, normal) < radius
    crossing = label[local[top]]  # the piece each crossing edge leaves
    touched = np.unique(crossing[inside])
    if len(touched) == 0 or np.isin(crossing[~inside], touched).any():
        return None  # nothing crosses the disc, or the region meets the plane outside it
    region = np.zeros(len(verts), dtype=bool)
    region[ids[np.isin(label, touched)]] = True
    return region


def _cut(verts, faces, normals, d, keep):
    """The ``keep`` vertices of a mesh, its triangles with vertices on both sides split
    where the plane crosses them (``d``: the vertices' signed distances from it; new
    vertices on the plane, normals interpolated), as ``(vertices, faces, normals, rim, source)``:
    ``rim`` holds the cut's edges on the plane, each in the direction its face runs
    along it; and ``source``, each vertex's index in ``verts`` (-1 for the new ones).
    Every edge from a kept vertex to one not kept must cross the plane."""
    n_keep = _corners(keep, faces)
    whole = np.compress(n_keep == 3, faces, axis=0)
    # crossing edges: each gets one new vertex, shared by the two faces on it
    cross = np.compress((n_keep == 1) | (n_keep == 2), faces, axis=0)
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
    # drop the vertices no face uses (the old ones first, then the new ones on the plane)
    used = np.zeros(n + len(new_v), dtype=bool)
    used[faces.ravel()] = True
    remap = np.cumsum(used) - 1
    rim = remap[np.array(rim, dtype=np.int64).reshape(-1, 2)]
    old, new = used[:n], used[n:]
    source = np.concatenate([np.flatnonzero(old), np.full(int(new.sum()), -1)])
    return (np.concatenate([np.compress(old, verts, axis=0), new_v[new]]), remap[faces],
            np.concatenate([np.compress(old, normals, axis=0), new_n[new]]), rim, source)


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


def _strip(a, b, verts, normal):
    """Triangles joining the loops ``a`` and ``b`` (indices into ``verts``, both turning
    the same way round the plane's ``normal``), each step to the next vertex of the
    loop whose angle comes first; ``None`` where the loops turn opposite ways."""
    u = np.cross(normal, [1.0, 0.0, 0.0] if abs(normal[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    w = np.cross(normal, u)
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
    return _walk(a, ta, b, tb)


def _walk(a, ta, b, tb) -> np.ndarray:
    """The strip between two closed loops of vertices ``a`` and ``b`` (each with its
    first vertex again at the end) at growing angles ``ta``, ``tb``: walking both loops
    at once, each step advances the one whose next vertex comes first (``a`` on a tie)."""
    na, nb = len(a) - 1, len(b) - 1
    if np.all(np.diff(ta) >= 0) and np.all(np.diff(tb) >= 0):
        # the walk is a merge of the two sorted sequences: vertex a[i + 1] is reached
        # after the b vertices before it, b[j + 1] after the a vertices up to it
        j = np.searchsorted(tb[1:], ta[1:], side="left")
        i = np.searchsorted(ta[1:], tb[1:], side="right")
        strip = np.empty((na + nb, 3), np.intp)
        strip[np.arange(na) + j] = np.stack([a[1:], a[:-1], b[j]], axis=1)
        strip[np.arange(nb) + i] = np.stack([b[:-1], b[1:], a[i]], axis=1)
        return strip
    strip = []
    i = j = 0
    while i < na or j < nb:
        if j == nb or (i < na and ta[i + 1] <= tb[j + 1]):
            strip.append((a[i + 1], a[i], b[j]))
            i += 1
        else:
            strip.append((b[j], b[j + 1], a[i]))
            j += 1
    return np.array(strip, dtype=np.intp)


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
    a = np.concatenate([faces[:, 0], faces[:, 1], faces[:, 2], rim[:, 1]]).astype(np.int64)
    b = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 0], rim[:, 0]]).astype(np.int64)
    m = int(faces.max()) + 1
    loop = a == b  # a degenerate edge is its own twin (it must be there once)
    if loop.any():
        if len(np.unique(a[loop])) != int(loop.sum()):
            return False
        a, b = a[~loop], b[~loop]
    # one sort, not two: each undirected edge's key doubled, plus 1 for the edge that runs
    # up (a < b); closed and consistently wound, the sorted keys come in pairs 2u, 2u + 1
    key = np.sort((np.minimum(a, b) * m + np.maximum(a, b)) * 2 + (a < b))
    if len(key) % 2:
        return False
    even, odd = key[0::2], key[1::2]
    return bool(np.all(even % 2 == 0) and np.array_equal(odd, even + 1)
                and np.all(even[1:] > odd[:-1]))


__all__ = ["cut_plane", "detail_specs", "refined"]
