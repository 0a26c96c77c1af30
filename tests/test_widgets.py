"""Kernel-side tests of the evolution widget (no browser): traits, clicks, files."""

import asyncio

import numpy as np
import pytest
import traitlets as T
import trimesh
from humevo.widgets import Evolver, _display, _three

import humevo
from humevo.evolution import Evolution, Settings


@pytest.fixture
def evo():
    return Evolver(population=6, seed=1)


def test_population_is_shown_in_one_renderer(evo):
    assert evo.view.count == 6
    assert evo.population.shape == (6, 96)
    renderers = [w for w in evo.children if type(w).__name__ == "Renderer"]
    assert len(renderers) == 1
    cells = evo.view.root.children
    assert len(cells) == 6
    for i, cell in enumerate(cells):
        mesh = cell.children[0]
        position = mesh.geometry.attributes["position"].array
        normal = mesh.geometry.attributes["normal"].array
        index = mesh.geometry.index.array
        # quantized buffers (humevo.widgets._display), decoded by the mesh's matrix
        assert position.dtype == np.int16 and position.shape[1] == 3
        assert normal.dtype == np.int8 and normal.shape == position.shape
        assert index.dtype == np.uint16 and index.ndim == 1
        # meshed directly at the voxel size of its level of detail
        level = evo.view.shown_levels()[i]
        expected = humevo.mesh(evo.population[i], resolution=_display.LEVELS[level],
                               **evo.display.mesh_options)
        assert len(position) == len(expected.vertices)
        np.testing.assert_array_equal(index, expected.faces.ravel())
        assert mesh.scale[0] == pytest.approx(evo.view.figure_buffers(i).scale)


def test_click_selects_and_again_deselects(evo):
    evo.view.pick(2)  # the code path of a browser click (the Picker's object trait)
    assert evo.selected == [2]
    assert evo.view.states()[2] == "selected"
    evo.view.pick(4)
    assert evo.selected == [2, 4]
    evo.view.pick(2)
    assert evo.selected == [4]
    assert evo.view.states()[2] == "normal"
    assert "4" in evo.selection_label.value


def test_selected_trait_drives_the_view(evo):
    evo.selected = [1, 3, 3]
    assert evo.selected == [1, 3]
    states = evo.view.states()
    assert states[1] == states[3] == "selected"
    assert evo.view._cells[1].outline.visible  # an outline around the shaded body
    assert evo.view._cells[1].mesh.material is evo.view._materials["normal"]
    with pytest.raises(T.TraitError, match="^selected index 6 out of range for population of 6$"):
        evo.selected = [6]
    with pytest.raises(T.TraitError, match="^rejected index -1 out of range"):
        evo.rejected = [-1]
    assert evo.selected == [1, 3] and evo.rejected == []  # a refused value changes nothing


def test_figure_indices_get_the_engines_messages(evo):
    # The widget's index checks are humevo.validation's, worded as the engine words them.
    with pytest.raises(ValueError, match="^index must be an integer in \\[0, 5\\], got 6$"):
        evo.edit(6)
    with pytest.raises(ValueError) as engine:
        evo.run.edit(6, evo.population[0])
    assert "index must be an integer in [0, 5], got 6" in str(engine.value)
    with pytest.raises(TypeError, match="^index must be an integer, got bool True$"):
        evo.save_figure(True, "x.glb")
    with pytest.raises(ValueError, match="^figure index must be an integer in \\[0, 5\\]"):
        evo.view.pick(6)
    assert evo.editing is None and evo.selected == []


def test_reject_mode_marks_and_keeps_marks_disjoint(evo):
    evo.selected = [0, 1]
    evo.click_mode = "reject"
    evo.view.pick(1)
    assert evo.rejected == [1] and evo.selected == [0]
    assert evo.view.states()[1] == "rejected"
    evo.mode_buttons.value = "select"
    assert evo.click_mode == "select"


