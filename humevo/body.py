"""From genomes to placed metaballs: segment scales and hierarchical transforms (eqs. 1-2)."""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .equations import (
    deformation_attributes,
    effective_genes,
    part_primaries,
    part_scales,
    posture_angles,
    segment_scale,
)
from .genes import DIMENSIONS, LAYER_SLICES, PARTS, SEGMENTS, as_genomes
from .model import Model, resolve_model
from .poses import is_symmetric, pose_quaternions, quat_to_matrix

_SEG_SLICE = LAYER_SLICES["segment"]
_PART_SLICE = LAYER_SLICES["part"]


@dataclass(frozen=True, slots=True, eq=False)
class Bodies:
    """Placed bodies of a population: every array has a leading population axis N.

    Attributes
    ----------
    joints : ndarray of shape (N, S, 3)
        World position of each segment's joint (pivot), metres.
    world_from_segment : ndarray of shape (N, S, 3, 3)
        Rotation of each segment's frame.
    segment_scale : ndarray of shape (N, S, 3)
        Scale of each segment along its local x, y, z.
    centers : ndarray of shape (N, B, 3)
        Metaball centres.
    local_from_world : ndarray of shape (N, B, 3, 3)
        Maps ``x - center`` to the ball's unit-support coordinates.
    half_extent : ndarray of shape (N, B, 3)
        Half size of each ball's axis-aligned support box.
    exponent : ndarray of shape (N, B)
        Superellipsoid exponent (2 is an ellipsoid).
    strength : ndarray of shape (B,)
    iso_level : float
    symmetric : bool
        Every figure mirrors exactly across X = 0 (the mesher then meshes one half).
    ball_group : ndarray of shape (B,), int, optional
        Blend group of each metaball (see :mod:`humevo.model`, blend graph).
    cliques : tuple of tuple of int
        Maximal cliques of the blend graph over groups; the field is the maximum over
        cliques of each clique's summed field. Empty or one clique: every ball blends.
    """

    joints: np.ndarray
    world_from_segment: np.ndarray
    segment_scale: np.ndarray
    centers: np.ndarray
    local_from_world: np.ndarray
    half_extent: np.ndarray
    exponent: np.ndarray
    strength: np.ndarray
    iso_level: float
    symmetric: bool = False
    ball_group: np.ndarray | None = None
    cliques: tuple[tuple[int, ...], ...] = ()

    @property
    def blends_all(self) -> bool:
        """Whether every ball blends with every other (a plain sum of all balls)."""
        return len(self.cliques) <= 1 or self.ball_group is None

    def __len__(self) -> int:
        return self.centers.shape[0]


def _rot_x(angle_rad: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle_rad), np.sin(angle_rad)
    out = np.zeros(angle_rad.shape + (3, 3))
    out[..., 0, 0] = 1.0
    out[..., 1, 1] = c
    out[..., 1, 2] = -s
    out[..., 2, 1] = s
    out[..., 2, 2] = c
    return out


def _rot_xyz(pitch_rad: np.ndarray, yaw_rad: np.ndarray, roll_rad: np.ndarray) -> np.ndarray:
    """R_z(roll) R_y(yaw) R_x(pitch), the order of a ball's ``rotation_deg``."""
    cy, sy = np.cos(yaw_rad), np.sin(yaw_rad)
    ry = np.zeros(yaw_rad.shape + (3, 3))
    ry[..., 0, 0] = cy
    ry[..., 0, 2] = sy
    ry[..., 1, 1] = 1.0
    ry[..., 2, 0] = -sy
    ry[..., 2, 2] = cy
    cz, sz = np.cos(roll_rad), np.sin(roll_rad)
    rz = np.zeros(roll_rad.shape + (3, 3))
    rz[..., 0, 0] = cz
    rz[..., 0, 1] = -sz
    rz[..., 1, 0] = sz
    rz[..., 1, 1] = cz
    rz[..., 2, 2] = 1.0
    return rz @ ry @ _rot_x(pitch_rad)


