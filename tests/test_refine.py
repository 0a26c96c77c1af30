import numpy as np
import pytest

import humevo
from humevo.model import Model, load_designer_data, load_prototype_data
from humevo.refine import _closed, _cut, _walk, cut_plane, detail_specs
from humevo.topology import pieces

HEAD = {"name": "head", "cut": ["vc7", "skullbase", 0.5], "voxel": 0.003, "up_to": 0.006}


def paper_with(*details):
    proto = load_prototype_data("paper")
    proto["detail"] = list(details)
    return Model.from_data(proto, load_designer_data("paper"), name="paper")


def one_sphere(m):
    return len(m.vertices) - len(m.faces) // 2 == 2 and pieces(m.faces, len(m.vertices)) == 1


def edge_lengths(m, keep):
    f = m.faces[keep[m.faces].all(axis=1)]
    return np.linalg.norm(m.vertices[f[:, 0]] - m.vertices[f[:, 1]], axis=1)


def test_the_head_is_meshed_finer_and_stitched_into_one_closed_body():
    model = paper_with(HEAD)
    g = humevo.default_genome()
    plain = humevo.mesh(g, prototype="paper", resolution="export")
    fine = humevo.mesh(g, model=model, resolution="export")
    assert one_sphere(fine)
    point, normal = cut_plane(humevo.place(g, model=model), 0, model.joint_names, HEAD)
    above = (fine.vertices - point) @ normal > 0.01
    below = (fine.vertices - point) @ normal < -0.01
    # marching-cubes edges are at most a voxel's diagonal: 3 mm above the cut, 5 mm below
    assert np.median(edge_lengths(fine, above)) < 0.7 * np.median(edge_lengths(fine, below))
    # below the cut the body is the plain mesh's, vertex for vertex
    plain_below = np.asarray(plain.vertices)[(plain.vertices - point) @ normal < -0.01]
    np.testing.assert_array_equal(np.sort(plain_below, axis=0),
                                  np.sort(np.asarray(fine.vertices)[below], axis=0))
    # the normals of the cut's new vertices are interpolated and unit length too
    np.testing.assert_allclose(np.linalg.norm(fine.normals, axis=1), 1.0, atol=1e-3)


def test_preview_is_never_refined():
    g = humevo.random_genomes(2, rng=4)
    a = humevo.mesh(g, prototype="paper")
    b = humevo.mesh(g, model=paper_with(HEAD))
    for x, y in zip(a, b, strict=True):
        np.testing.assert_array_equal(x.faces, y.faces)
    assert detail_specs({"detail": [HEAD]}, humevo.RESOLUTIONS["preview"]) == []
    assert detail_specs({"detail": [HEAD]}, humevo.RESOLUTIONS["export"]) == [HEAD]


def test_a_cut_that_is_not_one_loop_keeps_the_body_as_it_was():
    # a plane across the left thigh also cuts the right one: two rims, so no refinement
    thighs = {"name": "thigh", "cut": ["l_hip", "l_knee", 0.5], "voxel": 0.003, "up_to": 0.006}
    g = humevo.default_genome()
    plain = humevo.mesh(g, prototype="paper", resolution="export")
    same = humevo.mesh(g, model=paper_with(thighs), resolution="export")
    np.testing.assert_array_equal(plain.vertices, same.vertices)
    np.testing.assert_array_equal(plain.faces, same.faces)


@pytest.mark.parametrize("pose", ["a-pose", "relaxed"])
def test_the_detailed_head_is_refined_at_export(pose):
    model = humevo.load_model("detailed")
    assert [s["name"] for s in detail_specs(model.prototype_data, 0.005)] == [
        "head", "left hand", "right hand"]
    m = humevo.mesh(humevo.genome_from_mapping({"age": 1.0}), model=model,
                    resolution="export", pose=pose)
    assert one_sphere(m)
    top = m.vertices[:, 1] > m.vertices[:, 1].max() - 0.1
    assert np.median(edge_lengths(m, top)) < 0.0035