def test_next_generation_back_and_new(evo):
    first = evo.population
    evo.selected = [0, 3]
    evo.rejected = [5]
    evo.next_button.click()
    assert evo.last_error is None
    assert evo.run.generation == 1
    record = evo.run.current
    assert record.kind == "bred" and record.selected == (0, 3) and record.rejected == (5,)
    assert evo.selected == [] and evo.rejected == []
    assert not np.array_equal(evo.population, first)
    assert evo.history.back_button.disabled is False

    evo.history.back_button.click()
    assert evo.run.generation == 0
    np.testing.assert_array_equal(evo.population, first)
    assert evo.selected == [0, 3] and evo.rejected == [5]  # the choice made here is shown
    assert evo.history.back_button.disabled is True

    evo.new_button.click()  # asks first: the whole population would be replaced
    assert evo.run.generation == 0 and "Replace all 6 figures" in evo.confirm_bar.text.value
    evo.confirm_bar.no.click()
    assert evo.run.generation == 0 and evo.confirm_bar.layout.display == "none"
    evo.new_button.click()
    evo.confirm_bar.yes.click()
    assert evo.run.current.kind == "new"
    assert [r.kind for r in evo.run.history] == ["initial", "bred", "new"]


def test_errors_are_one_sentence_beside_the_button(evo):
    evo.next_button.click()  # nothing selected
    assert isinstance(evo.last_error, ValueError)
    assert "Select at least one figure" in evo.message.value
    assert "Traceback" not in evo.message.value and evo.output.outputs == ()
    assert evo.run.generation == 0
    evo.selected = [0]
    evo.next_button.click()
    assert evo.last_error is None and evo.message.value == ""  # old messages clear


def test_controls_change_engine_settings(evo):
    panel = evo.settings_panel
    assert evo.run.settings.elitism and panel.elitism.value  # on by default
    panel.mutation_amount.value = 0.2
    panel.mutation_rate.value = 0.3
    panel.crossover_points.value = 4
    panel.elitism.value = False
    panel.deviation.value = 0.7
    panel.layer_weights["segment"].value = 0.25
    s = evo.run.settings
    assert (s.mutation_amount, s.mutation_rate, s.crossover_points, s.elitism, s.deviation) == (
        pytest.approx(0.2), pytest.approx(0.3), 4, False, pytest.approx(0.7))
    assert dict(s.layer_weights)["segment"] == pytest.approx(0.25)
    labels = [w.description for w in (panel.mutation_rate, panel.crossover_points,
                                      panel.deviation)]
    assert labels == ["Mutation: share of genes", "Crossover points", "Variation at start"]
    assert all(w.tooltip for w in panel._fields.values())
    assert not any("high_level" in w.description for w in panel.layer_weights.values())


@pytest.mark.parametrize("size", [3, 9])
def test_population_size_change_resizes_the_view(evo, size):
    evo.settings_panel.population_input.value = size
    evo.new_population()
    assert evo.last_error is None
    assert evo.view.count == size and evo.population.shape == (size, 96)
    visible = [cell.visible for cell in evo.view.root.children]
    assert visible[:size] == [True] * size and not any(visible[size:])
    # Every cell spins: one keyframe track per cell, aimed at that cell's group by name.
    tracks = evo.view.action.clip.tracks
    assert {t.name for t in tracks[:size]} == {f"cell{i}.quaternion" for i in range(size)}


def test_progress_bar_counts_the_figures(evo):
    assert evo.progress.max == 6 and evo.progress.value == 6
    assert evo.progress.layout.visibility == "hidden"


def test_unchanged_figures_are_not_resent(evo):
    evo.edit(3)
    evo.set_gene("weight", 0.9)
    evo.editor.apply_button.click()
    assert evo.bytes_sent == 0  # the live preview already sent figure 3
    evo.run.update_settings(elitism=True)
    evo.selected = [0]
    evo.next_button.click()
    assert 0 < evo.bytes_sent


