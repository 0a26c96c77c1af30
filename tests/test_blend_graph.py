import numpy as np
import pytest

from humevo.blend_graph import blend_graph


def test_a_chain_joins_its_ends_only_through_the_middle():
    names, ball_group, cliques = blend_graph(["a", "a", "b", "c"], [["a", "b"], ["b", "c"]])
    assert names == ("a", "b", "c")
    np.testing.assert_array_equal(ball_group, [0, 0, 1, 2])
    assert cliques == ((0, 1), (1, 2))


def test_a_bare_name_pairs_each_side_with_its_own():
    names, _, cliques = blend_graph(["l_arm", "r_arm", "l_hand", "r_hand", "trunk"],
                                    [["arm", "hand"], ["trunk", "arm"]])
    named = {frozenset(names[g] for g in c) for c in cliques}
    assert named == {frozenset({"l_arm", "l_hand"}), frozenset({"r_arm", "r_hand"}),
                     frozenset({"trunk", "l_arm"}), frozenset({"trunk", "r_arm"})}


def test_without_pairs_everything_is_one_clique():
    assert blend_graph(["a", "b", "c"], None)[2] == ((0, 1, 2),)


@pytest.mark.parametrize("blend, words", [
    ([["a", "nose"]], "unknown group 'nose'"),
    ([["a"]], "each entry must be a pair"),
    ("a-b", "blend must be a list"),
])
def test_bad_pairs_name_what_is_wrong(blend, words):
    with pytest.raises(ValueError, match=words):
        blend_graph(["a", "b"], blend)