def test_a_cut_within_a_disc_refines_one_thigh_and_keeps_the_other():
    # the plane across the left thigh crosses the right one too, outside the disc
    thigh = {"name": "thigh", "cut": ["l_hip", "l_knee", 0.5], "radius": 0.1,
             "voxel": 0.003, "up_to": 0.006}
    g = humevo.default_genome()
    plain = humevo.mesh(g, prototype="paper", resolution="export")
    fine = humevo.mesh(g, model=paper_with(thigh), resolution="export")
    assert one_sphere(fine)
    point, normal = cut_plane(humevo.place(g, model=paper_with(thigh)), 0,
                              humevo.load_model("paper").joint_names, thigh)
    left = ((fine.vertices - point) @ normal > 0.01) & (fine.vertices[:, 0] > 0)
    assert np.median(edge_lengths(fine, left)) < 0.0035
    right = np.asarray(plain.vertices)[plain.vertices[:, 0] < -0.01]
    np.testing.assert_array_equal(
        np.sort(right, axis=0),
        np.sort(np.asarray(fine.vertices)[fine.vertices[:, 0] < -0.01], axis=0))


@pytest.mark.parametrize("pose", ["a-pose", "relaxed"])
def test_the_detailed_hands_are_refined_at_export_and_the_thighs_are_not(pose):
    # heavy: in relaxed its hands hang nearest the thighs, which the hands' planes cross
    model = humevo.load_model("detailed")
    g = humevo.genome_from_mapping({"weight": 1.0})
    m = humevo.mesh(g, model=model, resolution="export", pose=pose)
    assert one_sphere(m)
    bodies = humevo.place(g, model=model, pose=pose)
    for spec in detail_specs(model.prototype_data, 0.005)[1:]:
        point, normal = cut_plane(bodies, 0, model.joint_names, spec)
        wrist = bodies.joints[0, model.joint_names.index(spec["cut"][1])]
        rel = m.vertices - point
        along = rel @ normal
        off = np.linalg.norm(rel - along[:, None] * normal, axis=1)
        near = (along > 0.01) & (np.linalg.norm(rel, axis=1) < 0.25)
        hand = near & (off < 0.12)
        # a hand's skin: about 2700 vertices at 5 mm spacing, 7400 at 3 mm
        assert hand.sum() > 5000
        assert np.median(edge_lengths(m, hand)) < 0.0035
        # nearer the midline than the wrist, beyond the plane: the thigh, left at 5 mm
        thigh = near & (np.abs(m.vertices[:, 0]) < abs(wrist[0]) - 0.05)
        if pose == "relaxed":
            assert thigh.sum() > 1000
            assert np.median(edge_lengths(m, thigh)) > 0.0045


@pytest.mark.parametrize("spec, words", [
    ({**HEAD, "radius": -0.05}, "radius must be a positive number of metres"),
    ({**HEAD, "cut": ["vc7", "nape", 0.5]}, "cut joint must be one of"),
    ({**HEAD, "voxel": "fine"}, "expected voxel and up_to in metres"),
    ({**HEAD, "cut": ["vc7", 0.5]}, r"cut as \[joint, joint, fraction\]"),
])
def test_a_bad_detail_entry_names_what_is_wrong(spec, words):
    with pytest.raises(ValueError, match=words):
        humevo.mesh(humevo.default_genome(), model=paper_with(spec), resolution="export")


def test_a_first_mesh_whose_handles_are_all_in_the_hands_is_refined_into_one_body():
    # the default's fingers touch between 5 mm samples: the first mesh has handles there,
    # and meshing the hands at 3 mm takes them away without the mesher's second pass
    from humevo.field import grid_for, sample
    from humevo.mesher import Mesh, _join_mirror, _march
    from humevo.refine import refined

    model = humevo.load_model("detailed")
    bodies = humevo.place(humevo.default_genome(), model=model)
    grid = grid_for(bodies, 0, 0.005, half=True)
    first = Mesh(*_join_mirror(*_march(sample(bodies, 0, grid), grid, bodies.iso_level, True)))
    assert len(first.vertices) - len(first.faces) // 2 < 2
    specs = detail_specs(model.prototype_data, 0.005)
    assert refined(first, bodies, 0, model.joint_names, specs) is None  # not a sphere to begin with
    m = Mesh(*refined(first, bodies, 0, model.joint_names, specs, sphere=False))
    assert one_sphere(m)
    # what the head's and hands' regions leave is the first mesh, vertex for vertex
    kept = np.asarray(first.vertices)
    kept = kept[(kept[:, 1] < 1.3) & (np.abs(kept[:, 0]) < 0.3)]
    mine = np.asarray(m.vertices)
    mine = mine[(mine[:, 1] < 1.3) & (np.abs(mine[:, 0]) < 0.3)]
    np.testing.assert_array_equal(np.sort(kept, axis=0), np.sort(mine, axis=0))


