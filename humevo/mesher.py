"""Marching-cubes meshes of placed bodies (scikit-image), with named resolutions."""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np
from skimage.measure import marching_cubes

from . import limits
from .body import Bodies, _place
from .field import Grid, grid_for, sample
from .genes import as_genomes
from .model import Model, resolve_model
from .poses import pose_quaternions
from .refine import detail_specs, refined
from .skinning import Skeleton, skin
from .skinning import rig as _rig
from .topology import (
    clear_specks,
    cut_handles,
    drop_specks,
    handle_boxes,
    is_sphere,
    merged,
    pieces,
    separated_field,
    thin_boxes,
)
from .validation import check_array

#: Named voxel sizes in metres.
RESOLUTIONS: dict[str, float] = {"preview": 0.018, "export": 0.005}


def voxel_size(resolution) -> float:
    """Voxel size in metres for a preset name or a number of metres."""
    if isinstance(resolution, str):
        if resolution in RESOLUTIONS:
            return RESOLUTIONS[resolution]
        try:
            resolution = float(resolution)
        except ValueError:
            raise ValueError(
                f"resolution must be one of {sorted(RESOLUTIONS)} or a voxel size in metres, "
                f"got {resolution!r}"
            ) from None
    if isinstance(resolution, bool) or not isinstance(resolution, (int, float, np.floating)):
        raise TypeError(f"resolution must be a preset name or a float, got {type(resolution)}")
    v = float(resolution)
    if not (0.001 <= v <= 0.1):
        raise ValueError(f"resolution must be between 0.001 and 0.1 metres, got {v}")
    return v


@dataclass(frozen=True, slots=True, eq=False)
class Mesh:
    """A closed triangle mesh in world metres (+Y up, facing +Z).

    Attributes
    ----------
    vertices : ndarray of shape (V, 3), float32
    faces : ndarray of shape (F, 3), uint32, counter-clockwise seen from outside
    normals : ndarray of shape (V, 3), float32, unit, pointing outward
    skeleton : Skeleton or None
        With ``mesh(..., rig=True)``: the joints, bound in the pose of the vertices.
    joints : ndarray of shape (V, 4), uint16, or None
        The four joints that move each vertex (indices into ``skeleton.names``).
    weights : ndarray of shape (V, 4), float32, or None
        Their skin weights; each row sums to 1.
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray
    skeleton: Skeleton | None = None
    joints: np.ndarray | None = None
    weights: np.ndarray | None = None

    def __post_init__(self):
        for a in (self.vertices, self.faces, self.normals, self.joints, self.weights):
            if a is not None:
                a.flags.writeable = False

    @property
    def rigged(self) -> bool:
        """Whether the mesh carries a skeleton and skin weights."""
        return self.skeleton is not None

    @property
    def height(self) -> float:
        """Vertical extent in metres."""
        return float(self.vertices[:, 1].max() - self.vertices[:, 1].min())

    def posed(self, world_from_joint) -> Mesh:
        """This rigged mesh moved by its skin to new joint transforms (no rig carried).

        Parameters
        ----------
        world_from_joint : ndarray of shape (J, 4, 4)
            E.g. ``mesh.skeleton.posed(rotations)`` or a walk frame,
            ``clip.world_from_joint(mesh.skeleton, k)``.
        """
        if not self.rigged:
            raise ValueError("posed needs a rigged mesh (mesh(..., rig=True))")
        world = check_array(world_from_joint, "world_from_joint", (len(self.skeleton), 4, 4))
        verts, normals = skin(self.vertices, self.joints, self.weights,
                              self.skeleton.world_from_joint(), world, self.normals)
        return Mesh(vertices=verts.astype(np.float32), faces=self.faces,
                    normals=normals.astype(np.float32))

    def simplified(self, fraction: float) -> Mesh:
        """A lighter copy with about ``fraction`` of the triangles (quadric decimation).

        The shape stays closed and consistently wound; normals are recomputed
        (area-weighted). A rig is not carried over (mesh again with ``rig=True``).
        Uses the ``fast-simplification`` package (installed with the ``notebook``
        extra, where the widget draws simplified previews).

        Parameters
        ----------
        fraction : float
            In (0, 1]; 1 returns this mesh.
        """
        if isinstance(fraction, bool) or not isinstance(fraction, (int, float, np.floating)) \
                or not 0.0 < fraction <= 1.0:
            raise ValueError(f"fraction must be a number in (0, 1], got {fraction!r}")
        if fraction == 1.0:
            return self
        try:
            import fast_simplification
        except ImportError:
            raise ImportError(
                "Mesh.simplified needs the fast-simplification package: "
                "pip install 'humevo[notebook]' or pip install fast-simplification"
            ) from None
        verts, faces = fast_simplification.simplify(
            self.vertices, self.faces, target_reduction=1.0 - float(fraction))
        verts = verts.astype(np.float32)
        faces = faces.astype(np.uint32)
        return Mesh(vertices=verts, faces=faces, normals=_vertex_normals(verts, faces))

    def to_trimesh(self):
        """The mesh as a :class:`trimesh.Trimesh` (no processing, normals kept)."""
        import trimesh

        return trimesh.Trimesh(
            vertices=np.array(self.vertices), faces=np.array(self.faces),
            vertex_normals=np.array(self.normals), process=False,
        )


def _vertex_normals(verts: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Unit vertex normals, the area-weighted sum of the adjacent faces' normals."""
    tri = verts[faces].astype(np.float64)
    face_normals = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])  # length = 2 area
    normals = np.empty((len(verts), 3))
    corners = faces.ravel()
    for a in range(3):
        normals[:, a] = np.bincount(corners, weights=np.repeat(face_normals[:, a], 3),
                                    minlength=len(verts))
    normals /= np.maximum(np.linalg.norm(normals, axis=1, keepdims=True), 1e-30)
    return normals.astype(np.float32)


