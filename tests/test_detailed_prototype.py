"""The detailed prototype's body: fingers, toes, heel, face profile, closed figures, arm span."""

import numpy as np
import pytest
import trimesh

import humevo


@pytest.fixture(scope="module")
def model():
    return humevo.load_model("detailed")


@pytest.fixture(scope="module")
def export_mesh(model):
    """The default detailed figure at export resolution (5 mm), with its placed balls."""
    g = humevo.default_genome()
    return humevo.mesh(g, model=model, resolution="export"), humevo.place(g, model=model)


def _loops(mesh, origin, normal):
    """Closed section curves of ``mesh`` in a plane, each as an (n, 3) array."""
    tm = trimesh.Trimesh(np.array(mesh.vertices), np.array(mesh.faces), process=False)
    path = tm.section(plane_origin=origin, plane_normal=normal)
    return [] if path is None else list(path.discrete)


def test_detailed_has_one_to_two_hundred_fifty_named_balls(model):
    assert 150 <= model.n_balls <= 250
    assert len(set(model.ball_names)) == model.n_balls
    assert model.n_segments == 19
    assert model.is_symmetric


@pytest.mark.parametrize("side", ["l", "r"])
def test_section_across_the_fingers_shows_four_loops(model, export_mesh, side):
    mesh, bodies = export_mesh
    names = model.ball_names
    ring = bodies.centers[0, names.index(f"{side}_ring_middle")]
    wrist = bodies.joints[0, model.segment_names.index(f"{side}_hand")]
    # A plane across the fingers (normal along the arm), through the ring finger's middle phalanx.
    loops = _loops(mesh, ring, np.array([1.0, 0.0, 0.0]))
    near_hand = [c for c in loops
                 if np.linalg.norm(c.mean(axis=0)[1:] - wrist[1:]) < 0.08]
    assert len(near_hand) == 4


@pytest.mark.parametrize("side", ["l", "r"])
def test_section_behind_the_toe_tips_shows_five_toes(model, export_mesh, side):
    mesh, bodies = export_mesh
    names = model.ball_names
    big = bodies.centers[0, names.index(f"{side}_big_toe_tip")]
    little = bodies.centers[0, names.index(f"{side}_little_toe")]
    ankle = bodies.joints[0, model.segment_names.index(f"{side}_foot")]
    # An upright plane along the line of the toe tips, 6 mm behind the big toe's tip ball.
    along = (little - big) * np.array([1.0, 0.0, 1.0])
    normal = np.array([along[2], 0.0, -along[0]]) / np.linalg.norm(along)
    normal *= np.sign(normal[2])  # facing forwards
    loops = _loops(mesh, big - 0.006 * normal, normal)
    toes = [c for c in loops if np.linalg.norm(c.mean(axis=0)[[0, 2]] - ankle[[0, 2]]) < 0.25
            and c[:, 1].max() < ankle[1]]
    assert len(toes) == 5
    widths = [np.ptp(c @ (along / np.linalg.norm(along))) for c in toes]
    assert max(widths) == widths[int(np.argmin([np.abs(c[:, 0]).mean() for c in toes]))]


def test_heel_is_behind_the_ankle_and_toes_ahead(model, export_mesh):
    mesh, bodies = export_mesh
    ankle = bodies.joints[0, model.segment_names.index("l_foot")]
    v = np.asarray(mesh.vertices)
    foot = v[(np.abs(v[:, 0] - ankle[0]) < 0.06) & (v[:, 1] < ankle[1])]
    assert foot[:, 2].min() < ankle[2] - 0.03
    assert foot[:, 2].max() > ankle[2] + 0.15


def _profile(v, heights, half_width=0.004):
    """Front-most Z of the mid-sagittal section at each height (NaN where empty)."""
    mid = v[np.abs(v[:, 0]) < half_width]
    out = np.full(len(heights), np.nan)
    for k, y in enumerate(heights):
        row = mid[np.abs(mid[:, 1] - y) < 0.003]
        if len(row):
            out[k] = row[:, 2].max()
    return out


def test_nose_and_chin_stand_out_of_the_mid_sagittal_profile(model, export_mesh):
    mesh, bodies = export_mesh
    v = np.asarray(mesh.vertices)
    skullbase = bodies.joints[0, model.segment_names.index("head")]
    top = v[:, 1].max()
    face = np.arange(skullbase[1] - 0.13, top, 0.002)
    z = _profile(v, face)
    assert not np.isnan(z).any()
    # The nose: the profile's most forward point in the face, ahead of the brow
    # above it and of the upper lip below it.
    upper = face > skullbase[1] - 0.03
    nose = np.flatnonzero(upper)[np.argmax(z[upper])]
    assert z[nose] - z[min(nose + 12, len(z) - 1)] > 0.006  # 24 mm up: the nasion, set back
    assert z[nose] - z[nose - 10] > 0.006  # 20 mm down: under the nose
    # The chin: the front of the face 50-75 mm below the nose tip (below the lips), well
    # ahead of the throat 34 mm under it.
    low = (face < face[nose] - 0.05) & (face > face[nose] - 0.075)
    chin = np.flatnonzero(low)[np.argmax(z[low])]
    assert z[chin] - z[chin - 17] > 0.02


def test_random_detailed_figures_are_closed(model):
    genomes = humevo.random_genomes(6, rng=np.random.default_rng(11))
    for m in humevo.mesh(genomes, model=model, resolution="preview"):
        tm = m.to_trimesh()
        assert tm.is_watertight
        assert tm.is_winding_consistent
        assert tm.volume > 0.03


def test_high_level_extremes_are_one_closed_genus_0_piece_at_export_in_a_pose(model):
    # the blind judge's figures: the ten ends of the high-level genes, meshed as it meshes
    # them; fine features (the line between the lips) can open a tunnel at one end only
    ends = [{gene: end} for gene in ("weight", "height", "muscle", "age", "gender")
            for end in (0.0, 1.0)]
    genomes = np.stack([humevo.genome_from_mapping(e) for e in ends])
    meshes = humevo.mesh(genomes, model=model, resolution="export", pose="a-pose")
    for e, m in zip(ends, meshes, strict=True):
        tm = m.to_trimesh()
        assert tm.is_watertight, e
        assert (tm.euler_number, len(tm.split(only_watertight=False))) == (2, 1), e


def test_arm_span_is_about_the_stature(model, export_mesh):
    # at export: at preview a fingertip thinner than a voxel is a speck, and dropped
    m, _ = export_mesh
    v = np.asarray(m.vertices)
    span = v[:, 0].max() - v[:, 0].min()
    assert 1.0 <= span / m.height <= 1.06
