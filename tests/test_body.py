import numpy as np
import pytest

import humevo
from humevo.genes import GENE_INDEX
from humevo.model import Model, default_model, load_designer_data, load_prototype_data

MODEL = default_model()
SEG = {name: i for i, name in enumerate(MODEL.segment_names)}
BALL = {name: i for i, name in enumerate(MODEL.ball_names)}


def genome(**genes):
    g = humevo.default_genome()
    for name, value in genes.items():
        g[GENE_INDEX[name.replace("__", ".")]] = value
    return g


def test_prototype_has_35_balls_in_19_segments_rooted_at_pelvis():
    assert MODEL.n_balls == 35 and MODEL.n_segments == 19
    assert MODEL.segment_names[0] == "pelvis" and MODEL.segment_parent[0] == -1
    assert all(MODEL.segment_parent[s] < s for s in range(1, 19))  # topological order
    for joint in ["sacroiliac", "vl5", "skullbase", "l_shoulder", "r_elbow", "l_wrist",
                  "r_hip", "l_knee", "r_ankle"]:
        assert joint in MODEL.joint_names
    assert set(np.bincount(MODEL.ball_segment, minlength=19)) <= {1, 2, 3, 4}


def test_default_genome_reproduces_the_prototype_exactly():
    bodies = humevo.place(humevo.default_genome())
    np.testing.assert_allclose(bodies.centers[0], MODEL.ball_center, atol=1e-12)
    np.testing.assert_allclose(bodies.joints[0], MODEL.joint_rest, atol=1e-12)
    np.testing.assert_allclose(bodies.segment_scale, 1.0)
    np.testing.assert_allclose(bodies.world_from_segment[0], np.broadcast_to(np.eye(3), (19, 3, 3)))


def test_rest_pose_is_laterally_symmetric():
    bodies = humevo.place(humevo.random_genomes(4, rng=0))
    for name in MODEL.ball_names:
        if name.startswith("l_"):
            left, right = BALL[name], BALL["r_" + name[2:]]
            mirrored = bodies.centers[:, right] * [-1, 1, 1]
            np.testing.assert_allclose(bodies.centers[:, left], mirrored, atol=1e-12)
    centre = [i for i, n in enumerate(MODEL.ball_names) if not n.startswith(("l_", "r_"))]
    np.testing.assert_allclose(bodies.centers[:, centre, 0], 0.0, atol=1e-12)


def test_scaling_the_thigh_keeps_the_hip_and_moves_the_knee():
    short = humevo.place(genome(segment__thigh__length=0.0))
    base = humevo.place(humevo.default_genome())
    lift = base.joints[0, SEG["l_thigh"]] - short.joints[0, SEG["l_thigh"]]
    # the figure is re-grounded, so compare relative to the hip joint
    hip, knee, ankle = SEG["l_thigh"], SEG["l_calf"], SEG["l_foot"]
    thigh0 = base.joints[0, hip] - base.joints[0, knee]
    thigh1 = short.joints[0, hip] - short.joints[0, knee]
    s = short.segment_scale[0, hip, 1]
    assert s == pytest.approx(humevo.scale_from_gene(0.25, MODEL.segment_s_max[9]))
    np.testing.assert_allclose(thigh1, thigh0 * [1, s, 1], atol=1e-12)
    # the calf follows the knee unchanged in length
    np.testing.assert_allclose(short.joints[0, knee] - short.joints[0, ankle],
                               base.joints[0, knee] - base.joints[0, ankle], atol=1e-12)
    # the pelvis (parent) is untouched relative to the hip joint
    np.testing.assert_allclose(short.joints[0, hip] - short.joints[0, SEG["pelvis"]],
                               base.joints[0, hip] - base.joints[0, SEG["pelvis"]], atol=1e-12)
    assert lift[1] > 0  # the whole body came down to keep the feet on the ground


def test_arm_length_runs_along_x_and_foot_length_along_z():
    long = humevo.place(genome(segment__forearm__length=1.0, segment__foot__length=1.0))
    assert long.segment_scale[0, SEG["l_forearm"], 0] > 1.0
    assert long.segment_scale[0, SEG["l_forearm"], 1] == 1.0
    assert long.segment_scale[0, SEG["l_foot"], 2] > 1.0
    hand = humevo.place(genome(segment__hand__depth=1.0))
    assert hand.segment_scale[0, SEG["l_hand"], 1] > 1.0  # hand depth is Y (palm down)


def test_posture_tilts_the_pelvis_and_keeps_legs_vertical():
    tilted = humevo.place(genome(posture__pelvic_tilt=1.0))
    rot = tilted.world_from_segment[0]
    assert rot[SEG["pelvis"], 2, 1] > 0.2  # pitched forward ~16 degrees
    np.testing.assert_allclose(rot[SEG["l_thigh"]], np.eye(3), atol=1e-12)
    arched = humevo.place(genome(posture__back_arch=0.0))
    assert arched.world_from_segment[0, SEG["upper_trunk"], 2, 1] > 0.2  # slouch


