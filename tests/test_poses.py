"""Poses: quaternion helpers, named poses, joint rotations composed down the hierarchy."""

from importlib import resources

import numpy as np
import pytest
import trimesh

import humevo
from humevo import poses
from humevo.body import place

PAPER = humevo.load_model("paper")


def rot(axis, deg):
    """Reference rotation matrix (Rodrigues' formula)."""
    k = np.asarray(axis, float) / np.linalg.norm(axis)
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    t = np.radians(deg)
    return np.eye(3) + np.sin(t) * kx + (1 - np.cos(t)) * kx @ kx


def test_quaternion_helpers_match_rotation_matrices():
    rng = np.random.default_rng(0)
    axes, degs = rng.normal(size=(5, 3)), rng.uniform(-170, 170, 5)
    q = poses.quat_from_axis_angle(axes, degs)
    for a, d, m in zip(axes, degs, poses.quat_to_matrix(q), strict=True):
        np.testing.assert_allclose(m, rot(a, d), atol=1e-12)
    # compose = matrix product; conjugate = inverse; rotation vectors round-trip
    ab = poses.quat_multiply(q[0], q[1])
    np.testing.assert_allclose(poses.quat_to_matrix(ab),
                               poses.quat_to_matrix(q[0]) @ poses.quat_to_matrix(q[1]), atol=1e-12)
    np.testing.assert_allclose(poses.quat_multiply(q, poses.quat_conjugate(q)),
                               np.tile([1.0, 0, 0, 0], (5, 1)), atol=1e-12)
    v = axes / np.linalg.norm(axes, axis=1, keepdims=True) * degs[:, None]
    np.testing.assert_allclose(poses.quat_from_rotvec(v), q * np.sign(q[:, :1]), atol=1e-12)
    np.testing.assert_allclose(poses.quat_to_rotvec(q), v, atol=1e-9)
    np.testing.assert_allclose(poses.quat_from_rotvec([0, 0, 0]), [1, 0, 0, 0])


def test_slerp_goes_the_short_way_at_constant_speed():
    a = poses.quat_from_axis_angle([0, 0, 1], 10)
    b = poses.quat_from_axis_angle([0, 0, 1], 70)
    mid = poses.quat_slerp(a, b, [0.0, 0.25, 1.0])
    np.testing.assert_allclose(poses.quat_to_rotvec(mid)[:, 2], [10, 25, 70], atol=1e-9)
    np.testing.assert_allclose(poses.quat_slerp(a, -b, 1.0), b, atol=1e-12)


def test_mirror_maps_a_left_rotation_to_its_right_image():
    m = np.diag([-1.0, 1.0, 1.0])
    q = poses.quat_from_rotvec([20.0, -35.0, 50.0])
    np.testing.assert_allclose(poses.quat_to_matrix(poses.quat_mirror(q)),
                               m @ poses.quat_to_matrix(q) @ m, atol=1e-12)


def test_named_poses_exist_and_rest_is_the_prototype():
    assert {"rest", "a-pose", "relaxed"} <= set(humevo.POSES) and humevo.POSES[0] == "rest"
    g = humevo.random_genomes(2, rng=1)
    a, b = place(g, prototype="paper"), place(g, prototype="paper", pose="rest")
    np.testing.assert_array_equal(a.centers, b.centers)
    assert b.symmetric


def arm_angle_below_horizontal(bodies, model, side="l_", end="wrist"):
    j = bodies.joints[0]
    sh = j[model.joint_names.index(side + "shoulder")]
    wr = j[model.joint_names.index(side + end)]
    d = wr - sh
    return np.degrees(np.arctan2(-d[1], np.hypot(d[0], d[2])))


def test_a_pose_lowers_both_arms_45_degrees_bends_the_elbows_and_keeps_symmetry():
    b = place(humevo.default_genome(), prototype="paper", pose="a-pose")
    j = {n: b.joints[0, k] for k, n in enumerate(PAPER.joint_names)}
    for side in ("l_", "r_"):
        assert arm_angle_below_horizontal(b, PAPER, side, "elbow") == pytest.approx(45, abs=0.5)
        upper = j[side + "elbow"] - j[side + "shoulder"]
        fore = j[side + "wrist"] - j[side + "elbow"]
        cos = upper @ fore / np.linalg.norm(upper) / np.linalg.norm(fore)
        assert np.degrees(np.arccos(cos)) == pytest.approx(25, abs=0.5)
        assert fore[2] > 0.05  # forward, as MakeHuman's base mesh holds them
    assert b.symmetric


def test_relaxed_pose_hangs_the_arms_and_bends_elbows_and_knees():
    b = place(humevo.default_genome(), prototype="paper", pose="relaxed")
    j = {n: b.joints[0, k] for k, n in enumerate(PAPER.joint_names)}
    assert arm_angle_below_horizontal(b, PAPER) > 70
    assert j["l_wrist"][2] > j["l_elbow"][2] + 0.02  # the forearm comes forward
    assert j["l_ankle"][2] < j["l_knee"][2] - 0.02  # the shank goes back
    assert j["l_wrist"][0] > j["l_hip"][0] + 0.1  # hands clear of the thighs