def crossing_mask(inside: np.ndarray) -> np.ndarray:
    """Mask of the cells whose corners straddle the surface, in scikit-image's layout.

    Each cell's inside corners are counted by adding the flat array to itself shifted by
    one step along each axis (as uint8, so every operation runs over contiguous bytes); a
    cell crosses when it has between 1 and 7. What wraps round at the grid's far faces
    lands in cells past the last one, which are dropped. Over the whole grid at once this
    is faster than box by box around the metaballs, even at export resolution where their
    boxes overlap (measured 12 vs 37 ms on a detailed figure), and counting takes half the
    time of or-ing and and-ing the corners (3.7 -> 1.8 ms on the detailed default's half
    grid at export).

    Parameters
    ----------
    inside : ndarray of bool, shape (X, Y, Z)
        Samples inside the surface.

    Returns
    -------
    mask : ndarray of bool, shape (X, Y, Z)
        ``mask[i + 1]`` is set for every crossing cell ``i`` (its corners are
        samples ``i`` to ``i + 1``): scikit-image marches cell ``i`` when
        ``mask[i + 1]`` is set.
    """
    X, Y, Z = inside.shape
    if min(inside.shape) < 2:
        return np.zeros(inside.shape, dtype=bool)
    count = np.ascontiguousarray(inside).reshape(-1).view(np.uint8).copy()
    for step in (Y * Z, Z, 1):  # x, then y, then z neighbours
        np.add(count[:-step], count[step:], out=count[:-step])
    # cell i's count goes to mask[i + 1], one step (Y Z + Z + 1) along the flat array;
    # the cells that wrapped round land in the planes mask[0], mask[:, 0], mask[:, :, 0]
    mask = np.empty(inside.shape, dtype=bool)
    flat = mask.reshape(-1)
    shift = Y * Z + Z + 1
    flat[:shift] = False
    count -= 1  # 0 inside corners wraps to 255
    np.less(count[:len(flat) - shift], 7, out=flat[shift:])
    mask[:, 0] = False
    mask[:, :, 0] = False
    return mask


def mesh_field(field: np.ndarray, grid: Grid, level: float, *, mirror: bool = False) -> Mesh:
    """Mesh the ``level`` iso-surface of a field that is larger inside.

    Parameters
    ----------
    field : ndarray of shape (X, Y, Z), float32
    grid : Grid
        Where the samples sit.
    level : float
    mirror : bool
        The grid is the X >= 0 half of a figure symmetric across X = 0, starting one
        sample plane before X = 0 (``grid_for(..., half=True)``): mesh that half and
        join it to its mirror image along X = 0.
    """
    verts, faces, normals = _march(field, grid, level, mirror)
    if mirror:
        verts, faces, normals = _join_mirror(verts, faces, normals)
    return Mesh(vertices=verts, faces=faces, normals=normals)


def _march(field: np.ndarray, grid: Grid, level: float, mirror: bool):
    """Vertices (metres), faces and normals of `mesh_field`, of the half alone when
    ``mirror``."""
    inside = field > level
    mask = crossing_mask(inside)
    if mirror:
        if grid.origin[0] != -grid.voxel:
            raise ValueError("a mirrored grid must start one voxel before X = 0")
        mask[1] = False  # cells between X = -voxel and 0 belong to the other half
    if not mask.any():
        raise ValueError("the field has no surface at this level")
    verts, faces, normals, _ = marching_cubes(
        field, level=level, gradient_direction="ascent", mask=mask,
    )
    # Index units to metres: samples sit at integer multiples of the voxel size.
    start = np.rint(grid.origin / grid.voxel)
    verts = ((verts + start) * grid.voxel).astype(np.float32)
    faces = faces.astype(np.uint32)
    normals = normals.astype(np.float32)
    return verts, faces, normals


