"""Kernel-side tests of the figure editor (no browser): live re-meshing, checked gene
values, applying, discarding and switching figures."""

import numpy as np
import pytest
from humevo.widgets import Evolver


@pytest.fixture
def evo():
    return Evolver(population=6, seed=1)


def test_editor_gene_values_are_checked_not_clamped(evo):
    evo.edit(1)
    before = evo.editor.genome.copy()
    with pytest.raises(ValueError, match=r"^value must be a finite number in \[0, 1\], got 1.5$"):
        evo.set_gene("height", 1.5)  # a slider alone would clamp it to 1 without a word
    with pytest.raises(TypeError, match="^value must be a real number, got str '0.5'$"):
        evo.set_gene("height", "0.5")
    with pytest.raises(ValueError, match=r"^gene must be an integer in \[0, 95\], got 96$"):
        evo.set_gene(96, 0.5)
    with pytest.raises(ValueError, match="^unknown gene name 'hieght'"):
        evo.set_gene("hieght", 0.5)
    np.testing.assert_array_equal(evo.editor.genome, before)
    with pytest.raises(TypeError, match="^run must be a humevo Evolution, got str$"):
        Evolver("session.json")


def test_editor_updates_live_and_goes_back(evo):
    before = evo.view.figure_vertices(2)
    evo.selected = [2]
    evo.edit(2)
    assert evo.editing == 2 and evo.view.edited() == [2]
    assert evo.view.states()[2] == "selected"  # still visibly selected while edited
    assert len(evo.editor.sliders) == 96  # every gene once
    evo.set_gene("height", 0.95)
    live = evo.view.figure_vertices(2)
    assert live[:, 1].max() > before[:, 1].max() + 0.05
    assert evo.run.generation == 0  # not applied yet
    evo.editor.apply_button.click()
    assert evo.run.current.kind == "edit"
    assert evo.population[2, 92] == pytest.approx(0.95)
    assert evo.editing is None
    assert evo.view.edited() == [2] and evo.view.states()[2] == "selected"
    assert evo.generation_name == "generation 0, edit 1"  # not a new generation number


def test_opening_a_figure_in_the_editor_changes_no_gene(evo):
    # The browser puts every slider the kernel sets on its step (0.339 -> 0.34) and sends
    # that value back, as it does a person's move; set_state is how such a message arrives.
    evo.edit(3)
    original = evo.population[3]
    runs = evo.display.preview_runs
    for slider in evo.editor.sliders.values():
        slider.set_state({"value": round(slider.value, 2)})
    assert not evo.editor.dirty
    np.testing.assert_array_equal(evo.editor.genome, original)
    assert evo.display.preview_runs == runs  # and nothing was re-meshed
    # a move by one step is an edit
    slider = evo.editor.sliders[92]
    moved = round(slider.value, 2) + (0.01 if slider.value < 0.5 else -0.01)
    slider.set_state({"value": moved})
    assert evo.editor.dirty and evo.editor.genome[92] == pytest.approx(moved)
    # set_gene keeps the exact value, also when it is less than a step away
    evo.set_gene(91, original[91] + 0.001)
    assert evo.editor.genome[91] == pytest.approx(original[91] + 0.001)


def test_editor_close_discards(evo):
    original = evo.population[1].copy()
    evo.edit(1)
    evo.set_gene(0, 0.0)
    evo.editor.close_button.click()  # asks before dropping the change
    assert evo.editing == 1 and "Discard your changes to figure 1" in evo.confirm_bar.text.value
    evo.confirm_bar.yes.click()
    assert evo.editing is None and evo.run.generation == 0
    np.testing.assert_array_equal(evo.population[1], original)
    assert evo.view.states()[1] == "normal" and evo.view.edited() == []


def test_save_this_figure_from_the_editor(evo, tmp_path):
    evo.saving.folder.value = str(tmp_path)
    evo.edit(3)  # nothing selected: the editor's button saves the figure it shows
    evo.set_gene("height", 0.9)
    evo.editor.save_button.click()
    path = tmp_path / "humevo-g0-figure3-edited.glb"
    assert path.exists() and evo.last_error is None
    assert str(path) in evo.editor_message.value and "GLB" in evo.editor_message.value
    assert "kB" in evo.editor_message.value or "MB" in evo.editor_message.value
    evo.saving.folder.value = str(tmp_path / "missing")
    evo.editor.save_button.click()
    assert "does not exist" in evo.editor_message.value
    assert str(path) not in evo.editor_message.value and evo.output.outputs == ()


def test_switching_figures_while_editing(evo):
    evo.click_mode = "edit"
    evo.view.pick(3)
    assert evo.editing == 3 and "Editing figure 3 of generation 0" in evo.editor.title.value
    evo.view.pick(5)                  # nothing changed yet: switches at once
    assert evo.editing == 5 and "Editing figure 5" in evo.editor.title.value
    np.testing.assert_array_equal(evo.editor.genome, evo.population[5])
    evo.set_gene("weight", 0.95)
    evo.view.pick(1)                  # an edit not applied: asks first
    assert evo.editing == 5 and "figure 5" in evo.confirm_bar.text.value
    evo.confirm_bar.no.click()
    assert evo.editing == 5 and evo.editor.dirty
    evo.view.pick(1)
    evo.confirm_bar.yes.click()
    assert evo.editing == 1 and not evo.editor.dirty
    assert "Editing figure 1" in evo.editor.title.value
    original = evo.run.history[0].genomes[5]
    np.testing.assert_array_equal(evo.population[5], original)  # the edit was dropped
    assert evo.view.edited() == [1]