def test_rotation_is_linked_in_the_browser(evo):
    links = evo.view._time_links
    assert links and all(type(link).__name__ == "Link" for link in links)
    assert evo.view._time_links[0].target == (evo.view.action, "time")
    clip = evo.view.action.clip
    assert {t.name for t in clip.tracks} == {f"cell{i}.quaternion" for i in range(6)}
    q = _three.spin_quaternions(np.array([1.0, 16.0, 31.0]))
    np.testing.assert_allclose(q[0], [0, 0, 0, 1], atol=1e-7)  # frame 1: 0 degrees
    np.testing.assert_allclose(q[1], [0, np.sin(np.pi / 4), 0, np.cos(np.pi / 4)], atol=1e-6)
    np.testing.assert_allclose(abs(q[2, 1]), 1.0, atol=1e-6)  # frame 31: 180 degrees


def test_spin_runs_on_the_browser_clock_and_stops_where_it_is(evo):
    action = evo.view.action
    assert action.timeScale == 0.0 and not evo.view.spinning
    evo.play.value = True  # the Spin button
    assert action.timeScale == _three.SPIN_FPS and evo.view.spinning_on_clock
    assert evo.view.spinning and evo.view._playing  # the lighter figures, the render loop on
    evo.settings_panel.population_input.value = 9
    evo.new_population()  # more cells: a new action, still spinning
    assert evo.view.action is not action and evo.view.action.timeScale == _three.SPIN_FPS
    evo.view._pause_when_idle()  # a spin on the clock never pauses for want of frames
    assert evo.view.spinning and evo.view._playing
    evo.play.value = False
    assert evo.view.action.timeScale == 0.0 and not evo.view.spinning_on_clock
    evo.view._frame_changed_at -= 10  # once still for IDLE_S, the render loop pauses
    evo.view._pause_when_idle()
    assert not evo.view.spinning and not evo.view._playing


def test_run_given_is_used():
    run = Evolution(settings=Settings(population=5), seed=2)
    evo = Evolver(run)
    assert evo.run is run and evo.view.count == 5
    with pytest.raises(TypeError, match="run must be"):
        Evolver(object())
    with pytest.raises(TypeError, match="takes no run arguments"):
        Evolver(run, population=3)
    with pytest.raises(TypeError, match="unexpected keyword"):
        Evolver(populations=3)  # Evolution's own message for a name it does not know


@pytest.mark.parametrize("n", [1, 12, 16, 48])
def test_grid_layout_frames_every_figure(n):
    layout = _three.grid_layout(n, 16 / 9)
    assert len(layout.positions) == n
    assert layout.columns * layout.rows >= n
    xy = np.array(layout.positions)[:, :2]
    assert len(np.unique(np.round(xy[:, 0], 6))) >= min(n, layout.columns)
    # every row, the last one too, is centred on the camera's axis
    for y in np.unique(np.round(xy[:, 1], 6)):
        assert xy[np.isclose(xy[:, 1], y), 0].mean() == pytest.approx(0.0, abs=1e-9)
    # and the camera sees every cell: each cell's corners project inside the view
    half = np.tan(np.radians(layout.fov) / 2)
    cam = np.array(layout.camera_position)
    forward = np.subtract(layout.target, cam) / np.linalg.norm(np.subtract(layout.target, cam))
    right = np.cross(forward, (0.0, 1.0, 0.0))
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    inner = (_three.CELL_WIDTH - _three.CELL_GAP) / 2
    label_bottom = _three.LABEL_Y - _three.LABEL_HEIGHT / 2
    for x, y in xy:
        for corner in ((x - inner, y + label_bottom, 0.0), (x + inner, y + 1.95, 0.0)):
            d = np.subtract(corner, cam)
            assert abs(d @ right / (d @ forward)) < half * 16 / 9
            assert abs(d @ up / (d @ forward)) < half


def test_adapter_with_synthetic_mesh():
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    assert arrays.index.dtype == np.uint16 and arrays.index.shape == (3 * len(sphere.faces),)
    view = _three.PopulationView(width=400, height=300)
    view.set_figures([arrays, arrays])
    assert view.count == 2
    picked = []
    view.on_pick(picked.append)
    view.pick(1)
    view.pick(1)
    assert picked == [1, 1]  # the same figure twice is two clicks
    assert view.picker.object is None
    with pytest.raises(ValueError, match="shape"):
        _three.figure_arrays(np.zeros((3, 2)), [[0, 1, 2]], np.zeros((3, 2)))
    q = _three.look_at_quaternion((0, 0, 5), (0, 0, 0))
    np.testing.assert_allclose(q, (0, 0, 0, 1), atol=1e-12)


