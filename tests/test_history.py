"""Kernel-side tests of the widget's history line: back, forward, jumps, names, kept parents."""

import numpy as np
import pytest
from humevo.widgets import Evolver


@pytest.fixture
def evo():
    return Evolver(population=6, seed=1)


def test_kept_parents_are_marked(evo):
    evo.selected = [2, 5]
    evo.next_button.click()
    np.testing.assert_array_equal(evo.population[0], evo.run.history[0].genomes[2])  # elitism
    np.testing.assert_array_equal(evo.population[1], evo.run.history[0].genomes[5])
    assert evo.view.labels()[:3] == ["0*", "1*", "2"]
    assert "kept" in evo.status.value


def test_history_back_forward_jump_and_names(evo):
    from humevo.widgets.history import record_names

    evo.selected = [1]
    evo.next_button.click()           # history 1: generation 1
    evo.edit(2)
    evo.set_gene("age", 0.1)
    evo.apply_edit()                  # history 2: an edit of generation 1
    assert evo.generation_name == "generation 1, edit 1"
    evo.selected = [3]
    evo.next_button.click()           # history 3: generation 2
    evo.history.back_button.click()
    evo.history.back_button.click()   # back to generation 1, before the edit
    assert evo.generation_name == "generation 1" and evo.selected == []
    evo.history.forward_button.click()
    assert evo.generation_name == "generation 1, edit 1" and evo.selected == [3]
    evo.history.forward_button.click()
    assert evo.generation_name == "generation 2"
    assert evo.history.forward_button.disabled
    shown = [b.description for b in evo.history.buttons if b.layout.display != "none"]
    assert shown == ["0", "1", "1 edit 1", "2"]
    evo.history.buttons[1].click()    # jump to generation 1; the line ahead stays shown
    assert evo.run.generation == 1
    assert [b.button_style for b in evo.history.buttons[:4]] == ["", "primary", "", ""]
    evo.selected = [0]
    evo.next_button.click()           # a second breed from generation 1: a branch
    assert evo.generation_name == "generation 2b"
    names = record_names(evo.run.history)
    assert [n.tag for n in names] == ["g0", "g1", "g1e1", "g2", "g2b"]
    with pytest.raises(ValueError, match="no forward"):
        evo.forward()