def _one_sphere(verts: np.ndarray, faces: np.ndarray, mirror: bool) -> bool:
    """Whether `_march`'s mesh (joined to its mirror image when ``mirror``) is one closed
    piece of genus 0: Euler characteristic 2, and one piece. A half's pieces that do not
    reach the mirror plane are doubled by the mirror, so the half must be one piece that
    reaches it; counting on the half costs half as much."""
    if not mirror:
        return is_sphere(verts, faces) and pieces(faces, len(verts)) == 1
    on_plane = int(np.count_nonzero(verts[:, 0] == 0.0))
    # the whole: 2 V - (plane vertices, shared) vertices and 2 F faces
    return on_plane > 0 and 2 * len(verts) - on_plane - len(faces) == 2 \
        and pieces(faces, len(verts)) == 1


def _join_mirror(verts, faces, normals):
    """Join a half mesh (X >= 0, open along X = 0) to its mirror image across X = 0.

    Vertices on the mirror plane have X exactly 0 (they lie on grid edges in the
    sample plane X = 0) and are shared by both halves, so the result is closed.
    """
    on_plane = verts[:, 0] == 0.0
    off = np.flatnonzero(~on_plane)
    n, m = len(verts), len(off)
    image = np.arange(n, dtype=np.uint32)
    image[off] = n + np.arange(m, dtype=np.uint32)
    flip = np.array([-1.0, 1.0, 1.0], np.float32)
    all_verts = np.empty((n + m, 3), np.float32)
    all_verts[:n] = verts
    np.multiply(verts[off], flip, out=all_verts[n:])
    all_normals = np.empty((n + m, 3), np.float32)
    all_normals[:n] = normals
    plane = np.flatnonzero(on_plane)
    if len(plane):
        on = normals[plane]
        on[:, 0] = 0.0  # exact by symmetry
        on /= np.linalg.norm(on, axis=1, keepdims=True)
        all_normals[plane] = on
    np.multiply(normals[off], flip, out=all_normals[n:])
    all_faces = np.empty((2 * len(faces), 3), np.uint32)
    all_faces[:len(faces)] = faces
    all_faces[len(faces):] = image[faces[:, ::-1]]  # a reflection flips handedness
    return all_verts, all_faces, all_normals


def _bind(m: Mesh, bodies: Bodies, i: int, model: Model, rest: Bodies | None) -> Mesh:
    """``m`` (figure ``i`` of ``bodies``) with its skeleton and skin weights."""
    skel, joints, weights = _rig(bodies, i, m.vertices, model, rest)
    return Mesh(vertices=m.vertices, faces=m.faces, normals=m.normals, skeleton=skel,
                joints=joints, weights=weights)


def mesh_bodies(bodies: Bodies, resolution="preview", model: Model | None = None) -> list[Mesh]:
    """Mesh every figure of placed ``bodies`` (one half and its mirror when symmetric).

    Every figure's grid is checked against `humevo.limits.MAX_GRID_SAMPLES` before the
    first one is sampled: a resolution too fine for the memory is a ``ValueError``.
    With the ``model`` the bodies were placed from, the regions its prototype asks to
    be meshed finer at this resolution (:mod:`humevo.refine`) are.
    """
    h = voxel_size(resolution)
    grids = [grid_for(bodies, i, h, half=bodies.symmetric) for i in range(len(bodies))]
    for grid in grids:
        limits.check_grid(grid.shape, h)
    details = [] if model is None else detail_specs(model.prototype_data, h)
    out = []
    for i, grid in enumerate(grids):
        parts: dict = {}
        field = sample(bodies, i, grid, parts)
        done: list = []
        first = None if not details else partial(
            _refine_first, bodies=bodies, i=i, model=model, details=details, done=done)
        m = mesh_figure(bodies, i, grid, field, parts, first=first)
        if details and not done:
            finer = refined(m, bodies, i, model.joint_names, details)
            if finer is not None:
                m = Mesh(*finer)
        out.append(m)
    return out


def _refine_first(m, *, bodies, i, model, details, done):
    """`refined` on a first mesh that is not one sphere: the regions meshed finer may
    hold all of its handles (fingers that touch between samples). ``done`` gets an
    entry where it worked."""
    finer = refined(m, bodies, i, model.joint_names, details, sphere=False)
    if finer is None:
        return None
    done.append(True)
    return Mesh(*finer)