def test_a_replaced_spin_animation_closes_after_the_browser_had_time_to_make_it(monkeypatch):
    # A view that grows twice in a row replaces its spin animation twice; closing the
    # first at once, while the browser may still be making its models, showed "widget
    # model not found" in the page's console. In a kernel (an event loop) it closes later.
    from humevo.widgets import _spin

    monkeypatch.setattr(_spin, "RETIRE_S", 0.05)
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)

    async def grow():
        view = _three.PopulationView(width=400, height=300)
        view.set_figures([arrays, arrays])
        first = (view.action, view._mixer, view.action.clip)
        view.resize(3)
        still_open = all(w.comm is not None for w in first)
        await asyncio.sleep(0.2)
        return still_open, all(w.comm is None for w in first), view.action.comm is not None

    still_open, closed_later, new_open = asyncio.run(grow())
    assert still_open and closed_later and new_open


def test_figure_updates_stay_local_in_the_scene_graph():
    # In the browser every change of a model travels up to each model that holds it:
    # a figure update must touch only its own geometry and mesh.
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    view = _three.PopulationView(width=400, height=300)
    view.set_figures([arrays, arrays])
    first_action, first_mixer = view.action, view._mixer
    view.resize(3)  # more cells: a new spin animation; the old one is closed
    assert first_action.comm is None and first_mixer.comm is None
    assert view.action.localRoot is view.root and view._mixer.rootObject is not view.root
    cell = view._cells[0]
    # the outline is a child of the figure mesh (it follows its placement) and holds the
    # figure's geometry only while it is shown
    assert cell.outline in cell.mesh.children and cell.outline not in cell.group.children
    assert cell.outline.geometry is not cell.geometry
    view.set_states(["selected", "normal", "normal"])
    assert cell.outline.visible and cell.outline.geometry is cell.geometry
    view.set_states(["normal", "rejected", "normal"])
    assert not cell.outline.visible and cell.outline.geometry is not cell.geometry
    assert view._cells[1].outline.material is view._outlines["rejected"]



def test_a_figure_update_is_new_geometry_and_the_old_one_is_closed():
    # Replacing the arrays of a geometry's attributes made the browser send each one's
    # new version back (a message up and two status messages down per array); a figure
    # update makes new models instead, which start at the version the browser gives them.
    sphere = trimesh.creation.icosphere(subdivisions=2, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    view = _three.PopulationView(width=400, height=300)
    view.resize(2)
    cell = view._cells[0]
    assert cell.mesh.geometry is view._no_geometry and not cell.mesh.visible
    view.set_figure(0, arrays)
    first = cell.geometry
    assert cell.mesh.geometry is first and cell.mesh.visible
    models = [first, first.index, *first.attributes.values()]
    assert all(m.version == 1 for m in models[1:])
    view.set_states(["selected", "normal"])
    view.set_figure(0, arrays)
    assert cell.geometry is not first and cell.mesh.geometry is cell.geometry
    assert cell.outline.geometry is cell.geometry  # the shown outline follows
    # the replaced models close with the next update (the browser has moved on by then)
    assert all(m.comm is not None for m in models)
    view.set_figure(0, arrays)
    assert all(m.comm is None for m in models)
    assert all(m.comm is not None for m in [cell.geometry, *cell.geometry.attributes.values()])
    np.testing.assert_array_equal(cell.geometry.attributes["position"].array, arrays.position)


def test_ten_generations_make_no_new_widgets():
    import warnings

    import ipywidgets

    def count():  # the history line's buttons (three models each) grow up to its STRIP
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)  # Widget.widgets
            return len(ipywidgets.Widget.widgets) - 3 * len(evo.history.buttons)

    evo = Evolver(population=6, seed=2)
    evo.selected = [1]
    evo.next_button.click()  # the first generation may make what the start did not
    before = count()
    for k in range(10):
        evo.selected = [k % 6, (k + 3) % 6]
        evo.next_button.click()
        assert evo.bytes_sent > 0  # every generation sent new figures
        # each re-meshed figure's new models, and the old ones closed (see _Cell)
        assert count() <= before


