"""What the view shows: re-meshing only what changed, levels of detail, order, live edits."""

import asyncio

import numpy as np
import pytest
from humevo.widgets import Evolver, _display, _figures, _three
from humevo.widgets._display import MeshPool
from humevo.widgets._figures import FigureDisplay

import humevo


@pytest.fixture
def display():
    view = _three.PopulationView(width=800, height=450)
    return FigureDisplay(view, pool=MeshPool(workers=0))


def test_only_changed_figures_are_sent_and_progress_counts_them(display, monkeypatch):
    genomes = humevo.random_genomes(6, rng=1)
    calls = []
    # the first figure at once, the rest in one burst when they all come within FLUSH_S
    monkeypatch.setattr(_figures, "FLUSH_S", 1e9)
    sent = display.show(genomes, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 6), (1, 6), (6, 6)]
    assert sent == sum(display.view.figure_buffers(i).nbytes for i in range(6))
    changed = genomes.copy()
    changed[4, 0] = 1.0 - changed[4, 0]
    before = display.view.figure_buffers(1)
    calls.clear()
    sent = display.show(changed, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 1), (1, 1)]
    assert sent == display.view.figure_buffers(4).nbytes
    assert display.view.figure_buffers(1) is before
    # figures further apart than FLUSH_S go in bursts of 1, GROWTH, GROWTH**2 (the last
    # one short)
    monkeypatch.setattr(_figures, "FLUSH_S", 0.0)
    monkeypatch.setattr(_figures, "GROWTH", 2)
    calls.clear()
    display.show(humevo.random_genomes(6, rng=5),
                 progress=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 6), (1, 6), (3, 6), (6, 6)]
    monkeypatch.setattr(_figures, "GROWTH", 4)
    calls.clear()
    display.show(humevo.random_genomes(6, rng=6),
                 progress=lambda done, total: calls.append((done, total)))
    assert calls == [(0, 6), (1, 6), (5, 6), (6, 6)]


def test_a_growing_view_fills_its_first_cells_before_it_makes_the_others(display):
    # The browser draws a cell only once it has made all the cells it was sent: the
    # first figures go out before the view makes the rest of a large grid.
    n = _three.FIRST_CELLS + 5
    genomes = humevo.random_genomes(n, rng=2)
    view, made = display.view, []
    set_figure = view.set_figure
    view.set_figure = lambda i, b: (made.append((i, len(view._cells))), set_figure(i, b))
    calls = []
    sent = display.show(genomes, progress=lambda done, total: calls.append((done, total)))
    assert [i for i, _ in made] == list(range(n))
    assert all(cells == _three.FIRST_CELLS for _, cells in made[:_three.FIRST_CELLS])
    assert all(cells == n for _, cells in made[_three.FIRST_CELLS:])
    assert calls[0] == (0, n) and calls[-1] == (n, n)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls) and {t for _, t in calls} == {n}
    assert sent == sum(view.figure_buffers(i).nbytes for i in range(n))
    assert view.count == n and len(view.root.children) == n
    positions = [tuple(view._cells[i].group.position) for i in range(n)]
    assert positions == [tuple(p) for p in view.layout.positions]  # one grid, laid out once