def mesh_figure(bodies: Bodies, i: int, grid: Grid, field: np.ndarray, parts: dict,
                first=None) -> Mesh:
    """Mesh figure ``i``'s sampled ``field`` as one closed body (see :mod:`humevo.topology`).

    Specks around its thin metaballs are set outside ``field`` (in place) before meshing;
    a mesh that is still not one sphere-like piece is meshed again with the groups that
    are not paired kept a sample apart (``parts``: the carved group fields that
    `humevo.field.sample` gives), and its specks dropped; handles left then (a thumb
    that touches the palm between samples) are cut where the thin metaballs are. A
    first mesh that is not one sphere is given to ``first`` (a function of a `Mesh`)
    before that: what it returns, unless None, is the result.
    """
    thin = thin_boxes(bodies, i, grid)
    # a piece that reaches none of the faces of the merged boxes (a hand's, not only a
    # finger's) is a piece of the whole grid as well: fewer boxes, and no speck missed
    clear_specks(field, merged(thin), bodies.iso_level)
    v, f, n = _march(field, grid, bodies.iso_level, bodies.symmetric)
    sphere = _one_sphere(v, f, bodies.symmetric)
    if sphere or first is not None:
        whole = Mesh(*(_join_mirror(v, f, n) if bodies.symmetric else (v, f, n)))
        if sphere:
            return whole
        m = first(whole)
        if m is not None:
            return m
    mended = separated_field(bodies, field, parts)
    m = mesh_field(mended, grid, bodies.iso_level, mirror=bodies.symmetric)
    v, f, n = drop_specks(m.vertices, m.faces, m.normals)
    handles = (2 - (len(v) - len(f) // 2)) // 2
    if handles > 0:
        v, f, n = _cut_handles(bodies, mended, thin, parts, grid, (v, f, n), handles)
    return Mesh(vertices=v, faces=f, normals=n)


#: How far (samples) the boxes around thin metaballs are grown, in turn, to find the
#: handles left: a thumb's loop can run through the palm beyond its own box.
_GROW = (0, 3, 6)


def _cut_handles(bodies, mended, thin, parts, grid, mesh, handles):
    """``mesh`` (of ``mended``) with its ``handles`` handles cut (see
    `humevo.topology.cut_handles`): in the boxes around the thin metaballs (``thin``,
    as `humevo.topology.thin_boxes` gives them), grown in turn by `_GROW`, then in each
    blend group's box (``parts``: an elbow bone that touches the forearm twice), until
    none is left."""
    level, mirror = bodies.iso_level, bodies.symmetric
    v, f, n = mesh
    groups = [(lo, hi) for lo, hi, _ in parts.values()]
    for boxes, grow in [(thin, g) for g in _GROW] + [(groups, 1)]:
        found = handle_boxes(bodies, mended, boxes, grow, merge=boxes is thin)
        # smallest first: the box that holds a handle most tightly has the fewest samples
        found.sort(key=lambda box: np.prod(np.subtract(box[1], box[0])))
        for box in found:
            if cut_handles(mended, [box], level):
                m = mesh_field(mended, grid, level, mirror=mirror)
                v, f, n = drop_specks(m.vertices, m.faces, m.normals)
                handles = (2 - (len(v) - len(f) // 2)) // 2
                if handles <= 0:
                    return v, f, n
    return v, f, n


def mesh(genomes, *, resolution="preview", model: Model | None = None, prototype=None,
         pose=None, rig: bool = False):
    """Mesh one genome or a population.

    Parameters
    ----------
    genomes : array_like of shape (96,) or (N, 96)
        Alleles in [0, 1]; anything else raises ``ValueError``/``TypeError``.
    resolution : {"preview", "export"} or float
        Voxel size: "preview" is 1.8 cm, "export" 5 mm, a float is metres.
    model : Model, optional
        Prototype and designer matrices; by default the shipped prototype ``prototype``.
    prototype : str, optional
        One of :data:`humevo.PROTOTYPES` (default :data:`humevo.model.DEFAULT_PROTOTYPE`);
        not with ``model``.
    pose : str or mapping, optional
        A name in :data:`humevo.POSES` (``"rest"``, ``"a-pose"``, ``"relaxed"``, ...) or a
        mapping of joint name to rotation (:mod:`humevo.poses`); None is the rest pose.
    rig : bool
        Also bind each mesh to its skeleton: the meshes then carry ``skeleton``,
        ``joints`` and ``weights`` (skin weights from the field, see
        :mod:`humevo.skinning`), and :func:`humevo.export_mesh` writes a skinned GLB.

    Returns
    -------
    Mesh or list of Mesh
        One mesh for a single genome, a list for a stack.
    """
    if not isinstance(rig, bool):
        raise TypeError(f"rig must be True or False, got {rig!r}")
    arr, single = as_genomes(genomes)
    model = resolve_model(model, prototype)
    bodies = _place(arr, model, pose_quaternions(pose, model))
    meshes = mesh_bodies(bodies, resolution, model)
    if rig:
        # The rig turns joints from the rest pose; the mesh is bound in the pose it has.
        rest = _place(arr, model) if pose is not None else None
        meshes = [_bind(m, bodies, i, model, rest) for i, m in enumerate(meshes)]
    return meshes[0] if single else meshes