def test_a_fine_part_meshed_again_with_its_fingers_apart_is_stitched_in():
    # this figure's 3 mm hand has a handle (fingers touching between fine samples) and is
    # meshed again with the unpaired groups a sample apart, the arm running on past its box
    model = humevo.load_model("detailed")
    g = humevo.random_genomes(12, rng=7)[9]
    m = humevo.mesh(g, model=model, resolution="export", pose="relaxed")
    assert one_sphere(m)
    bodies = humevo.place(g, model=model, pose="relaxed")
    for spec in detail_specs(model.prototype_data, 0.005)[1:]:
        point, normal = cut_plane(bodies, 0, model.joint_names, spec)
        rel = m.vertices - point
        hand = (rel @ normal > 0.01) & (np.linalg.norm(rel, axis=1) < 0.2)
        assert np.median(edge_lengths(m, hand)) < 0.0035


def _step_by_step(a, ta, b, tb):
    """The strip between two loops, one step at a time (what `refine._walk` does at
    once when the angles are sorted)."""
    strip, i, j = [], 0, 0
    while i < len(a) - 1 or j < len(b) - 1:
        if j == len(b) - 1 or (i < len(a) - 1 and ta[i + 1] <= tb[j + 1]):
            strip.append((a[i + 1], a[i], b[j]))
            i += 1
        else:
            strip.append((b[j], b[j + 1], a[i]))
            j += 1
    return np.array(strip).reshape(-1, 3)


def test_the_strip_between_two_rims_is_the_step_by_step_walk():
    rng = np.random.default_rng(3)
    for k in range(300):
        na, nb = rng.integers(3, 30, size=2)
        # angles rounded to few digits, so that ties between the rims occur
        ta = np.sort(np.round(rng.uniform(0, 6.3, na + 1), 1 + k % 3))
        tb = np.sort(np.round(rng.uniform(0, 6.3, nb + 1), 1 + k % 3))
        if k % 4 == 0:
            ta[-1] = ta[-2] - 0.05  # a rim that doubles back: not a merge of sorted angles
        a, b = rng.permutation(50)[:na + 1], 50 + rng.permutation(50)[:nb + 1]
        np.testing.assert_array_equal(_walk(a, ta, b, tb), _step_by_step(a, ta, b, tb))


def test_closed_tells_a_surface_closed_but_for_its_rim():
    m = humevo.mesh(humevo.default_genome(), prototype="paper")
    v, f = np.asarray(m.vertices, np.float64), np.asarray(m.faces).astype(np.intp)
    d = v[:, 1] - 1.2  # above a horizontal plane through the chest
    _, faces, _, rim, _ = _cut(v, f, np.asarray(m.normals), d, d > 0)
    assert _closed(faces, rim)
    flipped = faces.copy()
    flipped[7] = flipped[7, ::-1]
    assert not _closed(flipped, rim)  # wound the wrong way
    assert not _closed(faces[1:], rim)  # a hole
    assert not _closed(np.concatenate([faces, faces[:1]]), rim)  # a face twice
    assert not _closed(faces, rim[1:])  # a rim edge missing


def test_a_stitch_that_would_shut_the_head_off_from_the_body_is_refused():
    # these two random figures' head cuts fold their rims: stitched, the head and the
    # body were two closed pieces touching at rim vertices (Euler characteristic 2, one
    # piece by vertices); refused, the head keeps its coarse mesh and the body is one
    import trimesh

    genomes = humevo.random_genomes(8, rng=np.random.default_rng(11))[[4, 7]]
    for m in humevo.mesh(genomes, prototype="detailed", resolution="export", pose="a-pose"):
        surface = trimesh.Trimesh(m.vertices, m.faces, process=False)
        assert len(surface.split(only_watertight=False)) == 1
        assert surface.is_watertight and surface.euler_number == 2