def test_level_of_detail_follows_the_grid_and_the_camera(display):
    view = display.view
    display.show(humevo.random_genomes(16, rng=2))
    assert set(view.shown_levels()) == {1}  # ~100 px tall in a grid of 16
    view.focus(8)  # the camera comes close: figure 8 is refined, far ones are kept
    levels = view.shown_levels()
    assert levels[8] == 0 and view.levels()[0] == len(_display.LEVELS) - 1  # off screen
    assert levels[0] == 1
    near = view.figure_vertices(8)
    assert len(near) > 2 * len(display.view.figure_buffers(0).position)
    big = _three.PopulationView(width=800, height=450)
    big.resize(96)
    assert set(big.levels()) == {len(_display.LEVELS) - 1}  # ~45 px tall
    big.focus_row(3)
    row = [i for i in range(96) if i // big.layout.columns == 3]
    assert max(big.levels()[i] for i in row[4:10]) < len(_display.LEVELS) - 1
    with pytest.raises(IndexError, match="row"):
        big.focus_row(big.layout.rows)


def test_order_moves_figures_between_slots_but_keeps_their_index(display):
    view = display.view
    display.show(humevo.random_genomes(4, rng=3))
    first = view.root.children[0].position
    view.set_order([3, 2, 1, 0])
    assert view.order == [3, 2, 1, 0]
    assert view.root.children[3].position == first  # figure 3 now in slot 0
    picked = []
    view.on_pick(picked.append)
    view.pick(3)
    assert picked == [3]
    with pytest.raises(ValueError, match="permutation"):
        view.set_order([0, 0, 1, 2])


def test_editor_slider_steps_coalesce_to_the_latest_value():
    assert _display.shared_pool().start().running  # a warm pool: meshing is off the loop
    evo = Evolver(population=4, seed=4)
    evo.edit(1)
    display = evo.display
    runs = display.preview_runs
    height = humevo.genes.GENE_INDEX["height"]

    async def drag():
        for v in np.linspace(0.5, 0.95, 15):  # slider steps arriving faster than meshing
            evo.set_gene("height", float(v))
            await asyncio.sleep(0)
        while display.preview_in_flight:
            await asyncio.sleep(0.005)

    asyncio.run(drag())
    assert display.preview_runs - runs < 15  # not one re-mesh per step
    assert display.genomes[1][height] == pytest.approx(0.95)  # ends on the latest value
    expected = humevo.mesh(display.genomes[1], resolution=_display.LEVELS[0],
                           **evo.display.mesh_options)
    assert len(evo.view.figure_buffers(1).position) == len(expected.vertices)


def test_rows_can_be_focused_from_the_view_menu():
    view = _three.PopulationView(width=800, height=450)
    view.resize(48)
    assert [v for _, v in view.row_picker.options] == [-1] + list(range(view.layout.rows))
    whole = view.camera.position
    view.row_picker.value = 2
    assert view.camera.position != whole
    assert view.orbit.target[1] == pytest.approx(
        view.layout.positions[2 * view.layout.columns][1] + _three.FIGURE_MID_HEIGHT)
    view.row_picker.value = -1
    assert view.camera.position == pytest.approx(whole)


def test_learn_my_taste_orders_the_view_by_learned_preference():
    evo = Evolver(population=8, seed=3)
    assert evo.view.order == list(range(8))
    evo.settings_panel.guidance.value = 0.8
    tall = humevo.genes.GENE_INDEX["height"]
    evo.selected = [int(i) for i in np.argsort(evo.population[:, tall])[-2:]]
    evo.next_button.click()
    assert evo.last_error is None
    utility = evo.run.preference().utility(evo.population)
    assert evo.view.order == [int(i) for i in np.argsort(-utility, kind="stable")]
    assert evo.view.order != list(range(8))
    evo.settings_panel.guidance.value = 0.0  # plain GA: back to index order
    assert evo.view.order == list(range(8))


def test_the_camera_glides_in_the_kernel_loop_and_refines_where_it_stops():
    display = FigureDisplay(_three.PopulationView(width=800, height=450),
                            pool=MeshPool(workers=0))
    view = display.view
    display.show(humevo.random_genomes(6, rng=6))
    home = view.camera.position
    seen = []

    async def glide():
        view.focus(2)
        assert view._glide is not None  # moving, not jumped
        assert view.camera.position == home
        assert view.levels()[2] == 0  # levels follow where the camera is going
        while view._glide is not None:
            seen.append(view.camera.position)
            await asyncio.sleep(0.01)

    asyncio.run(glide())
    goal = view._camera_goal[0]
    assert view.camera.position == pytest.approx(goal)
    assert len({tuple(np.round(p, 3)) for p in seen}) > 3 and seen[0] != view.camera.position
    assert home != view.camera.position
    assert view.shown_levels()[2] == 0  # refined once the glide settled
