"""Joint rotations and named poses: eq. (1)'s R_k for every joint, as quaternions.

The paper turns three spinal joints about one axis each (eqs. 9-10) and notes that
rotations about any axis, as quaternions, generalise them. A pose is one of the names in
:data:`POSES` (``humevo/data/poses.json``) or a mapping of joint name to rotation; each
rotation is a unit quaternion ``(w, x, y, z)`` or a rotation vector in degrees
``(x, y, z)`` (axis times angle), about the axes of the figure's rest frame (+X the
figure's left, +Y up, +Z forward), applied at the joint and composed down the hierarchy
(a child turns with its parent). Posture genes (eqs. 9-10) still apply on top.

The quaternion helpers work on arrays of any leading shape ``(..., 4)`` and are the ones
the walk animation composes its frames with.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from functools import cache, lru_cache
from importlib import resources

import numpy as np

from .validation import check_array

_IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@cache
def _poses_data() -> dict:
    text = resources.files("humevo.data").joinpath("poses.json").read_text(encoding="utf-8")
    return json.loads(text)


#: Names of the shipped poses (``humevo/data/poses.json``), ``"rest"`` first.
POSES: tuple[str, ...] = tuple(_poses_data()["poses"])


def load_poses_data() -> dict:
    """A fresh, editable copy of ``poses.json``'s ``poses`` table."""
    return json.loads(json.dumps(_poses_data()["poses"]))


def quat_from_axis_angle(axis, degrees) -> np.ndarray:
    """Unit quaternion ``(w, x, y, z)`` turning ``degrees`` about ``axis`` (right-handed).

    Parameters
    ----------
    axis : array_like of shape (..., 3)
        Rotation axes, any non-zero length.
    degrees : array_like of shape (...)

    Returns
    -------
    ndarray of shape (..., 4)
    """
    axis = np.asarray(axis, dtype=float)
    norm = np.linalg.norm(axis, axis=-1, keepdims=True)
    if np.any(norm == 0):
        raise ValueError("axis must be a non-zero 3-vector")
    half = np.radians(np.asarray(degrees, dtype=float))[..., None] / 2
    return np.concatenate([np.cos(half), np.sin(half) * axis / norm], axis=-1)


def quat_from_rotvec(rotvec_deg) -> np.ndarray:
    """Unit quaternion of rotation vectors in degrees (axis times angle), shape (..., 4)."""
    v = np.asarray(rotvec_deg, dtype=float)
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    half = np.radians(angle) / 2
    # sin(half) / angle, with its limit at 0
    scale = np.where(angle > 1e-12, np.sin(half) / np.where(angle > 1e-12, angle, 1.0),
                     np.radians(1.0) / 2)
    return np.concatenate([np.cos(half), v * scale], axis=-1)


def quat_to_rotvec(q) -> np.ndarray:
    """Rotation vectors in degrees of unit quaternions, shape (..., 3)."""
    q = quat_normalize(q)
    q = np.where(q[..., :1] < 0, -q, q)  # the shorter way round
    s = np.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2 * np.degrees(np.arctan2(s, q[..., :1]))
    return q[..., 1:] * np.where(s > 1e-12, angle / np.where(s > 1e-12, s, 1.0),
                                 2 * np.degrees(1.0))


def quat_normalize(q) -> np.ndarray:
    """Quaternions scaled to unit length; a zero quaternion is a ``ValueError``."""
    q = np.asarray(q, dtype=float)
    norm = np.linalg.norm(q, axis=-1, keepdims=True)
    if np.any(norm < 1e-12):
        raise ValueError("a quaternion must not be zero")
    return q / norm


