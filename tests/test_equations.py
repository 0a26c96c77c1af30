import numpy as np
import pytest

import humevo
from humevo.equations import (
    high_level_deltas,
    part_primaries,
    part_scales,
    posture_angles,
    segment_scale,
)


@pytest.mark.parametrize("s_max", [1.2, 1.5, 2.0, 3.0])
def test_scale_from_gene_endpoints_and_continuity(s_max):  # eq. (3)
    assert humevo.scale_from_gene(0.0, s_max) == pytest.approx(1 / s_max)
    assert humevo.scale_from_gene(0.5, s_max) == pytest.approx(1.0)
    assert humevo.scale_from_gene(1.0, s_max) == pytest.approx(s_max)
    eps = 1e-9
    left = humevo.scale_from_gene(0.5 - eps, s_max)
    assert left == pytest.approx(1.0, abs=1e-6)
    p = np.linspace(0, 1, 1001)
    s = humevo.scale_from_gene(p, s_max)
    assert s.shape == p.shape and np.all(np.diff(s) > 0)
    assert np.max(np.abs(np.diff(s))) < 2 * (s_max - 1) / 1000 + 1e-12


def test_scale_from_gene_broadcasts_and_keeps_input():
    p = np.array([[0.0, 0.5], [1.0, 0.25]])
    before = p.copy()
    out = humevo.scale_from_gene(p, np.array([2.0, 4.0]))
    np.testing.assert_allclose(out, [[0.5, 1.0], [2.0, 0.625]])
    np.testing.assert_array_equal(p, before)
    assert isinstance(humevo.scale_from_gene(0.5, 2.0), float)


def test_limit_offset():  # eq. (10)
    assert humevo.limit_offset(0.0, -10, 2, 30) == pytest.approx(-12)
    assert humevo.limit_offset(0.5, -10, 2, 30) == 0
    assert humevo.limit_offset(1.0, -10, 2, 30) == pytest.approx(28)
    assert humevo.limit_offset(0.25, -10, 2, 30) == pytest.approx(-6)
    out = humevo.limit_offset(np.array([0.0, 1.0]), -1.0, 0.0, 3.0)
    np.testing.assert_allclose(out, [-1.0, 3.0])


def test_segment_scale_follows_eq4():
    s = segment_scale(0.5, 1.0, 0.5, 0.5, 0.5, 2.0)
    np.testing.assert_allclose(s, [1.0, humevo.scale_from_gene(0.75, 2.0), 1.0])
    s = segment_scale(0.5, 0.5, 0.5, 0.5, 1.0, 2.0)  # size scales all three
    np.testing.assert_allclose(s, humevo.scale_from_gene([2 / 3, 0.75, 2 / 3], 2.0))
    s = segment_scale(0.5, 0.5, 0.5, 0.0, 0.5, 2.0)  # thickness: width and depth only
    assert s[1] == 1.0 and s[0] == s[2] < 1.0


def test_part_sizing_eqs_5_to_8():
    prim = part_primaries(0.5, 1.0, 0.5, 0.5, 0.5)
    np.testing.assert_allclose(prim, [0.0, 0.5, 0.0])
    mask = np.array([[1.0, 0.5, 0.0]])
    b = part_scales(prim[None, :], mask, 2.0)
    # full member: b = 0.5 -> S(0.75); half member: S(0.625); non-member: 1
    np.testing.assert_allclose(b[:, 1], humevo.scale_from_gene([0.75, 0.625, 0.5], 2.0))
    np.testing.assert_allclose(b[:, [0, 2]], 1.0)


def test_posture_and_high_level_defaults_are_neutral():
    d = np.array([0.0, 5.0])
    lo = np.array([[-10.0, 0.0], [0.0, 1.0]])
    hi = np.array([[20.0, 3.0], [9.0, 8.0]])
    np.testing.assert_allclose(posture_angles(np.array([0.5, 0.5]), d, lo, hi), d)
    np.testing.assert_allclose(posture_angles(np.array([0.0, 0.5]), d, lo, hi), [-10.0, 0.0])
    w = np.ones((3, 5))
    xmin, xmax = -np.ones((3, 5)), 2 * np.ones((3, 5))
    np.testing.assert_allclose(high_level_deltas(np.full(5, 0.5), w, xmin, xmax), 0)
    np.testing.assert_allclose(high_level_deltas(np.full(5, 1.0), w, xmin, xmax), 10)