def loops(mesh, height: float) -> int:
    """Closed loops of the mesh's section by the plane y = height."""
    lines = trimesh.intersections.mesh_plane(mesh.to_trimesh(), [0, 1, 0], [0, height, 0])
    ends = np.round(lines.reshape(-1, 3), 6)
    _, ids = np.unique(ends, axis=0, return_inverse=True)
    edges = ids.reshape(-1, 2)
    graph = trimesh.graph.connected_components(edges, nodes=np.unique(ids))
    return len(graph)


def test_relaxed_arms_stay_apart_from_the_trunk_and_legs_from_each_other():
    m = humevo.mesh(humevo.default_genome(), prototype="paper", pose="relaxed",
                    resolution="export")
    b = place(humevo.default_genome(), prototype="paper", pose="relaxed")
    j = {n: b.joints[0, k] for k, n in enumerate(PAPER.joint_names)}
    assert loops(m, float(j["l_elbow"][1])) == 3  # trunk and two arms
    mid_thigh = float((j["l_hip"][1] + j["l_knee"][1]) / 2)
    assert loops(m, mid_thigh) == 4  # two thighs and two hands
    tm = m.to_trimesh()
    assert tm.is_watertight and tm.euler_number == 2


def installed_prototypes():
    return [p for p in humevo.PROTOTYPES
            if resources.files("humevo.data").joinpath(
                dict(paper="prototype.json").get(p, f"{p}-prototype.json")).is_file()]


@pytest.mark.parametrize("prototype", installed_prototypes())
@pytest.mark.parametrize("pose", humevo.POSES)
def test_every_prototype_and_pose_meshes_one_closed_genus_0_body(prototype, pose):
    # Random genomes and the largest figure (all genes 1, 3.5 m) at preview; the smallest
    # (all 0, 0.9 m), whose hands are thinner than a preview voxel, at export. Fingertips
    # thinner than a voxel would leave specks and fingers closer than one would join into
    # loops; the mesher mends such figures (humevo.topology, tested in test_topology.py).
    g = np.vstack([humevo.random_genomes(4, rng=7), np.ones(96)])
    meshes = humevo.mesh(g, prototype=prototype, pose=pose)
    meshes.append(humevo.mesh(np.zeros(96), prototype=prototype, pose=pose,
                              resolution="export"))
    for m in meshes:
        tm = m.to_trimesh()
        assert tm.is_watertight and tm.is_winding_consistent
        assert tm.euler_number == 2
        assert len(tm.split(only_watertight=False)) == 1


def test_posture_genes_apply_on_top_of_a_pose():
    g = humevo.default_genome().copy()
    tilt = humevo.GENE_NAMES.index("posture.pelvic_tilt")
    g2 = g.copy()
    g2[tilt] = 1.0
    a, b = (place(x, prototype="paper", pose="relaxed") for x in (g, g2))
    assert not np.allclose(a.centers, b.centers)
    assert arm_angle_below_horizontal(b, PAPER) > 60


def test_an_asymmetric_pose_is_meshed_whole_and_mirrors_its_mirror_image():
    raise_left = {"l_shoulder": [0, 0, 30]}
    raise_right = {"r_shoulder": [0, 0, -30]}
    a = place(humevo.default_genome(), prototype="paper", pose=raise_left)
    assert not a.symmetric
    ma = humevo.mesh(humevo.default_genome(), prototype="paper", pose=raise_left)
    mb = humevo.mesh(humevo.default_genome(), prototype="paper", pose=raise_right)
    assert ma.to_trimesh().is_watertight
    flipped = np.sort(np.round(mb.vertices * [-1, 1, 1], 4), axis=0)
    np.testing.assert_allclose(np.sort(np.round(ma.vertices, 4), axis=0), flipped, atol=2e-3)


def test_a_quaternion_and_a_rotation_vector_give_the_same_pose():
    q = poses.quat_from_rotvec([0, 0, -60])
    a = place(humevo.default_genome(), prototype="paper", pose={"l_shoulder": list(q)})
    b = place(humevo.default_genome(), prototype="paper", pose={"l_shoulder": (0, 0, -60)})
    np.testing.assert_allclose(a.centers, b.centers, atol=1e-12)


@pytest.mark.parametrize("pose, error, match", [
    ("cartwheel", ValueError, "pose must be one of"),
    ({"l_tail": [0, 0, 1]}, ValueError, "unknown joint 'l_tail'"),
    ({"l_elbow": [0, 1]}, ValueError, r"pose\['l_elbow'\] must be 3"),
    ({"l_elbow": [0, 0, 0, 0]}, ValueError, "must not be zero"),
    ({"l_elbow": "up"}, TypeError, r"pose\['l_elbow'\] must be 3"),
    (42, TypeError, "pose must be None"),
    (np.zeros((3, 4)), ValueError, "shape"),
])
def test_bad_poses_are_rejected_with_one_line(pose, error, match):
    with pytest.raises(error, match=match):
        humevo.mesh(humevo.default_genome(), prototype="paper", pose=pose)


def test_quat_from_matrix_inverts_quat_to_matrix():
    rng = np.random.default_rng(5)
    q = rng.normal(size=(500, 4))
    q /= np.linalg.norm(q, axis=1, keepdims=True)
    q[:4] = [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1]]  # 0 and 180 degrees
    back = poses.quat_from_matrix(poses.quat_to_matrix(q))
    assert np.all(back[:, 0] >= 0)
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=1)), 1.0, atol=1e-12)
