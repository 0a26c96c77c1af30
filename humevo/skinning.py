"""Skin weights from the implicit field: each segment's share of the field at a vertex.

The body is a sum of metaball kernels, each ball belonging to one segment, and each
segment hangs from one joint (its pivot). At a surface point the share of the field
that a segment's balls give is how much that point belongs to the segment, so it is
the weight of the segment's joint in linear blend skinning: a point in the middle of
the forearm gets all its field from forearm balls and follows ``l_elbow`` alone; a
point at the elbow crease is shared between the upper arm and the forearm.

The shares are of the plain sum of the kernels, whatever the blend graph says: where
two groups that do not blend meet as a union (the inner thighs at the crotch), the
seam is shared between both joints, so the skin there stretches instead of tearing.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .body import Bodies
from .field import ball_kernel
from .model import Model
from .validation import check_array

#: Most joints that move one vertex (glTF's JOINTS_0 / WEIGHTS_0 hold four).
MAX_INFLUENCES = 4


@dataclass(frozen=True, slots=True, eq=False)
class Skeleton:
    """The joint hierarchy of one placed figure, in the pose its mesh was built in.

    One joint per segment, in the model's topological order (parents first); the
    joint is the segment's pivot and moves every ball of the segment.

    Attributes
    ----------
    names : tuple of str
        H-Anim joint names (``sacroiliac``, ``l_elbow``, ...).
    parents : ndarray of shape (J,), int
        Parent joint index, -1 for the root.
    positions : ndarray of shape (J, 3), float64
        World position of each joint in the bind pose (the mesh's pose), metres.
    rotations : ndarray of shape (J, 3, 3), float64
        ``world_from_joint`` rotation of each joint in the bind pose.
    rest_rotations : ndarray of shape (J, 3, 3), float64
        Each joint's rotation relative to its parent without any pose: the posture
        genes' turns (eqs. 9-10) only. A pose or an animation turns joints from here.
    """

    names: tuple[str, ...]
    parents: np.ndarray
    positions: np.ndarray
    rotations: np.ndarray
    rest_rotations: np.ndarray

    def __post_init__(self):
        for a in (self.parents, self.positions, self.rotations, self.rest_rotations):
            a.flags.writeable = False

    def __len__(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of the joint called ``name``; ValueError naming the joints otherwise."""
        if name not in self.names:
            raise ValueError(f"joint must be one of {', '.join(self.names)}, got {name!r}")
        return self.names.index(name)

    def world_from_joint(self) -> np.ndarray:
        """Bind transforms as 4x4 matrices, shape (J, 4, 4)."""
        out = np.zeros((len(self), 4, 4))
        out[:, :3, :3] = self.rotations
        out[:, :3, 3] = self.positions
        out[:, 3, 3] = 1.0
        return out

    def parent_from_joint(self) -> np.ndarray:
        """Each joint's bind transform in its parent's frame (the root's in the world's),
        shape (J, 4, 4): what a glTF joint node's local transform is."""
        world = self.world_from_joint()
        out = world.copy()
        has = self.parents >= 0
        out[has] = np.linalg.inv(world[self.parents[has]]) @ world[has]
        return out

    def local_rotations(self, rotations) -> np.ndarray:
        """Each joint's rotation relative to its parent when turned by ``rotations``
        from the rest pose: ``R_k @ rest_k`` (eq. (1)'s R_k, posture on top), (..., J, 3, 3).
        """
        rotations = check_array(rotations, "rotations", (..., len(self), 3, 3))
        return rotations @ self.rest_rotations

    def posed(self, rotations, root_offset=None) -> np.ndarray:
        """``world_from_joint`` with each joint turned by ``rotations``, shape (J, 4, 4).

        Parameters
        ----------
        rotations : ndarray of shape (J, 3, 3)
            Rotation of each joint about its pivot, about the figure's rest-frame axes
            (+X left, +Y up, +Z forward) as carried by its parent, composed down the
            hierarchy as in eq. (1), from the rest pose (not from the bind pose):
            identities give the rest pose, the pose's rotations give the bind pose.
        root_offset : ndarray of shape (3,), optional
            World translation added to the root (e.g. the bob of a walk).
        """
        local = self.parent_from_joint()  # the translations do not depend on the pose
        local[:, :3, :3] = self.local_rotations(rotations)
        if root_offset is not None:
            local[self.parents < 0, :3, 3] += np.asarray(root_offset, dtype=np.float64)
        world = np.empty_like(local)
        for j, p in enumerate(self.parents.tolist()):  # parents first: one pass, eq. (1)
            world[j] = local[j] if p < 0 else world[p] @ local[j]
        return world


def skeleton(bodies: Bodies, i: int, model: Model, rest: Bodies | None = None) -> Skeleton:
    """The skeleton of figure ``i`` of ``bodies`` (placed from ``model``).

    ``rest`` is the same figures placed without a pose, where ``bodies`` has one.
    """
    rest = bodies if rest is None else rest
    world = np.asarray(rest.world_from_segment[i], dtype=np.float64)
    parents = np.array(model.segment_parent, dtype=np.intp)
    rest_local = world.copy()
    has = parents >= 0
    rest_local[has] = np.swapaxes(world[parents[has]], -1, -2) @ world[has]
    return Skeleton(
        names=tuple(model.joint_names),
        parents=parents,
        positions=np.array(bodies.joints[i], dtype=np.float64),
        rotations=np.array(bodies.world_from_segment[i], dtype=np.float64),
        rest_rotations=rest_local,
    )


def segment_field(bodies: Bodies, i: int, points: np.ndarray, model: Model) -> np.ndarray:
    """Each segment's part of figure ``i``'s field at ``points``.

    Parameters
    ----------
    bodies : Bodies
        Placed figures.
    i : int
        Which figure.
    points : ndarray of shape (V, 3)
        World points, metres.
    model : Model
        The model ``bodies`` was placed from (it says which ball is in which segment).

    Returns
    -------
    field : ndarray of shape (V, S), float64
        Column ``s`` is the sum of segment ``s``'s ball kernels. Only balls of positive
        strength count: a carving ball (negative strength) shapes the surface but owns
        none of it. Without carving balls, rows sum to the kernels' plain sum.
    """
    pts = np.asarray(points, dtype=np.float64)
    lo = bodies.centers[i] - bodies.half_extent[i]  # (B, 3) support boxes
    hi = bodies.centers[i] + bodies.half_extent[i]
    # Outside its support box a ball's kernel is exactly zero, so each ball is evaluated
    # only at the points inside the box's slab along X or along Y, whichever holds fewer
    # points (arms lie along X, legs along Y), found through the points sorted on it.
    orders, starts, stops = [], [], []
    for a in (0, 1):
        order = np.argsort(pts[:, a], kind="stable")
        orders.append(order)
        starts.append(np.searchsorted(pts[order, a], lo[:, a], side="left"))
        stops.append(np.searchsorted(pts[order, a], hi[:, a], side="right"))
    axis = np.argmin(np.stack(stops) - np.stack(starts), axis=0).tolist()
    n_seg = model.n_segments
    point_of, values = [], []
    strength = np.asarray(bodies.strength).tolist()
    for b, seg in enumerate(np.asarray(model.ball_segment).tolist()):
        if strength[b] <= 0.0:
            continue
        a = axis[b]
        cand = orders[a][int(starts[a][b]):int(stops[a][b])]
        if len(cand):
            point_of.append(cand * n_seg + seg)
            values.append(ball_kernel(bodies, i, b, pts[cand]))
    flat = np.concatenate(point_of) if point_of else np.zeros(0, np.intp)
    k = np.concatenate(values) if values else np.zeros(0)
    out = np.bincount(flat, weights=k, minlength=len(pts) * n_seg)
    return out.reshape(len(pts), n_seg)


def skin_weights(shares: np.ndarray, influences: int = MAX_INFLUENCES, *,
                 fallback: np.ndarray | None = None):
    """The ``influences`` largest shares per row, normalised to sum to 1.

    Parameters
    ----------
    shares : ndarray of shape (V, S)
        Non-negative influence of each joint at each vertex (e.g. :func:`segment_field`).
    influences : int
        Joints kept per vertex, 1 to 4.
    fallback : ndarray of shape (V,), int, optional
        Joint for rows whose shares are all zero (default: joint 0).

    Returns
    -------
    joints : ndarray of shape (V, influences), uint16
        Joint indices, the largest weight first; unused slots (weight 0) are joint 0.
    weights : ndarray of shape (V, influences), float32
        Non-negative, each row sums to 1 (unused slots are 0).
    """
    shares = np.asarray(shares, dtype=np.float64)
    if shares.ndim != 2 or np.any(shares < 0) or not np.all(np.isfinite(shares)):
        raise ValueError(f"shares must be a (V, S) array of finite values >= 0, "
                         f"got shape {shares.shape}")
    if isinstance(influences, bool) or not isinstance(influences, (int, np.integer)) \
            or not 1 <= influences <= MAX_INFLUENCES:
        raise ValueError(f"influences must be an int from 1 to {MAX_INFLUENCES}, "
                         f"got {influences!r}")
    v, s = shares.shape
    k = min(influences, s)
    top = np.zeros((v, k), dtype=np.intp)
    w = np.zeros((v, k))
    # Most rows have at most k joints with any field: scatter those directly (row-major
    # order keeps a row's entries together), then partition only the rows with more.
    present = shares > 0
    count = present.sum(axis=1)
    r, c = np.nonzero(present)
    slot = np.arange(len(r)) - (np.cumsum(count) - count)[r]
    keep = slot < k
    r, c, slot = r[keep], c[keep], slot[keep]
    top[r, slot] = c
    w[r, slot] = shares[r, c]
    many = np.flatnonzero(count > k)
    if len(many):
        part = np.argpartition(-shares[many], k - 1, axis=1)[:, :k]
        top[many] = part
        w[many] = np.take_along_axis(shares[many], part, axis=1)
    # The largest weight goes to the first slot (swapped with whatever was there).
    rows = np.arange(v)
    first = w.argmax(axis=1)
    for a in (top, w):
        head, best = a[:, 0].copy(), a[rows, first]
        a[rows, first] = head
        a[:, 0] = best
    total = w.sum(axis=1, keepdims=True)
    empty = total[:, 0] <= 0.0
    if np.any(empty):
        top[empty, 0] = 0 if fallback is None else np.asarray(fallback)[empty]
        w[empty] = 0.0
        w[empty, 0] = 1.0
        total[empty] = 1.0
    w = w / total
    top = np.where(w > 0.0, top, 0)  # glTF: a slot of weight 0 names joint 0
    if k < influences:
        top = np.concatenate([top, np.zeros((v, influences - k), top.dtype)], axis=1)
        w = np.concatenate([w, np.zeros((v, influences - k))], axis=1)
    w = w.astype(np.float32)
    # float32 rounding can leave the sum a few ulps off 1: put the rest on the largest.
    w[:, 0] += np.float32(1.0) - w.sum(axis=1, dtype=np.float32)
    return top.astype(np.uint16), w


def rig(bodies: Bodies, i: int, vertices: np.ndarray, model: Model,
        rest: Bodies | None = None):
    """Skeleton, joints and weights for figure ``i``'s mesh vertices.

    ``rest`` is the figures placed without a pose, where ``bodies`` has one. For a
    symmetric figure meshed as a half joined to its mirror image (the mesher's layout:
    the X >= 0 vertices, then the mirror images of those with X > 0), only the half is
    weighed; each mirrored vertex takes its original's weights on the mirrored joints.

    Returns
    -------
    skeleton : Skeleton
    joints : ndarray of shape (V, 4), uint16
    weights : ndarray of shape (V, 4), float32
    """
    vertices = np.asarray(vertices)
    half = _mirrored_half(vertices) if bodies.symmetric else None
    own = vertices if half is None else vertices[:half]
    shares = segment_field(bodies, i, own, model)
    # Marching cubes interpolates along grid edges, so a vertex near a small ball can fall
    # just outside every support: it follows the ball it is nearest to being inside.
    fallback = None
    empty = np.flatnonzero(shares.sum(axis=1) <= 0.0)
    if len(empty):
        fallback = np.zeros(len(own), dtype=np.intp)
        fallback[empty] = _nearest_segment(bodies, i, own[empty], model)
    joints, weights = skin_weights(shares, fallback=fallback)
    if half is not None:
        names = list(model.joint_names)
        swap = np.array([names.index({"l_": "r_", "r_": "l_"}.get(n[:2], n[:2]) + n[2:])
                         if n[:2] in ("l_", "r_") else k for k, n in enumerate(names)],
                        dtype=np.uint16)
        source = vertices[:half, 0] > 0.0
        mirror_joints = np.where(weights[source] > 0, swap[joints[source]], 0)
        joints = np.concatenate([joints, mirror_joints.astype(np.uint16)])
        weights = np.concatenate([weights, weights[source]])
    return skeleton(bodies, i, model, rest), joints, weights


def _nearest_segment(bodies: Bodies, i: int, points: np.ndarray, model: Model) -> np.ndarray:
    """Segment of the positive ball of smallest normalised radius at each point, (P,)."""
    keep = np.flatnonzero(np.asarray(bodies.strength) > 0)
    d = np.asarray(points, dtype=np.float64)[:, None, :] - bodies.centers[i, keep][None]
    u = np.einsum("bij,pbj->pbi", bodies.local_from_world[i, keep], d)  # ball coordinates
    return np.asarray(model.ball_segment)[keep[(u * u).sum(-1).argmin(axis=1)]]


def _mirrored_half(vertices: np.ndarray) -> int | None:
    """``n`` when ``vertices[n:]`` are exactly the mirror images across X = 0 of the
    vertices of ``vertices[:n]`` with X > 0 (and those have X >= 0); otherwise None."""
    x = vertices[:, 0]
    n = len(x) - int(np.count_nonzero(x < 0))
    if n == len(x) or np.any(x[:n] < 0):
        return None
    source = vertices[:n][x[:n] > 0]
    tail = vertices[n:]
    if len(source) != len(tail) or not np.array_equal(tail[:, 0], -source[:, 0]) \
            or not np.array_equal(tail[:, 1:], source[:, 1:]):
        return None
    return n


def skin(vertices: np.ndarray, joints: np.ndarray, weights: np.ndarray,
         bind: np.ndarray, posed: np.ndarray, normals: np.ndarray | None = None):
    """Linear blend skinning: move bound vertices with their joints.

    Parameters
    ----------
    vertices : ndarray of shape (V, 3)
        Vertices in the bind pose.
    joints, weights : ndarray of shape (V, 4)
    bind, posed : ndarray of shape (J, 4, 4)
        ``world_from_joint`` in the bind pose and in the new pose.
    normals : ndarray of shape (V, 3), optional
        Bind-pose unit normals to turn along.

    Returns
    -------
    ndarray of shape (V, 3), float64
        The moved vertices; with ``normals``, a pair (vertices, unit normals).
    """
    skin_from_bind = posed @ np.linalg.inv(bind)  # (J, 4, 4)
    m = np.einsum("vk,vkij->vij", weights.astype(np.float64), skin_from_bind[joints])
    moved = np.einsum("vij,vj->vi", m[:, :3, :3], vertices) + m[:, :3, 3]
    if normals is None:
        return moved
    # The blend of rotations is nearly a rotation: turn the normals by it, renormalised.
    n = np.einsum("vij,vj->vi", m[:, :3, :3], normals)
    return moved, n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-30)


__all__ = ["MAX_INFLUENCES", "Skeleton", "rig", "segment_field", "skeleton", "skin",
           "skin_weights"]
