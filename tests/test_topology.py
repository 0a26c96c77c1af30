"""Mending sampled bodies: specks cleared, unpaired groups kept a sample apart."""

import itertools

import numpy as np

import humevo
from humevo import topology
from humevo.body import _place
from humevo.field import grid_for, sample
from humevo.mesher import mesh_bodies, mesh_field
from humevo.poses import pose_quaternions

LEVEL = 0.25


def test_clear_specks_removes_a_lone_piece_in_a_box_and_keeps_what_reaches_its_faces():
    field = np.zeros((20, 20, 20), np.float32)
    field[2:18, 2:10, 2:18] = 1.0  # the body, running out of the box below
    field[12, 15, 12] = 1.0  # a speck: one sample, alone inside the box
    field[8:10, 14:16, 4:6] = 1.0  # a piece that reaches the box's face: kept
    box = ([6, 8, 5], [16, 18, 16])
    assert topology.clear_specks(field, [box], LEVEL) == 1
    assert field[12, 15, 12] < LEVEL
    assert (field[2:18, 2:10, 2:18] > LEVEL).all() and (field[8:10, 14:16, 4:6] > LEVEL).all()
    # with no box around it, nothing is touched
    field[12, 15, 12] = 1.0
    assert topology.clear_specks(field, [([0, 0, 0], [5, 5, 5])], LEVEL) == 0


def test_separate_leaves_no_two_neighbouring_inside_samples_of_unpaired_groups():
    rng = np.random.default_rng(3)
    field = rng.uniform(0.0, 1.0, (12, 12, 12)).astype(np.float32)
    field[[0, -1]] = field[:, [0, -1]] = field[:, :, [0, -1]] = 0.0  # padded, as grids are
    label = rng.integers(0, 3, field.shape).astype(np.int16)
    far = np.array([[False, True, False], [True, False, False], [False, False, False]])
    before = field.copy()
    assert topology.separate(field, label, far, LEVEL) > 0
    inside = field > LEVEL
    for off in itertools.product((-1, 0, 1), repeat=3):
        if off == (0, 0, 0):
            continue
        a = tuple(slice(1 + o, 11 + o) for o in off)
        core = (slice(1, 11),) * 3
        bad = inside[core] & inside[a] & far[label[core], label[a]]
        assert not bad.any()
    # only samples of groups 0 and 1 (the unpaired pair) were set, and only downwards
    changed = field != before
    assert changed.any() and np.isin(label[changed], [0, 1]).all()
    assert (field[changed] < LEVEL).all() and (before[changed] > LEVEL).all()


def test_the_mesher_mends_detailed_figures_that_sampling_would_break():
    model = humevo.load_model("detailed")
    genomes = humevo.random_genomes(4, rng=7)
    bodies = _place(genomes, model, pose_quaternions("a-pose", model))
    mended = mesh_bodies(bodies, "preview")
    broken = 0
    for i, m in enumerate(mended):
        grid = grid_for(bodies, i, 0.018, half=bodies.symmetric)
        plain = mesh_field(sample(bodies, i, grid), grid, bodies.iso_level,
                           mirror=bodies.symmetric)
        broken += not topology.is_sphere(plain.vertices, plain.faces)
        tm = m.to_trimesh()
        assert tm.is_watertight and tm.euler_number == 2
        assert len(tm.split(only_watertight=False)) == 1
    assert broken >= 2  # fingertips thinner than a preview voxel, fingers closer than one


def ring(shape=(16, 16, 16), major=4.5, minor=1.6):
    """A solid torus about the Z axis, a field larger inside (level 1 on its surface)."""
    x, y, z = np.meshgrid(*[np.arange(n) - (n - 1) / 2 for n in shape], indexing="ij")
    d = np.hypot(np.hypot(x, y) - major, z)
    return (2.0 - d / minor).astype(np.float32)


def test_patch_topology_counts_a_ring_and_its_cut_open_half():
    field = ring()
    assert topology.patch_topology(field, 1.0) == (0, 1, 0)  # a torus: closed, genus 1
    # half of it, cut by the box: a tube open at both ends, Euler 0 with two boundary loops
    assert topology.patch_topology(field[:8], 1.0) == (0, 1, 2)
    assert topology.patch_topology(np.zeros((4, 4, 4), np.float32), 1.0) == (0, 0, 0)


def test_cut_handles_opens_a_ring_at_its_weakest_sample_and_leaves_a_ball_alone():
    field = np.zeros((9, 9, 5), np.float32)
    field[2:7, 2:7, 2] = 2.0
    field[3:6, 3:6, 2] = 0.0  # a square ring one sample thick: a handle
    field[6, 4, 2] = 1.5  # its weakest sample
    before = field.copy()
    assert topology.patch_topology(field, 1.0) == (0, 1, 0)
    assert topology.cut_handles(field, [([0, 0, 0], list(field.shape), 1)], 1.0) == 1
    changed = np.argwhere(field != before)
    assert changed.tolist() == [[6, 4, 2]] and 0.9 < field[6, 4, 2] < 1.0
    assert topology.patch_topology(field, 1.0) == (2, 1, 0)  # one sphere-like piece
    # a thick ring is not opened by one sample: nothing is cut
    thick = ring()
    assert topology.cut_handles(thick, [([0, 0, 0], list(thick.shape), 1)], 1.0) == 0
    assert np.array_equal(thick, ring())
    # a ball has no handle to open: nothing is cut, even when asked for one
    x, y, z = np.meshgrid(*[np.arange(12) - 5.5] * 3, indexing="ij")
    ball = (5.0 - np.sqrt(x * x + y * y + z * z)).astype(np.float32)
    kept = ball.copy()
    assert topology.cut_handles(ball, [([0, 0, 0], [12, 12, 12], 1)], 1.0) == 0
    assert np.array_equal(ball, kept)


#: Random detailed figures (seed, how many) of which, at preview, the blend graph's
#: separation alone left some with a handle in a hand (a thumb that touches the palm
#: between samples) or with a handle and a speck that cancel in the Euler number.
HANDLE_CASES = {"rest": (2, 25), "a-pose": (5, 25), "relaxed": (5, 12)}


def test_random_detailed_figures_are_one_closed_genus_0_piece_in_every_pose():
    model = humevo.load_model("detailed")
    for pose, (seed, n) in HANDLE_CASES.items():
        meshes = humevo.mesh(humevo.random_genomes(n, rng=seed), model=model, pose=pose)
        _assert_one_genus_0_piece(meshes, pose)


def test_paper_figures_with_long_shoulders_on_a_narrow_chest_keep_their_arms():
    # Of 300 random paper figures (seed 0), these three have a long, large shoulder
    # segment on a narrow upper trunk: while the deltoid's support reached in only to
    # 0.13 m from the midline (now 0.08 m), each arm came away from the chest (three
    # pieces) in every pose.
    genomes = humevo.random_genomes(300, rng=0)[[47, 84, 93]]
    for pose in ("relaxed", "rest", "a-pose"):
        _assert_one_genus_0_piece(humevo.mesh(genomes, prototype="paper", pose=pose), pose)


def _assert_one_genus_0_piece(meshes, pose):
    for k, m in enumerate(meshes):
        tm = m.to_trimesh()
        assert tm.is_watertight, (pose, k)
        assert (tm.euler_number, len(tm.split(only_watertight=False))) == (2, 1), (pose, k)
