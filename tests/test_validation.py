"""The shared argument checks: one message per kind of mistake, wherever it is made."""

import numpy as np
import pytest

import humevo
from humevo.genes import as_genome
from humevo.plotting import shaded_triangles
from humevo.poses import pose_quaternions
from humevo.preference import fit_pairs
from humevo.validation import check_array, check_float, check_indices, check_int


def test_check_array_returns_float64_of_the_shape():
    arr = check_array([[1, 2, 3], [4, 5, 6]], "points", (None, 3))
    assert arr.dtype == np.float64 and arr.shape == (2, 3)


@pytest.mark.parametrize(("value", "shape", "message"), [
    (np.zeros((2, 4)), (None, 3), r"points must have shape \(P, 3\), got shape \(2, 4\)"),
    (np.zeros(3), (None, 3), r"points must have shape \(P, 3\), got shape \(3,\)"),
    (np.zeros((2, 2, 3)), (2, 3), r"points must have shape \(2, 3\), got shape \(2, 2, 3\)"),
    (np.zeros((5, 2, 3, 3)), (..., 4, 3, 3),
     r"points must have shape \(\.\.\., 4, 3, 3\), got shape \(5, 2, 3, 3\)"),
    ([1.0, float("nan")], (2,), r"points must be finite, got NaN or inf"),
])
def test_check_array_wrong_shape_or_values_is_one_value_error(value, shape, message):
    with pytest.raises(ValueError, match=message):
        check_array(value, "points", shape, labels={0: "P"})


@pytest.mark.parametrize("value", ["abc", [[1, 2], [3, None]], np.array([True, False]), None])
def test_check_array_non_numbers_are_a_type_error(value):
    with pytest.raises(TypeError, match=r"^points must be a numeric array of shape \(2,\), got "):
        check_array(value, "points", (2,))


def test_check_array_batch_axes_are_free():
    assert check_array(np.zeros((7, 5, 4, 3, 3)), "r", (..., 4, 3, 3)).shape == (7, 5, 4, 3, 3)
    assert check_array(np.zeros((4, 3, 3)), "r", (..., 4, 3, 3)).shape == (4, 3, 3)


def test_scalar_checks_name_the_argument_and_show_the_value():
    with pytest.raises(ValueError, match=r"^population must be an integer >= 1, got 0$"):
        check_int(0, "population", lo=1)
    with pytest.raises(TypeError, match=r"^rate must be a "):
        check_float("fast", "rate")
    with pytest.raises(ValueError, match=r"index 12 out of range for population of 12"):
        check_indices([3, 12], "selected", 12)


def test_one_genome_has_one_message():
    assert as_genome(np.full(96, 0.5)).shape == (96,)
    with pytest.raises(ValueError, match=r"^genome must have shape \(96,\), got shape \(2, 96\)$"):
        as_genome(np.full((2, 96), 0.5))


def test_public_array_arguments_use_the_shared_check():
    """Wrong shapes typed into plotting, poses, the rig and the taste model read alike."""
    model = humevo.load_model("paper")
    v = np.array([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])
    with pytest.raises(ValueError, match=r"^normals must have shape \(3, 3\), got shape \(2, 3\)$"):
        shaded_triangles(v, np.array([[0, 1, 2]]), normals=np.zeros((2, 3)))
    with pytest.raises(ValueError, match=rf"^pose must have shape \({model.n_segments}, 4\)"):
        pose_quaternions(np.zeros((3, 4)), model)
    with pytest.raises(TypeError, match=r"^blocks\[0\] must be a numeric array of shape \(P, "):
        fit_pairs(["not numbers"])