def segment_scales(low: np.ndarray, model: Model) -> np.ndarray:
    """Scale of every segment along its local x, y, z axes, shape (N, S, 3).

    Combines segment sizing (eqs. 3-4) and part sizing (eqs. 5-8) on the
    effective lower-level genes ``low`` of shape (N, 91).
    """
    n = low.shape[0]
    seg = low[:, _SEG_SLICE].reshape(n, len(SEGMENTS), len(DIMENSIONS))
    p_l, p_w, p_d, p_t, p_s = (seg[..., i] for i in range(5))
    wld = segment_scale(p_w, p_l, p_d, p_t, p_s, model.segment_s_max)  # (N, 12, 3)
    part = low[:, _PART_SLICE].reshape(n, len(PARTS), len(DIMENSIONS))
    q_l, q_w, q_d, q_t, q_s = (part[..., i] for i in range(5))
    prim = part_primaries(q_w, q_l, q_d, q_t, q_s)  # (N, 5, 3)
    b = part_scales(prim, model.part_mask, model.part_s_max)  # (N, S, 3)
    wld_all = wld[:, model.segment_gene] * b  # (N, S, 3) in (width, length, depth)
    # Reorder (width, length, depth) to each segment's local (x, y, z) (paper 2.2 axes).
    out = np.empty_like(wld_all)
    rows = np.arange(model.n_segments)
    for k in range(3):
        out[:, rows, model.axis_of[:, k]] = wld_all[:, :, k]
    return out


#: Eq. (11)'s scale attributes of the chest pair: each is the default plus one offset per
#: deformation gene, and the offsets of two genes at 0 may add up past zero (the detailed
#: designer's size and depth genes both thin the chest's depth: 1 - 0.6 - 0.4 = 0, a ball
#: flattened to nothing, whose map has no inverse). A scale stays at or above this.
MIN_CHEST_SCALE = 0.2
_CHEST_SCALES = ("radius_scale", "width_scale", "depth_scale")


def place(genomes, model: Model | None = None, *, prototype=None, pose=None) -> Bodies:
    """Place every metaball of every genome in world space.

    Parameters
    ----------
    genomes : array_like of shape (96,) or (N, 96)
        Alleles in [0, 1].
    model : Model, optional
        Prototype and designer matrices; by default the shipped prototype ``prototype``.
    prototype : str, optional
        One of :data:`humevo.PROTOTYPES` (default: the default prototype); not with
        ``model``.
    pose : str or mapping, optional
        A name in :data:`humevo.POSES` or a mapping of joint name to rotation (see
        :mod:`humevo.poses`); None is the prototype's rest pose. Posture genes apply on top.

    Returns
    -------
    Bodies
        With N = 1 for a single genome. The figure stands on y = 0.
    """
    arr, _ = as_genomes(genomes)
    model = resolve_model(model, prototype)
    return _place(arr, model, pose_quaternions(pose, model))


def _keeps_symmetry(pose: np.ndarray, model: Model) -> bool:
    """`humevo.poses.is_symmetric` of joint quaternions ``pose``, remembered for each pose
    and model (every figure placed in a pose asks again)."""
    q = np.ascontiguousarray(pose, dtype=np.float64)
    return _symmetric_pose(q.tobytes(), q.shape, model)


@lru_cache(maxsize=256)  # Model compares by identity
def _symmetric_pose(data: bytes, shape: tuple, model: Model) -> bool:
    return is_symmetric(np.frombuffer(data).reshape(shape), model)