def test_small_figures_spin_with_a_lighter_index_over_their_own_vertices():
    from dataclasses import replace

    from humevo.widgets import _buffers

    sphere = trimesh.creation.icosphere(subdivisions=4, radius=0.9)
    near = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    far = replace(near, level=_buffers.SPIN_LEVEL)
    light = _buffers.spin_index(far)
    faces = light.reshape(-1, 3)
    assert light.dtype == far.index.dtype and 0 < len(faces) < 0.9 * len(far.index) // 3
    assert faces.max() < len(far.position)
    assert np.all((faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2])
                  & (faces[:, 0] != faces[:, 2]))
    assert len(np.unique(np.sort(faces, axis=1), axis=0)) == len(faces)
    # the lighter surface stays within a cluster of the full one
    kept = far.vertices()[np.unique(faces)]
    assert np.linalg.norm(kept, axis=1).min() > 0.9 - _buffers.SPIN_CLUSTER
    # buffers quantized at that level (in the pool's workers) carry it; finer ones do not
    made = _buffers.quantize(sphere.vertices, sphere.faces, sphere.vertex_normals,
                          level=_buffers.SPIN_LEVEL)
    np.testing.assert_array_equal(made.spin, light)
    assert near.spin is None

    view = _three.PopulationView(width=400, height=300)
    view.set_figures([near, far])
    a, b = view._cells
    # the spin meshes are made when the population first spins, and while still they
    # hold nothing (no second relay of every buffer update)
    assert a.spin is None and b.spin is None
    # and the lighter geometry is made then too (most generations never spin)
    assert b.spin_geometry is None
    still = [m.visible for m in view._materials.values()]
    assert all(still) and not any(m.visible for m in view._spin_materials.values())
    view.start_animation()
    assert b.spin_geometry.attributes["position"] is b.geometry.attributes["position"]
    np.testing.assert_array_equal(b.spin_geometry.index.array, light)
    assert view.spinning and not any(m.visible for m in view._materials.values())
    assert all(m.visible for m in view._spin_materials.values())
    assert a.spin.geometry is a.geometry  # a large figure spins in full
    assert b.spin.geometry is b.spin_geometry
    view.set_figure(0, far)  # a figure sent while spinning spins at once
    assert a.spin.geometry is a.spin_geometry
    view.set_spinning(False)
    assert [m.visible for m in view._materials.values()] == still
    assert a.spin.geometry is b.spin.geometry is view._no_geometry
    picked = []
    view.on_pick(picked.append)
    view.picker.object = b.spin  # a click on the spinning figure picks it
    assert picked == [1]
    view.set_states(["normal", "rejected"])
    assert b.spin.material is view._spin_materials["rejected"]


def test_the_floor_disc_is_made_when_a_figure_is_first_edited():
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    view = _three.PopulationView(width=400, height=300)
    view.set_figures([arrays, arrays])
    a, b = view._cells
    assert a.ring is None and b.ring is None and len(b.group.children) == 2
    view.set_states(["normal", "selected"], edited=[1])
    assert a.ring is None and b.ring.visible and b.ring in b.group.children
    view.set_states(["normal", "selected"])
    assert not b.ring.visible and view.edited() == []
    picked = []
    view.on_pick(picked.append)
    view.picker.object = b.ring  # a click on the disc picks its figure
    assert picked == [1]


