import dataclasses

import numpy as np
import pytest

import humevo
from humevo.body import place
from humevo.field import field_at
from humevo.model import Model, default_model, load_prototype_data
from humevo.skinning import Skeleton, segment_field, skin, skin_weights


@pytest.fixture(scope="module")
def rigged():
    return humevo.mesh(humevo.default_genome(), rig=True)


@pytest.mark.parametrize("blend_graph", [True, False], ids=["blend-graph", "all-blend"])
def test_segment_shares_add_up_to_the_summed_field(blend_graph):
    data = load_prototype_data()
    if not blend_graph:
        data.pop("blend", None)
    model = Model.from_data(data)
    g = humevo.random_genomes(2, rng=3)
    bodies = place(g, model)
    meshes = humevo.mesh(g, model=model)
    for i, m in enumerate(meshes):
        pts = np.broadcast_to(m.vertices, (2,) + m.vertices.shape).astype(float)
        parts = segment_field(bodies, i, m.vertices, model)
        assert parts.shape == (len(m.vertices), model.n_segments) and parts.min() >= 0
        summed = sum(field_at(bodies, pts, balls=[b])[i] for b in range(model.n_balls))
        np.testing.assert_allclose(parts.sum(axis=1), summed, rtol=1e-9, atol=1e-12)
        # The surface sits at the iso-level of the (blended) field; the plain sum of the
        # kernels is that field when everything blends, and at least it otherwise.
        blended = field_at(bodies, pts)[i]
        assert np.median(np.abs(blended - bodies.iso_level)) < 0.05
        if blend_graph:
            assert np.all(summed >= blended - 1e-12)
        else:
            np.testing.assert_allclose(summed, blended, rtol=1e-9, atol=1e-12)


