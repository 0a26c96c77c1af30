import numpy as np
import pytest

import humevo
from humevo.model import Model, load_designer_data, load_prototype_data
from humevo.refine import cut_plane, detail_specs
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
    assert [s["name"] for s in detail_specs(model.prototype_data, 0.005)] == ["head"]
    m = humevo.mesh(humevo.genome_from_mapping({"age": 1.0}), model=model,
                    resolution="export", pose=pose)
    assert one_sphere(m)
    top = m.vertices[:, 1] > m.vertices[:, 1].max() - 0.1
    assert np.median(edge_lengths(m, top)) < 0.0035


@pytest.mark.parametrize("spec, words", [
    ({**HEAD, "cut": ["vc7", "nape", 0.5]}, "cut joint must be one of"),
    ({**HEAD, "voxel": "fine"}, "expected voxel and up_to in metres"),
    ({**HEAD, "cut": ["vc7", 0.5]}, r"cut as \[joint, joint, fraction\]"),
])
def test_a_bad_detail_entry_names_what_is_wrong(spec, words):
    with pytest.raises(ValueError, match=words):
        humevo.mesh(humevo.default_genome(), model=paper_with(spec), resolution="export")
