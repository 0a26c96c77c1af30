"""The paper's parameter equations (sections 2.2-2.6, eqs. 3-12), vectorised.

Every function accepts scalars or arrays and broadcasts; none changes its inputs.
"""

from __future__ import annotations

import numpy as np

from .genes import HIGH_LEVEL, LAYER_SLICES, N_GENES

#: Effective (post eq. 12) gene values are clipped to this range before use.
#: eq. (12) adds unclamped changes; the paper allows clamping "when the changes
#: calculated in equation 12 are added", and this package does exactly that.
EFFECTIVE_RANGE = (0.0, 1.0)


def scale_from_gene(p, s_max):
    """Scale factor of a normalised sizing gene, eq. (3).

    Parameters
    ----------
    p : float or ndarray
        Gene value; 0.5 gives scale 1.
    s_max : float or ndarray
        Maximum scale, > 1; gene 1 gives ``s_max`` and gene 0 gives ``1 / s_max``.

    Returns
    -------
    scale : float or ndarray
        Piecewise linear in ``p``, continuous at 0.5.
    """
    p = np.asarray(p, dtype=float)
    s_max = np.asarray(s_max, dtype=float)
    if np.any(s_max <= 0):
        raise ValueError(f"s_max must be > 0, got {s_max}")
    low = 1.0 / s_max + 2.0 * p * (1.0 - 1.0 / s_max)  # eq. (3), p < 0.5
    high = 1.0 + (2.0 * p - 1.0) * (s_max - 1.0)  # eq. (3), p >= 0.5
    out = np.where(p < 0.5, low, high)
    return out[()] if out.ndim == 0 else out


def segment_scale(p_w, p_l, p_d, p_t, p_s, s_max):
    """Width, length and depth scales of a segment from its five genes, eq. (4).

    Returns an array whose last axis is (s_w, s_l, s_d).
    """
    s_w = scale_from_gene((p_w + p_t + p_s) / 3.0, s_max)  # eq. (4)
    s_l = scale_from_gene((p_l + p_s) / 2.0, s_max)  # eq. (4)
    s_d = scale_from_gene((p_d + p_t + p_s) / 3.0, s_max)  # eq. (4)
    return np.stack(np.broadcast_arrays(s_w, s_l, s_d), axis=-1)


def part_primaries(p_w, p_l, p_d, p_t, p_s):
    """Primary width, length, depth parameters of a part in [-1, 1], eq. (5).

    Returns an array whose last axis is (p_w, p_l, p_d).
    """
    w = 2.0 * (p_w + p_t + p_s) / 3.0 - 1.0  # eq. (5)
    length = p_l + p_s - 1.0  # eq. (5)
    d = 2.0 * (p_d + p_t + p_s) / 3.0 - 1.0  # eq. (5)
    return np.stack(np.broadcast_arrays(w, length, d), axis=-1)


def part_scales(primaries, mask, s_max):
    """Per-segment width, length, depth multipliers from part sizing, eqs. (7)-(8).

    Parameters
    ----------
    primaries : ndarray of shape (..., n_parts, 3)
        Output of :func:`part_primaries` for every part (the paper's P, transposed).
    mask : ndarray of shape (n_parts, n_segments)
        The membership matrix M of eq. (6).
    s_max : float
        Maximum part scale for eq. (3).

    Returns
    -------
    scales : ndarray of shape (..., n_segments, 3)
        b'_ij. Where memberships overlap, b_ij can leave [-1, 1]; it is clipped
        to that range first, the range eq. (8) expects.
    """
    b = np.einsum("...pa,ps->...sa", primaries, mask)  # eq. (7): B = P . M
    b = np.clip(b, -1.0, 1.0)
    return scale_from_gene(b / 2.0 + 0.5, s_max)  # eq. (8)


def limit_offset(p, lo, d, hi):
    """Offset from the default ``d`` toward ``lo`` (at p=0) or ``hi`` (at p=1), eq. (10).

    Accepts scalars or broadcastable arrays.
    """
    p = np.asarray(p, dtype=float)
    lo = np.asarray(lo, dtype=float)
    d = np.asarray(d, dtype=float)
    hi = np.asarray(hi, dtype=float)
    out = np.where(p < 0.5, (2.0 * p - 1.0) * (d - lo), (2.0 * p - 1.0) * (hi - d))  # eq. (10)
    return out[()] if out.ndim == 0 else out


def posture_angles(p, default, x_min, x_max):
    """Postural joint rotations, eq. (9).

    Parameters
    ----------
    p : ndarray of shape (..., K)
        Posture genes.
    default : ndarray of shape (J,)
        Default joint rotations D.
    x_min, x_max : ndarray of shape (J, K)
        Rotation of each joint at gene 0 and at gene 1.

    Returns
    -------
    angles : ndarray of shape (..., J)
    """
    p = np.asarray(p, dtype=float)[..., None, :]
    return default + limit_offset(p, x_min, default[:, None], x_max).sum(axis=-1)  # eq. (9)


def deformation_attributes(p, default, weight, x_min, x_max):
    """Low-level deformation attributes from deformation genes, eq. (11).

    Shapes as :func:`posture_angles`, with ``weight`` of shape (A, K).
    """
    p = np.asarray(p, dtype=float)[..., None, :]
    terms = weight * limit_offset(p, x_min, default[:, None], x_max)
    return default + terms.sum(axis=-1)  # eq. (11)


def high_level_deltas(h, weight, x_min, x_max):
    """Changes to the lower-level genes from the high-level genes, eq. (12).

    Parameters
    ----------
    h : ndarray of shape (..., 5)
        High-level genes (weight, height, muscle, age, gender).
    weight, x_min, x_max : ndarray of shape (G, 5)
        W and the changes at gene 0 and gene 1.

    Returns
    -------
    delta : ndarray of shape (..., G)
    """
    h = np.asarray(h, dtype=float)[..., None, :]
    return (weight * limit_offset(h, x_min, 0.0, x_max)).sum(axis=-1)  # eq. (12)


def effective_genes(genomes, model):
    """Lower-level genes after the high-level changes of eq. (12), clipped.

    Parameters
    ----------
    genomes : ndarray of shape (N, 96)

    Returns
    -------
    low : ndarray of shape (N, 91)
        Genes 0-90 plus eq. (12)'s changes, clipped to :data:`EFFECTIVE_RANGE`.
    """
    high = genomes[:, LAYER_SLICES["high_level"]]
    low = genomes[:, : N_GENES - len(HIGH_LEVEL)]
    delta = high_level_deltas(high, model.high_weight, model.high_min, model.high_max)
    return np.clip(low + delta, *EFFECTIVE_RANGE)