def test_guidance_slider_steers_breeding_and_explains_taste():
    evo = Evolver(population=8, seed=3)
    assert evo.taste.value == ""  # plain GA: nothing learned is shown
    evo.settings_panel.guidance.value = 0.8
    assert evo.run.settings.guidance == 0.8
    tall = humevo.genes.GENE_INDEX["height"]
    for _ in range(3):
        pop = evo.population
        evo.selected = [int(i) for i in np.argsort(pop[:, tall])[-2:]]
        evo.next_button.click()
    assert evo.last_error is None
    assert "You seem to want" in evo.taste.value
    assert evo.run.explain(top=4).steers


def test_a_pick_right_after_the_camera_moved_is_a_drag_not_a_click(monkeypatch):
    evo = Evolver(population=6, seed=2)
    now = [1000.0]
    from humevo.widgets import _marks  # where picks are told from drags

    monkeypatch.setattr(_marks.time, "monotonic", lambda: now[0])
    x, y, z = evo.view.camera.position
    evo.view.camera.position = (x + 0.5, y, z)  # as the browser reports an orbit drag
    evo.view.pick(3)
    assert evo.selected == []
    now[0] += _three.DRAG_WINDOW_S + 0.1
    evo.view.pick(3)
    assert evo.selected == [3]
    evo.view.reset_camera()  # moving the camera from Python is not a drag
    evo.view.pick(2)
    assert evo.selected == [3, 2]


def test_every_figure_is_sent_in_under_50_kb():
    evo = Evolver(population=16, seed=5)
    sizes = []
    for i in range(16):
        geometry = evo.view._cells[i].geometry
        arrays = [geometry.attributes["position"].array, geometry.attributes["normal"].array,
                  geometry.index.array]
        assert [a.dtype for a in arrays] == [np.int16, np.int8, np.uint16]
        sizes.append(sum(a.nbytes for a in arrays))
    assert np.mean(sizes) < 50_000 and max(sizes) < 70_000
    assert evo.bytes_sent == sum(sizes)


def test_cells_are_as_wide_as_the_widest_figure(evo):
    widths = [np.ptp(evo.view.figure_vertices(i)[:, 0]) for i in range(evo.view.count)]
    xs = sorted({round(p[0], 6) for p in evo.view.layout.positions})
    assert min(np.diff(xs)) >= max(widths) + _three.CELL_GAP - 1e-3  # arms never overlap


def test_number_labels_have_one_glyph_height(evo):
    evo.view.set_labels(["0", "12*", "7", "3", "45", "5"])
    scales = [c.label.scale for c in evo.view._cells]
    assert {s[1] for s in scales} == {_three.LABEL_HEIGHT}
    assert scales[4][0] > scales[0][0]  # two digits: wider, not smaller
    assert all(c.texture.minFilter == "LinearFilter" for c in evo.view._cells)


def test_taste_line_names_each_body_region_once():
    evo = Evolver(population=8, seed=3, guidance=0.8)
    legs = humevo.genes.GENE_INDEX["part.legs.length"]
    for _ in range(3):
        pop = evo.population
        evo.selected = [int(i) for i in np.argsort(pop[:, legs])[:2]]
        evo.next_button.click()
    text = evo.taste.value
    assert "You seem to want" in text
    phrases = text.split("<i>")[1].split("</i>")[0].split(", ")
    regions = [" ".join(p.split()[1:]) for p in phrases]  # "bigger upper torso": upper torso
    assert len(phrases) <= 3 and len(set(regions)) == len(regions), phrases


def test_every_figure_faces_the_camera_so_all_show_the_same_side(evo):
    cam = np.array(evo.view.layout.camera_position)
    for i, cell in enumerate(evo.view._cells[:evo.view.count]):
        mesh = cell.mesh
        x, y, z, w = mesh.quaternion
        yaw = 2 * np.arctan2(y, w)
        forward = np.array([np.sin(yaw), 0.0, np.cos(yaw)])  # where the figure's +Z points
        cell_pos = np.array(evo.view._cells[i].group.position)
        to_camera = (cam - cell_pos) * [1, 0, 1]
        cos = forward @ to_camera / np.linalg.norm(to_camera)
        assert cos == pytest.approx(1.0, abs=1e-9)
        # the turn is about the figure's own vertical axis (x = z = 0 in its cell)
        b = evo.view.figure_buffers(i)
        turn = np.array([[np.cos(yaw), 0, np.sin(yaw)], [0, 1, 0], [-np.sin(yaw), 0, np.cos(yaw)]])
        drawn = (b.scale * b.position.astype(float)) @ turn.T + np.array(mesh.position)
        np.testing.assert_allclose(drawn, evo.view.figure_vertices(i) @ turn.T, atol=1e-5)
    plain = _three.PopulationView(width=400, height=300, facing=False)
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    plain.set_figures([_three.figure_arrays(sphere.vertices, sphere.faces,
                                            sphere.vertex_normals)] * 3)
    assert all(c.mesh.quaternion == (0.0, 0.0, 0.0, 1.0) for c in plain._cells)


