"""Kernel-side tests of saving from the widget: files, the Save panel, autosave, resume."""

import json

import numpy as np
import pytest
import trimesh
from humevo.widgets import Evolver

from humevo.evolution import Evolution


@pytest.fixture
def evo():
    return Evolver(population=6, seed=1)


@pytest.mark.parametrize("suffix", [".glb", ".obj", ".stl"])
def test_save_figure(evo, tmp_path, suffix):
    path = evo.save_figure(1, tmp_path / f"figure{suffix}", resolution=0.012)
    loaded = trimesh.load(path, force="mesh")
    assert loaded.is_watertight
    assert 1.4 < loaded.bounds[1, 1] - loaded.bounds[0, 1] < 2.2


def test_save_selected_button_and_session(evo, tmp_path):
    panel = evo.saving
    panel.save_selected_button.click()  # nothing selected: one sentence, beside the button
    assert "Select the figures to save first" in panel.message.value
    evo.selected = [0, 4]
    panel.folder.value = str(tmp_path)
    panel.name.value = "{generation}-f{index}"
    panel.format.value = "STL"
    panel.save_selected_button.click()
    assert evo.last_error is None
    assert sorted(p.name for p in tmp_path.iterdir()) == ["g0-f0.stl", "g0-f4.stl"]
    assert str(tmp_path / "g0-f4.stl") in panel.message.value and "STL" in panel.message.value
    panel.session_path.value = str(tmp_path / "session.json")
    panel.save_session_button.click()
    data = json.loads((tmp_path / "session.json").read_text())
    assert data["format"] == "humevo-session"
    assert panel.message.value == ""  # the old message cleared
    assert str(tmp_path / "session.json") in panel.session_message.value


def test_autosave_to_path(tmp_path):
    path = tmp_path / "run.json"
    evo = Evolver(population=4, seed=3, path=path)
    evo.selected = [1]
    evo.next_button.click()
    loaded = Evolution.load(path, autosave=False)
    assert loaded.generation == 1
    np.testing.assert_array_equal(loaded.ask(), evo.population)
    again = Evolver(run=loaded)
    assert again.view.count == 4


def test_resume_continues_an_autosaved_session_after_a_crash(tmp_path):
    path = tmp_path / "s.json"
    first = Evolver.resume(path, population=6, seed=4)
    first.selected = [1, 4]
    first.next_button.click()
    first.edit(2)
    first.set_gene("height", 0.9)
    first.editor.apply_button.click()
    saved = first.population
    del first  # the kernel dies; the cell is run again
    again = Evolver.resume(path, population=6, seed=4)
    np.testing.assert_array_equal(again.population, saved)
    assert again.run.generation == 2 and again.run.current.kind == "edit"
    again.selected = [0]
    again.next_button.click()
    assert Evolution.load(path).generation == 3


def test_widget_whose_session_changed_elsewhere_says_so_and_does_not_clobber_it(tmp_path):
    path = tmp_path / "s.json"
    evo = Evolver.resume(path, population=4, seed=2)
    other = Evolution.load(path)  # e.g. `humevo next` in a terminal, meanwhile
    other.tell([0])
    on_disk = path.read_bytes()
    evo.selected = [1]
    evo.next_button.click()
    # one plain sentence beside the button, no traceback
    assert "was changed by another process" in evo.message.value
    assert type(evo.last_error).__name__ == "SessionChangedError"
    assert evo.output.outputs == ()
    assert path.read_bytes() == on_disk  # the other writer's generation is kept
    assert evo.run.generation == 0 and len(evo.run.history) == 1  # and nothing half-done
    assert list(evo.selected) == [1]


def test_save_panel_offers_a_rigged_glb(evo, tmp_path):
    pygltflib = pytest.importorskip("pygltflib")
    panel = evo.saving
    assert "GLB with skeleton (rigged)" in panel.format.options
    panel.format.value = "GLB with skeleton (rigged)"
    path = evo.save_figure(2, tmp_path / "rigged.glb", resolution=0.02, rigged=panel.rigged)
    gltf = pygltflib.GLTF2().load(str(path))
    assert len(gltf.skins) == 1 and gltf.animations  # a skeleton and its walk
    assert panel.format_name == "GLB, rigged"
