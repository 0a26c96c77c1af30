"""Marching-cubes meshes of placed bodies (scikit-image), with named resolutions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skimage.measure import marching_cubes

from .body import Bodies, _place
from .field import Grid, ball_boxes, grid_for, sample
from .genes import as_genomes
from .model import Model, default_model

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
    """

    vertices: np.ndarray
    faces: np.ndarray
    normals: np.ndarray

    def __post_init__(self):
        for a in (self.vertices, self.faces, self.normals):
            a.flags.writeable = False

    @property
    def height(self) -> float:
        """Vertical extent in metres."""
        return float(self.vertices[:, 1].max() - self.vertices[:, 1].min())

    def to_trimesh(self):
        """The mesh as a :class:`trimesh.Trimesh` (no processing, normals kept)."""
        import trimesh

        return trimesh.Trimesh(
            vertices=np.array(self.vertices), faces=np.array(self.faces),
            vertex_normals=np.array(self.normals), process=False,
        )


def crossing_mask(inside: np.ndarray, boxes=None) -> np.ndarray:
    """Mask of the cells whose corners straddle the surface, in scikit-image's layout.

    Parameters
    ----------
    inside : ndarray of bool, shape (X, Y, Z)
        Samples inside the surface.
    boxes : pair of int arrays of shape (B, 3), optional
        ``[lo, hi)`` sample boxes outside which nothing is inside (the metaball
        supports); by default the whole grid. Only cells touching a box are tested.

    Returns
    -------
    mask : ndarray of bool, shape (X, Y, Z)
        ``mask[i + 1]`` is set for every crossing cell ``i`` (its corners are
        samples ``i`` to ``i + 1``): scikit-image marches cell ``i`` when
        ``mask[i + 1]`` is set.
    """
    shape = np.array(inside.shape)
    if boxes is None:
        los, his = np.zeros((1, 3), np.intp), shape[None, :]
    else:
        los = np.maximum(boxes[0] - 1, 0)
        his = np.minimum(boxes[1] + 1, shape)
    mask = np.zeros(inside.shape, dtype=bool)
    for lo, hi in zip(los.tolist(), his.tolist(), strict=True):
        a = inside[lo[0]:hi[0], lo[1]:hi[1], lo[2]:hi[2]]
        if min(a.shape) < 2:
            continue
        # any/all of each cell's eight corners, one axis at a time
        any_, all_ = a[:-1] | a[1:], a[:-1] & a[1:]
        any_, all_ = any_[:, :-1] | any_[:, 1:], all_[:, :-1] & all_[:, 1:]
        any_, all_ = any_[:, :, :-1] | any_[:, :, 1:], all_[:, :, :-1] & all_[:, :, 1:]
        any_ &= ~all_
        mask[lo[0] + 1:hi[0], lo[1] + 1:hi[1], lo[2] + 1:hi[2]] |= any_
    return mask


#: Above this many samples the mask is built box by box (fewer cells to test).
_BOXED_MASK_SAMPLES = 2_000_000


def mesh_field(field: np.ndarray, grid: Grid, level: float, boxes=None) -> Mesh:
    """Mesh the ``level`` iso-surface of a field that is larger inside.

    ``boxes`` (see :func:`crossing_mask`) bounds where the field can exceed
    ``level``; the grid must have at least one sample of padding around them.
    """
    inside = field > level
    mask = crossing_mask(inside, boxes if field.size > _BOXED_MASK_SAMPLES else None)
    if not mask.any():
        raise ValueError("the field has no surface at this level")
    verts, faces, normals, _ = marching_cubes(
        field, level=level, spacing=(grid.voxel,) * 3, gradient_direction="ascent", mask=mask,
    )
    verts += grid.origin
    return Mesh(
        vertices=verts.astype(np.float32),
        faces=faces.astype(np.uint32),
        normals=normals.astype(np.float32),
    )


def mesh_bodies(bodies: Bodies, resolution="preview") -> list[Mesh]:
    """Mesh every figure of placed ``bodies``."""
    h = voxel_size(resolution)
    out = []
    for i in range(len(bodies)):
        grid = grid_for(bodies, i, h)
        field = sample(bodies, i, grid)
        out.append(mesh_field(field, grid, bodies.iso_level, ball_boxes(bodies, i, grid)))
    return out


def mesh(genomes, *, resolution="preview", model: Model | None = None):
    """Mesh one genome or a population.

    Parameters
    ----------
    genomes : array_like of shape (96,) or (N, 96)
        Alleles in [0, 1]; anything else raises ``ValueError``/``TypeError``.
    resolution : {"preview", "export"} or float
        Voxel size: "preview" is 1.8 cm, "export" 5 mm, a float is metres.
    model : Model, optional
        Prototype and designer matrices (the shipped ones by default).

    Returns
    -------
    Mesh or list of Mesh
        One mesh for a single genome, a list for a stack.
    """
    arr, single = as_genomes(genomes)
    bodies = _place(arr, default_model() if model is None else model)
    meshes = mesh_bodies(bodies, resolution)
    return meshes[0] if single else meshes