def test_skin_weights_keep_the_largest_four_and_normalise():
    shares = np.array([[0.0, 1.0, 3.0, 0.5, 2.0, 0.25],
                       [0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
                       [0.0, 0.0, 0.2, 0.0, 0.0, 0.0]])
    joints, weights = skin_weights(shares, fallback=np.array([0, 5, 0]))
    assert joints.dtype == np.uint16 and weights.dtype == np.float32
    assert joints[0, 0] == 2 and set(joints[0].tolist()) == {1, 2, 3, 4}  # largest first
    by_joint = dict(zip(joints[0].tolist(), weights[0].tolist(), strict=True))
    assert by_joint == pytest.approx({2: 3 / 6.5, 4: 2 / 6.5, 1: 1 / 6.5, 3: 0.5 / 6.5})
    j3, w3 = skin_weights(np.array([[0.1, 0.0, 0.3, 0.2]]), 3)
    np.testing.assert_array_equal(j3[0, 0], 2)
    assert dict(zip(j3[0].tolist(), w3[0].tolist(), strict=True)) == \
        pytest.approx({2: 0.5, 0: 1 / 6, 3: 1 / 3})
    np.testing.assert_array_equal(joints[1], [5, 0, 0, 0])  # no field: the fallback joint
    np.testing.assert_array_equal(weights[1], [1, 0, 0, 0])
    np.testing.assert_array_equal(joints[2], [2, 0, 0, 0])
    np.testing.assert_array_equal(weights.sum(axis=1, dtype=np.float32), 1.0)


@pytest.mark.parametrize("bad, message", [
    (np.ones(3), "shares must be a"), (-np.ones((2, 3)), "shares must be a"),
])
def test_skin_weights_reject_bad_shares(bad, message):
    with pytest.raises(ValueError, match=message):
        skin_weights(bad)


def test_skin_weights_reject_bad_influences():
    with pytest.raises(ValueError, match="influences must be an int from 1 to 4, got 5"):
        skin_weights(np.ones((2, 6)), 5)


def test_mid_segment_vertices_follow_one_joint_and_joints_blend(rigged):
    sk, v = rigged.skeleton, rigged.vertices
    elbow_x = sk.positions[sk.index("l_elbow"), 0]
    wrist_x = sk.positions[sk.index("l_wrist"), 0]
    mid_forearm = np.abs(v[:, 0] - (elbow_x + wrist_x) / 2) < 0.02
    assert mid_forearm.sum() > 10
    assert np.all(rigged.joints[mid_forearm, 0] == sk.index("l_elbow"))
    assert rigged.weights[mid_forearm, 0].min() == pytest.approx(1.0)
    at_elbow = np.abs(v[:, 0] - elbow_x) < 0.01
    pair = {sk.index("l_shoulder"), sk.index("l_elbow")}
    shared = [(set(j[w > 0.1].tolist()) == pair) for j, w in
              zip(rigged.joints[at_elbow], rigged.weights[at_elbow], strict=True)]
    assert np.mean(shared) > 0.5  # the elbow crease blends the upper arm and forearm


def test_weights_mirror_left_to_right(rigged):
    sk, v = rigged.skeleton, rigged.vertices
    swap = np.array([sk.index("r_" + n[2:]) if n.startswith("l_") else
                     sk.index("l_" + n[2:]) if n.startswith("r_") else i
                     for i, n in enumerate(sk.names)])
    dense = np.zeros((len(v), len(sk)))
    np.put_along_axis(dense, rigged.joints.astype(int), rigged.weights, axis=1)
    key = {tuple(p): i for i, p in enumerate(np.round(v, 5).tolist())}
    pairs = [(i, key[(-p[0], p[1], p[2])]) for i, p in enumerate(np.round(v, 5).tolist())
             if p[0] > 0.01 and (-p[0], p[1], p[2]) in key]
    assert len(pairs) > len(v) // 3
    a, b = np.array(pairs).T
    np.testing.assert_allclose(dense[a][:, swap], dense[b], atol=1e-5)


def test_rig_carries_the_skeleton_of_the_figure(rigged):
    sk = rigged.skeleton
    model = default_model()
    assert sk.names == model.joint_names and len(sk) == 19
    assert sk.names[0] == "sacroiliac" and sk.parents[0] == -1
    assert {"l_elbow", "r_elbow", "skullbase", "r_sternoclavicular"} <= set(sk.names)
    np.testing.assert_array_equal(sk.positions, place(humevo.default_genome()).joints[0])
    assert rigged.joints.shape == (len(rigged.vertices), 4)
    assert rigged.weights.shape == (len(rigged.vertices), 4)
    assert not rigged.weights.flags.writeable and not sk.positions.flags.writeable
    with pytest.raises(ValueError, match="joint must be one of sacroiliac"):
        sk.index("elbow")


def test_rig_follows_the_genome():
    g = humevo.random_genomes(3, rng=11)
    meshes = humevo.mesh(g, rig=True)
    bodies = place(g)
    for i, m in enumerate(meshes):
        assert m.rigged
        np.testing.assert_array_equal(m.skeleton.positions, bodies.joints[i])
        np.testing.assert_array_equal(m.skeleton.rotations, bodies.world_from_segment[i])
        np.testing.assert_allclose(m.weights.sum(axis=1), 1.0, atol=1e-6)
    assert not humevo.mesh(g[0]).rigged


def test_rig_must_be_a_bool():
    with pytest.raises(TypeError, match="rig must be True or False, got 'yes'"):
        humevo.mesh(humevo.default_genome(), rig="yes")


def test_posed_skeleton_and_skin(rigged):
    sk = rigged.skeleton
    rest = np.broadcast_to(np.eye(3), (len(sk), 3, 3))
    np.testing.assert_allclose(sk.posed(rest), sk.world_from_joint(), atol=1e-12)
    bind = sk.world_from_joint()
    np.testing.assert_allclose(skin(rigged.vertices, rigged.joints, rigged.weights, bind, bind),
                               rigged.vertices, atol=1e-6)
    # A quarter turn of the left knee about +X swings the ankle backwards about the knee.
    turns = rest.copy()
    turns[sk.index("l_knee")] = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]
    posed = sk.posed(turns)
    knee, ankle = sk.positions[sk.index("l_knee")], sk.positions[sk.index("l_ankle")]
    shin = ankle - knee
    np.testing.assert_allclose(posed[sk.index("l_ankle"), :3, 3],
                               knee + [shin[0], -shin[2], shin[1]], atol=1e-12)
    np.testing.assert_allclose(posed[sk.index("r_ankle")], bind[sk.index("r_ankle")])
    with pytest.raises(ValueError, match=r"rotations must have shape \(\.\.\., 19, 3, 3\)"):
        sk.posed(np.eye(3))


def test_skeleton_turns_from_its_rest_pose():
    eye = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
    quarter = np.array([[0.0, -1, 0], [1, 0, 0], [0, 0, 1]])  # 90 degrees about +Z
    # Bound with the child already turned a quarter about +Z; at rest it points along +X.
    sk = Skeleton(names=("a", "b"), parents=np.array([-1, 0]),
                  positions=np.array([[0.0, 0, 0], [1, 0, 0]]),
                  rotations=np.stack([np.eye(3), quarter]), rest_rotations=eye)
    np.testing.assert_allclose(sk.parent_from_joint()[1, :3, :3], quarter)
    np.testing.assert_allclose(sk.posed(eye)[1, :3, :3], np.eye(3))  # back to rest
    turned = np.stack([quarter, np.eye(3)])  # turn the root: the child swings about it
    np.testing.assert_allclose(sk.posed(turned)[1, :3, 3], [0, 1, 0], atol=1e-15)
    assert not sk.rest_rotations.flags.writeable


