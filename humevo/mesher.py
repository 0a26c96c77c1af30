"""Marching-cubes meshes of placed bodies (scikit-image), with named resolutions."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from skimage.measure import marching_cubes

from .body import Bodies, _place
from .field import Grid, grid_for, sample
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


def mesh_field(field: np.ndarray, grid: Grid, level: float) -> Mesh:
    """Mesh the ``level`` iso-surface of a field that is larger inside."""
    inside = field > level
    # Only cells whose corners straddle the level hold surface; march just those.
    any_in = np.zeros(tuple(s - 1 for s in field.shape), dtype=bool)
    all_in = np.ones_like(any_in)
    for di in (0, 1):
        for dj in (0, 1):
            for dk in (0, 1):
                corner = inside[di:di + any_in.shape[0], dj:dj + any_in.shape[1],
                                dk:dk + any_in.shape[2]]
                any_in |= corner
                all_in &= corner
    crossing = any_in & ~all_in
    mask = np.zeros(field.shape, dtype=bool)
    # scikit-image marches cell i when mask[i + 1] is set; set both so either reading works.
    mask[1:, 1:, 1:] = crossing
    mask[:-1, :-1, :-1] |= crossing
    if not crossing.any():
        raise ValueError("the field has no surface at this level")
    verts, faces, normals, _ = marching_cubes(
        field, level=level, spacing=(grid.voxel,) * 3, gradient_direction="ascent",
        allow_degenerate=False, mask=mask,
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
        out.append(mesh_field(sample(bodies, i, grid), grid, bodies.iso_level))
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