def test_prototype_and_pose_reach_the_run_the_meshes_and_the_pose_menu(tmp_path):
    evo = Evolver(population=3, seed=2, prototype="paper", pose="a-pose")
    assert evo.run.prototype == "paper" and evo.pose_picker.value == "a-pose"
    assert evo.display.mesh_options == {"pose": "a-pose", "prototype": "paper"}
    evo.pose_picker.value = "rest"
    assert evo.last_error is None and evo.bytes_sent > 0  # every figure re-meshed
    assert evo.display.mesh_options["pose"] == "rest"
    rest = trimesh.load(evo.save_figure(0, tmp_path / "rest.obj", resolution="preview"))
    evo.pose_picker.value = "relaxed"
    relaxed = trimesh.load(evo.save_figure(0, tmp_path / "relaxed.obj", resolution="preview"))
    assert relaxed.extents[0] < 0.6 * rest.extents[0]
    assert Evolver(population=2, seed=1).pose_picker.value == "relaxed"  # arms lowered
    with pytest.raises(ValueError, match="pose must be one of"):
        Evolver(population=2, pose="cartwheel")


def test_in_a_kernel_the_figures_are_drawn_after_the_cell_shows_the_widget():
    # A kernel runs cells inside its asyncio loop: the constructor returns (the widget is
    # displayed) before any figure is meshed; the loop then draws them.
    async def cell():
        evo = Evolver(population=3, seed=4)
        assert evo.display.genomes is None and evo.view.count == 0
        # the settings and save panels are not made yet (nor the history's buttons)
        assert not any(box.children for box in evo.panels.children)
        assert evo.history.buttons == []
        await asyncio.sleep(0)
        return evo

    evo = asyncio.run(cell())
    assert all(evo.view.figure_buffers(i) is not None for i in range(3))
    np.testing.assert_array_equal(evo.display.genomes, evo.run.ask())
    # the panels came after the figures: the browser makes models in the order it is sent
    # them, and models ahead of the figures delay the first picture
    from ipywidgets.widgets.widget import _instances

    made = list(_instances)
    assert [box.children for box in evo.panels.children] == [(evo.settings_panel,),
                                                             (evo.saving,)]
    last_figure = max(made.index(evo.view._cells[i].geometry.model_id) for i in range(3))
    assert made.index(evo.settings_panel.model_id) > last_figure
    assert made.index(evo.saving.model_id) > last_figure
    assert len(evo.history.buttons) == 1  # one generation so far


def test_a_pick_is_answered_before_the_picker_is_cleared_and_is_not_echoed():
    # The kernel's answer to a click (the highlight) goes out before the message that
    # clears the pick, and the pick itself is not echoed back to the browser first.
    sphere = trimesh.creation.icosphere(subdivisions=1, radius=0.3)
    arrays = _three.figure_arrays(sphere.vertices, sphere.faces, sphere.vertex_normals)
    view = _three.PopulationView(width=400, height=300)
    view.set_figures([arrays, arrays])
    seen = []
    view.on_pick(lambda i: seen.append((i, view.picker.object)))
    view.pick(1)
    assert seen == [(1, view._cells[1].mesh)] and view.picker.object is None
    for name in ("object", "point", "face", "distance", "picked", "modifiers"):
        assert view.picker.trait_metadata(name, "echo_update") is False