def test_posed_mesh_follows_the_skin(rigged):
    sk = rigged.skeleton
    rest = np.broadcast_to(np.eye(3), (len(sk), 3, 3)).copy()
    same = rigged.posed(sk.posed(rest))
    np.testing.assert_allclose(same.vertices, rigged.vertices, atol=1e-6)
    np.testing.assert_allclose(same.normals, rigged.normals, atol=1e-6)
    assert not same.rigged and same.faces is rigged.faces
    rest[sk.index("l_elbow")] = [[0, 0, -1], [0, 1, 0], [1, 0, 0]]  # forearm forward
    bent = rigged.posed(sk.posed(rest))
    hand = rigged.vertices[:, 0] > sk.positions[sk.index("l_wrist"), 0] + 0.02
    assert bent.vertices[hand, 2].min() > 0.2  # the hand came forward
    np.testing.assert_allclose(np.linalg.norm(bent.normals, axis=1), 1.0, atol=1e-5)
    with pytest.raises(ValueError, match="posed needs a rigged mesh"):
        humevo.mesh(humevo.default_genome()).posed(sk.posed(rest))
    with pytest.raises(ValueError, match=r"world_from_joint must have shape \(19, 4, 4\)"):
        rigged.posed(np.eye(4))


def test_a_posed_mesh_is_bound_in_its_pose_and_turns_from_rest():
    from humevo.poses import pose_rotations

    g = humevo.default_genome()
    posed = humevo.mesh(g, pose="relaxed", rig=True)
    sk = posed.skeleton
    placed = place(g, pose="relaxed")
    np.testing.assert_allclose(sk.positions, placed.joints[0])
    # Turning every joint by the pose's rotations from rest gives the bind pose back ...
    turns = pose_rotations("relaxed", default_model())
    np.testing.assert_allclose(sk.posed(turns), sk.world_from_joint(), atol=1e-12)
    # ... and no turn gives the rest pose, where the arms are out again (standing on the
    # ground as the posed figure does, so up to a lift).
    rest = sk.posed(np.broadcast_to(np.eye(3), turns.shape))
    rest_joints = place(g).joints[0]
    np.testing.assert_allclose(rest[:, :3, 3] - rest[0, :3, 3], rest_joints - rest_joints[0],
                               atol=1e-12)
    moved = posed.posed(rest)
    hand = moved.vertices[:, 0] > place(g).joints[0, sk.index("l_wrist"), 0]
    assert hand.sum() > 20  # the relaxed arm hangs; skinned back to rest it is out again


def test_mirrored_half_weighs_like_the_whole():
    from humevo.skinning import _mirrored_half, rig

    model = default_model()
    g = humevo.random_genomes(1, rng=8)[0]
    bodies = place(g)
    assert bodies.symmetric
    m = humevo.mesh(g)
    half = _mirrored_half(m.vertices)
    assert half is not None and len(m.vertices) / 2 < half < 0.6 * len(m.vertices)
    _, joints, weights = rig(bodies, 0, m.vertices, model)  # the half, mirrored
    whole = dataclasses.replace(bodies, symmetric=False)  # weighs every vertex
    _, direct_j, direct_w = rig(whole, 0, m.vertices, model)
    dense = np.zeros((2, len(m.vertices), model.n_segments))
    np.put_along_axis(dense[0], joints.astype(int), weights, axis=1)
    np.put_along_axis(dense[1], direct_j.astype(int), direct_w, axis=1)
    np.testing.assert_allclose(dense[0], dense[1], atol=1e-6)
    # A mesh that is not laid out as mirrored halves is weighed whole, with the same result.
    order = np.random.default_rng(0).permutation(len(m.vertices))
    assert _mirrored_half(m.vertices[order]) is None
    _, j2, w2 = rig(bodies, 0, m.vertices[order], model)
    again = np.zeros((len(m.vertices), model.n_segments))
    np.put_along_axis(again, j2.astype(int), w2, axis=1)
    np.testing.assert_allclose(again, dense[1][order], atol=1e-6)


def test_carving_balls_own_nothing_and_stray_vertices_follow_the_nearest_ball():
    from humevo.skinning import rig

    data = load_prototype_data()
    data["metaballs"].append({"name": "dimple", "segment": "forearm", "mirror": True,
                              "center": [0.63, 1.45, -0.02], "radii": [0.03, 0.02, 0.03],
                              "strength": -0.6})
    model = Model.from_data(data)
    g = humevo.default_genome()
    bodies = place(g, model)
    m = humevo.mesh(g, model=model)
    pts = np.broadcast_to(m.vertices, (1,) + m.vertices.shape).astype(float)
    positive = [b for b in range(model.n_balls) if model.ball_strength[b] > 0]
    assert len(positive) == model.n_balls - 2
    parts = segment_field(bodies, 0, m.vertices, model)
    np.testing.assert_allclose(parts.sum(axis=1),
                               sum(field_at(bodies, pts, balls=[b])[0] for b in positive),
                               rtol=1e-9, atol=1e-12)
    # Points outside every support: past the left hand, behind the right heel.
    wrist = bodies.joints[0, model.joint_names.index("l_wrist")]
    ankle = bodies.joints[0, model.joint_names.index("r_ankle")]
    stray = np.array([wrist + [0.5, 0, 0], ankle + [0.0, 0.0, -0.15]])
    _, joints, weights = rig(bodies, 0, stray, model)
    assert [model.joint_names[j] for j in joints[:, 0]] == ["l_wrist", "r_ankle"]
    np.testing.assert_array_equal(weights[:, 0], 1.0)