def quat_multiply(a, b) -> np.ndarray:
    """Hamilton product ``a * b``: the rotation ``b`` followed by ``a`` (as ``R(a) @ R(b)``).

    Parameters
    ----------
    a, b : array_like of shape (..., 4), broadcastable

    Returns
    -------
    ndarray of shape (..., 4)
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def quat_conjugate(q) -> np.ndarray:
    """The inverse rotation of unit quaternions, shape (..., 4)."""
    q = np.asarray(q, dtype=float)
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_slerp(a, b, t) -> np.ndarray:
    """Spherical linear interpolation from ``a`` (t = 0) to ``b`` (t = 1), the short way.

    Parameters
    ----------
    a, b : array_like of shape (..., 4)
        Unit quaternions.
    t : array_like of shape (...)
    """
    a, b = quat_normalize(a), quat_normalize(b)
    t = np.asarray(t, dtype=float)[..., None]
    dot = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(dot < 0, -b, b)
    dot = np.abs(dot)
    theta = np.arccos(np.clip(dot, -1.0, 1.0))
    sin = np.sin(theta)
    near = sin < 1e-9
    safe = np.where(near, 1.0, sin)
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) / safe)
    wb = np.where(near, t, np.sin(t * theta) / safe)
    return quat_normalize(wa * a + wb * b)


def quat_to_matrix(q) -> np.ndarray:
    """Rotation matrices of quaternions (normalised first), shape (..., 3, 3)."""
    w, x, y, z = np.moveaxis(quat_normalize(q), -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], axis=-2)


def quat_from_matrix(m) -> np.ndarray:
    """Unit quaternions (w, x, y, z), w >= 0, of rotation matrices (..., 3, 3)."""
    m = np.asarray(m, dtype=np.float64)
    tr = m[..., 0, 0] + m[..., 1, 1] + m[..., 2, 2]
    diag = np.stack([tr, m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]], -1)
    # Shepperd's method: solve for the largest component first (no division by ~0).
    k = diag.argmax(-1)
    big = np.where(k == 0, 1.0 + tr, 1.0 + 2.0 * np.take_along_axis(diag, k[..., None], -1)[..., 0]
                   - tr)
    s = 2.0 * np.sqrt(np.maximum(big, 1e-300))  # 4 times the largest component
    a, b, c = m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0], m[..., 1, 0] - m[..., 0, 1]
    d, e, f = m[..., 0, 1] + m[..., 1, 0], m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1]
    cases = np.stack([
        np.stack([s / 4, a / s, b / s, c / s], -1),
        np.stack([a / s, s / 4, d / s, e / s], -1),
        np.stack([b / s, d / s, s / 4, f / s], -1),
        np.stack([c / s, e / s, f / s, s / 4], -1),
    ], -2)  # (..., 4 cases, 4)
    q = np.take_along_axis(cases, k[..., None, None], -2)[..., 0, :]
    q = q * np.where(q[..., :1] < 0, -1.0, 1.0)
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def quat_mirror(q) -> np.ndarray:
    """The mirror image across X = 0 of rotations: ``(w, x, y, z) -> (w, x, -y, -z)``."""
    return np.asarray(q, dtype=float) * np.array([1.0, 1.0, -1.0, -1.0])


def rotation_quaternion(rotation, *, name: str = "rotation") -> np.ndarray:
    """One rotation as a unit quaternion: 4 numbers ``(w, x, y, z)`` or a rotation
    vector of 3 numbers in degrees. ``name`` is used in error messages."""
    if isinstance(rotation, (str, bytes, Mapping)) or not hasattr(rotation, "__len__"):
        raise TypeError(f"{name} must be 3 numbers (a rotation vector in degrees) or 4 "
                        f"(a quaternion w, x, y, z), got {type(rotation).__name__}")
    try:
        r = np.asarray(rotation, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"{name} must be 3 or 4 numbers, got {rotation!r}") from None
    if r.shape not in ((3,), (4,)) or not np.all(np.isfinite(r)):
        raise ValueError(f"{name} must be 3 finite numbers (a rotation vector in degrees) or "
                         f"4 (a quaternion w, x, y, z), got {rotation!r}")
    if r.shape == (3,):
        return quat_from_rotvec(r)
    if np.linalg.norm(r) < 1e-12:
        raise ValueError(f"{name}: a quaternion must not be zero, got {rotation!r}")
    return quat_normalize(r)


def _named(name: str) -> dict:
    poses = _poses_data()["poses"]
    if name not in poses:
        raise ValueError(f"pose must be one of {POSES} or a mapping of joint name to "
                         f"rotation, got {name!r}")
    spec = poses[name]
    joints = dict(spec.get("joints", {}))
    if spec.get("mirror", False):
        for joint, rot in list(joints.items()):
            other = "r_" + joint[2:] if joint.startswith("l_") else None
            if other is not None and other not in joints:
                joints[other] = quat_mirror(rotation_quaternion(rot, name=f"{name}: {joint}"))
    return joints


def pose_quaternions(pose, model) -> np.ndarray:
    """The local rotation of every segment's joint for ``pose``, shape (S, 4).

    Parameters
    ----------
    pose : None, str, mapping or array_like of shape (S, 4)
        None or ``"rest"``: no rotation. A name from :data:`POSES`; a mapping of joint
        name (``model.joint_names``) to rotation; or quaternions in segment order.
    model : Model

    Returns
    -------
    ndarray of shape (S, 4)
        Unit quaternions ``(w, x, y, z)``, in ``model.segment_names`` order (each
        segment turns about its own joint).
    """
    s = model.n_segments
    out = np.tile(_IDENTITY, (s, 1))
    if pose is None:
        return out
    if isinstance(pose, str):
        return _named_quaternions(pose, model).copy()
    if isinstance(pose, np.ndarray) or (isinstance(pose, (list, tuple)) and pose
                                          and not isinstance(pose[0], str)):
        return quat_normalize(check_array(pose, "pose", (s, 4)))  # a quaternion per segment
    if not isinstance(pose, Mapping):
        raise TypeError(f"pose must be None, a name in {POSES}, a mapping of joint name to "
                        f"rotation or an ({s}, 4) array, got {type(pose).__name__}")
    index = {j: k for k, j in enumerate(model.joint_names)}
    for joint, rot in pose.items():
        if joint not in index:
            raise ValueError(f"pose: unknown joint {joint!r} (joints: "
                             f"{', '.join(model.joint_names)})")
        out[index[joint]] = rotation_quaternion(rot, name=f"pose[{joint!r}]")
    return out


@lru_cache(maxsize=64)  # Model compares by identity
def _named_quaternions(name: str, model) -> np.ndarray:
    """`pose_quaternions` of a named pose, worked out once per model (every figure
    meshed in a pose asks for it), read-only."""
    q = pose_quaternions(_named(name), model)
    q.flags.writeable = False
    return q


def pose_rotations(pose, model) -> np.ndarray:
    """Rotation matrices of :func:`pose_quaternions`, shape (S, 3, 3)."""
    return quat_to_matrix(pose_quaternions(pose, model))


def is_symmetric(quaternions: np.ndarray, model) -> bool:
    """Whether per-segment rotations keep the figure's mirror symmetry across X = 0:
    centre joints turn about X only and each r_ joint mirrors its l_ joint."""
    q = np.asarray(quaternions)
    index = {n: k for k, n in enumerate(model.segment_names)}
    for k, (name, side) in enumerate(zip(model.segment_names, model.segment_side,
                                         strict=True)):
        if side == "center":
            if np.any(np.abs(q[k, 2:]) > 1e-12):
                return False
        elif side == "left":
            other = q[index["r_" + name[2:]]]
            mirror = quat_mirror(q[k])
            if not (np.allclose(other, mirror, atol=1e-12) or np.allclose(other, -mirror,
                                                                          atol=1e-12)):
                return False
    return True


__all__ = [
    "POSES",
    "is_symmetric",
    "load_poses_data",
    "pose_quaternions",
    "pose_rotations",
    "quat_conjugate",
    "quat_from_axis_angle",
    "quat_from_matrix",
    "quat_from_rotvec",
    "quat_mirror",
    "quat_multiply",
    "quat_normalize",
    "quat_slerp",
    "quat_to_matrix",
    "quat_to_rotvec",
    "rotation_quaternion",
]