def _place(genomes: np.ndarray, model: Model, pose: np.ndarray | None = None) -> Bodies:
    """Place ``genomes`` (N, 96); ``pose`` is (S, 4) joint quaternions or None (rest)."""
    n = genomes.shape[0]
    low = effective_genes(genomes, model)  # eq. (12)
    scale = segment_scales(low, model)
    post = low[:, LAYER_SLICES["posture"]]
    angles_j = np.radians(
        posture_angles(post, model.posture_default, model.posture_min, model.posture_max)
    )  # eq. (9), (N, J)
    angle = np.where(model.posture_joint >= 0, angles_j[:, np.maximum(model.posture_joint, 0)], 0.0)
    rot_joint = _rot_x(angle)  # (N, S, 3, 3): eq. (9)'s turn about the joint's X axis
    symmetric = model.is_symmetric
    if pose is not None:
        rot_joint = quat_to_matrix(pose)[None] @ rot_joint  # R of eq. (1): pose, then posture
        symmetric = symmetric and _keeps_symmetry(pose, model)

    S = model.n_segments
    rot = np.empty((n, S, 3, 3))
    origin = np.empty((n, S, 3))
    parents = model.segment_parent
    rest = model.joint_rest
    for s in range(S):  # topological order: parents first; eq. (1) composed in one pass
        p = parents[s]
        if p < 0:
            origin[:, s] = rest[s]
            rot[:, s] = rot_joint[:, s]
        else:
            # eq. (2): the pivot translation is the default one times the parent's scale.
            pivot = scale[:, p] * (rest[s] - rest[p])
            origin[:, s] = origin[:, p] + np.einsum("nij,nj->ni", rot[:, p], pivot)
            rot[:, s] = rot[:, p] @ rot_joint[:, s]

    seg = model.ball_segment
    offset = scale[:, seg] * (model.ball_center - rest[seg])  # T_O scaled with the segment
    centers = origin[:, seg] + np.einsum("nbij,nbj->nbi", rot[:, seg], offset)
    # world_from_ball linear map: R_segment . S_segment . R_ball . diag(support radii)
    support = model.ball_radii * model.support_factor[:, None]  # (B, 3)
    shape = np.broadcast_to(support, (n,) + support.shape).copy()
    ball_rot = np.broadcast_to(model.ball_rotation, (n,) + model.ball_rotation.shape).copy()
    exponent = np.broadcast_to(model.ball_exponent, (n, model.n_balls)).copy()

    # Chest deformation, eq. (11): attributes of the mirrored chest pair. Sizes scale the
    # ball's own axes (width x, depth z); moves and turns are in the segment's frame, and
    # those across the body (out_m, yaw_deg, roll_deg) mirror for the right ball.
    attrs = deformation_attributes(
        low[:, LAYER_SLICES["deformation"]], model.chest_default, model.chest_weight,
        model.chest_min, model.chest_max,
    )
    a = dict(zip(model.chest_attributes, np.moveaxis(attrs, -1, 0), strict=True))
    for name in _CHEST_SCALES:  # several genes' offsets may add up past zero
        if name in a:
            a[name] = np.maximum(a[name], MIN_CHEST_SCALE)
    ones = np.ones(n)
    for side, b in zip((1.0, -1.0), model.chest_balls, strict=True):
        shape[:, b] *= a.get("radius_scale", ones)[:, None]
        shape[:, b, 0] *= a.get("width_scale", ones)
        shape[:, b, 2] *= a.get("depth_scale", ones)
        zero = np.zeros(n)
        local = np.stack([side * a.get("out_m", zero), -a.get("drop_m", zero),
                          a.get("forward_m", zero)], -1)
        centers[:, b] += np.einsum("nij,nj->ni", rot[:, seg[b]], scale[:, seg[b]] * local)
        yaw = np.radians(side * a.get("yaw_deg", zero))
        roll = np.radians(side * a.get("roll_deg", zero))
        pitch = np.radians(a.get("pitch_deg", zero))
        ball_rot[:, b] = _rot_xyz(pitch, yaw, roll) @ ball_rot[:, b]
        exponent[:, b] = a.get("exponent", 2.0 * ones)

    world_from_ball = (
        rot[:, seg] * scale[:, seg, None, :]
    ) @ (ball_rot * shape[:, :, None, :])  # (N, B, 3, 3)
    local_from_world = np.linalg.inv(world_from_ball)
    # Support box: a unit ball (exponent <= 2) or unit cube (exponent > 2) mapped to world.
    sphere = np.sqrt(np.einsum("nbij,nbij->nbi", world_from_ball, world_from_ball))
    cube = np.abs(world_from_ball).sum(axis=-1)
    half_extent = np.where((exponent > 2.0)[..., None], cube, sphere)

    # Stand on the ground: the lowest visible point of the foot balls at y = 0.
    visible = half_extent[..., 1] / model.support_factor
    ground = (centers[..., 1] - visible).min(axis=1)
    lift = np.array([0.0, 1.0, 0.0]) * ground[:, None]
    centers = centers - lift[:, None, :]
    origin = origin - lift[:, None, :]
    return Bodies(
        joints=origin,
        world_from_segment=rot,
        segment_scale=scale,
        centers=centers,
        local_from_world=local_from_world,
        half_extent=half_extent,
        exponent=exponent,
        strength=np.asarray(model.ball_strength),
        iso_level=model.iso_level,
        symmetric=symmetric,
        ball_group=np.asarray(model.ball_group),
        cliques=model.blend_cliques,
    )


__all__ = ["Bodies", "place", "segment_scales"]