def test_model_can_be_changed_as_data_and_passed_back():
    proto, designer = load_prototype_data(), load_designer_data()
    proto["metaballs"][0]["radii"] = [0.2, 0.085, 0.1]
    designer["segment_s_max"]["thigh"] = 2.0
    model = Model.from_data(proto, designer)
    assert model.ball_radii[0, 0] == 0.2 and model.segment_s_max[9] == 2.0
    assert default_model().ball_radii[0, 0] != 0.2  # the shipped model is untouched
    m = humevo.mesh(humevo.default_genome(), model=model)
    assert np.ptp(m.vertices[:, 0]) > 1.0  # still meshes
    designer["high_level"]["weight"]["no.such.gene"] = [1, 0, 1]
    with pytest.raises(ValueError, match="no.such.gene"):
        Model.from_data(None, designer)


def test_chest_pair_widens_moves_out_and_rolls_as_mirror_images():
    designer = load_designer_data()
    chest = designer["chest"]
    chest["attributes"] += ["width_scale", "out_m", "roll_deg"]
    chest["default"] += [1.0, 0.0, 0.0]
    chest["size"] = {"width_scale": [1.0, 1.0, 2.0], "out_m": [1.0, 0.0, 0.02],
                     "roll_deg": [1.0, 0.0, 30.0]}
    model = Model.from_data(None, designer)
    bodies = humevo.place(np.stack([genome(), genome(chest__size=1.0)]), model=model)
    left, right = BALL["l_chest"], BALL["r_chest"]
    world_from_ball = np.linalg.inv(bodies.local_from_world)
    # out_m moves each ball away from the midline
    np.testing.assert_allclose(bodies.centers[1, left] - bodies.centers[0, left],
                               [0.02, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(bodies.centers[1, right] - bodies.centers[0, right],
                               [-0.02, 0.0, 0.0], atol=1e-12)
    # width_scale doubles the ball's own x axis; roll_deg turns it 30 degrees about Z,
    # its outer end up on both sides
    axis0, axis1 = world_from_ball[0, left, :, 0], world_from_ball[1, left, :, 0]
    assert np.linalg.norm(axis1) == pytest.approx(2.0 * np.linalg.norm(axis0))
    turn = np.degrees(np.arctan2(axis1[1], axis1[0]) - np.arctan2(axis0[1], axis0[0]))
    assert turn == pytest.approx(30.0)
    mirror = np.diag([-1.0, 1.0, 1.0])
    np.testing.assert_allclose(world_from_ball[1, right],
                               mirror @ world_from_ball[1, left] @ mirror, atol=1e-12)


def _visible(bodies, ball, axis):
    return bodies.half_extent[:, ball, axis] / MODEL.support_factor[ball]


def test_high_level_genes_move_measurements_the_intended_way():
    lo, hi = 0.0, 1.0
    # height: short / tall
    short, tall = (humevo.mesh(genome(height=v)) for v in (lo, hi))
    assert tall.height > humevo.mesh(humevo.default_genome()).height + 0.1 > short.height + 0.2
    # weight: thin / heavy (volume)
    thin, heavy = (humevo.mesh(genome(weight=v)).to_trimesh().volume for v in (lo, hi))
    assert heavy > 1.3 * thin
    # muscle: weak / strong upper arms and shoulders
    ws = humevo.place(np.stack([genome(muscle=lo), genome(muscle=hi)]))
    for name in ("l_biceps", "l_deltoid"):
        weak, strong = _visible(ws, BALL[name], 1)
        assert strong > 1.2 * weak
    # age: young has a bigger head relative to stature; old slouches
    young_old = humevo.place(np.stack([genome(age=lo), genome(age=hi)]))
    heights = [humevo.mesh(genome(age=v)).height for v in (lo, hi)]
    head = _visible(young_old, BALL["cranium"], 1)
    assert head[0] / heights[0] > 1.15 * head[1] / heights[1]
    assert young_old.world_from_segment[1, SEG["upper_trunk"], 2, 1] > \
        young_old.world_from_segment[0, SEG["upper_trunk"], 2, 1]
    # gender: female has wider hips for her shoulders, and a larger chest pair
    fm = humevo.place(np.stack([genome(gender=lo), genome(gender=hi)]))
    hips = _visible(fm, BALL["pelvis"], 0)
    shoulders = fm.joints[:, SEG["l_upper_arm"], 0]
    assert hips[0] / shoulders[0] > 1.2 * hips[1] / shoulders[1]
    chest = _visible(fm, BALL["l_chest"], 2)
    assert chest[0] > 1.5 * chest[1]


def test_chest_genes_that_thin_the_chest_together_never_flatten_it_to_nothing():
    # the detailed designer's size and depth genes both thin the chest pair's depth; at 0
    # each, their offsets added up to a depth scale of 0, a ball with no inverse map
    # (humevo.mesh raised "Singular matrix" for 2 of 20 random genomes)
    model = humevo.load_model("detailed")
    flat = humevo.genome_from_mapping({"chest.size": 0.0, "chest.depth": 0.0})
    bodies = humevo.place(flat, model=model)
    assert np.isfinite(bodies.local_from_world).all()
    m = humevo.mesh(flat, model=model)
    assert len(m.vertices) - len(m.faces) // 2 == 2
