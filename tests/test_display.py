"""Display geometry of the widget: quantized buffers, levels of detail, the pool, coalescing."""

import asyncio
import threading
import time
from concurrent.futures import Future

import numpy as np
import pytest
import trimesh
from humevo.widgets import _buffers, _display
from humevo.widgets._buffers import quantize
from humevo.widgets._coalesce import Coalescer
from humevo.widgets._display import MeshPool, display_buffers, level_for

import humevo


def test_quantized_buffers_decode_to_the_mesh():
    m = humevo.mesh(humevo.default_genome(), resolution=_display.LEVELS[1])
    b = quantize(m.vertices, m.faces, m.normals, level=1)
    assert (b.position.dtype, b.normal.dtype, b.index.dtype) == (np.int16, np.int8, np.uint16)
    lo, hi = m.vertices.min(0), m.vertices.max(0)
    decoded = b.vertices()
    # x, z about the figure's vertical axis; y unchanged
    shift = np.array([(lo[0] + hi[0]) / 2, 0.0, (lo[2] + hi[2]) / 2])
    np.testing.assert_allclose(decoded + shift, m.vertices, atol=b.scale)
    assert b.scale < 4e-5  # 2 m over 65,534 steps
    assert np.degrees(np.arccos(np.clip((b.normals() * m.normals).sum(1), -1, 1))).max() < 1.0
    np.testing.assert_array_equal(b.index, m.faces.ravel())
    assert b.nbytes == 9 * len(m.vertices) + 6 * len(m.faces)


def test_figures_in_the_shared_box_share_one_placement():
    # One step and one origin for every figure that fits the box: a new figure needs no
    # placement of its own (its mesh's scale and position stay as they are).
    a, b = humevo.mesh(humevo.random_genomes(2, rng=3), resolution=_display.LEVELS[2])
    qa, qb = (quantize(m.vertices, m.faces, m.normals) for m in (a, b))
    assert qa.scale == qb.scale == _buffers.BOX_HALF / 32767
    assert qa.offset == qb.offset == (0.0, _buffers.BOX_CENTRE_Y, 0.0)
    # arms out past the box (x beyond 1.3 m): a step of its own; it still decodes to itself
    wide = a.vertices * [1.6, 1.0, 1.0]
    q = quantize(wide, a.faces, a.normals)
    assert q.scale > qa.scale and q.offset[1] != _buffers.BOX_CENTRE_Y
    shift = (wide.min(0) + wide.max(0)) / 2 * [1, 0, 1]
    np.testing.assert_allclose(q.vertices() + shift, wide, atol=q.scale)


def test_large_meshes_keep_32_bit_indices_and_bad_input_is_named():
    grid = trimesh.creation.icosphere(subdivisions=7)  # 163,842 vertices
    assert len(grid.vertices) > 0xFFFF
    b = quantize(grid.vertices, grid.faces, grid.vertex_normals)
    assert b.index.dtype == np.uint32
    # humevo.validation's messages, as for any other array argument
    with pytest.raises(ValueError, match=r"vertices must have shape \(V, 3\), got shape \(3, 2\)"):
        quantize(np.zeros((3, 2)), [[0, 1, 2]], np.zeros((3, 2)))
    with pytest.raises(ValueError, match=r"normals must have shape \(3, 3\), got shape \(2, 3\)"):
        quantize(np.zeros((3, 3)), [[0, 1, 2]], np.zeros((2, 3)))
    with pytest.raises(ValueError, match="normals must be finite"):
        quantize(np.zeros((3, 3)), [[0, 1, 2]], np.full((3, 3), np.nan))
    with pytest.raises(ValueError, match="faces must index the 3 vertices"):
        quantize(np.zeros((3, 3)), [[0, 1, 3]], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="faces must hold integer vertex indices, got 1.5"):
        quantize(np.zeros((3, 3)), [[0, 1, 1.5]], np.zeros((3, 3)))
    with pytest.raises(TypeError, match="level must be an integer, got str 'x'"):
        quantize(np.zeros((3, 3)), [[0, 1, 2]], np.zeros((3, 3)), level="x")
    with pytest.raises(TypeError, match="faces must be a numeric array"):
        quantize(np.zeros((3, 3)), [["a", "b", "c"]], np.zeros((3, 3)))
    with pytest.raises(ValueError, match="level"):
        display_buffers(humevo.default_genome()[None], [len(_display.LEVELS)])
    with pytest.raises(ValueError, match="one level per genome"):
        display_buffers(humevo.random_genomes(2, rng=0), [1])


def test_levels_get_coarser_as_figures_get_smaller_on_screen():
    heights = [400, 200, 120, 90, 70, 55, 30, 0]
    levels = [level_for(h) for h in heights]
    assert levels == sorted(levels) and levels[0] == 0 and levels[-1] == len(_display.LEVELS) - 1
    sizes = [len(m.faces) for m in humevo.mesh(
        np.repeat(humevo.default_genome()[None], len(_display.LEVELS), 0),
        resolution=_display.LEVELS[0])[:1]]
    coarse = [len(display_buffers(humevo.default_genome()[None], [k])[0].index) // 3
              for k in range(len(_display.LEVELS))]
    assert coarse == sorted(coarse, reverse=True) and coarse[0] == sizes[0]


def test_pool_makes_the_same_buffers_as_this_process():
    genomes = humevo.random_genomes(5, rng=3)
    levels = [1, 2, 1, 3, 0]
    pool = MeshPool(workers=2).start()
    assert pool.running
    try:
        got = dict(pool.buffers(genomes, levels, chunks=3))
        one = pool.submit(genomes[2], 1).result(timeout=60)
    finally:
        pool.close()
    assert sorted(got) == list(range(5))
    for i, b in enumerate(display_buffers(genomes, levels)):
        np.testing.assert_array_equal(got[i].position, b.position)
        np.testing.assert_array_equal(got[i].index, b.index)
        assert got[i].level == levels[i] and got[i].scale == b.scale
    np.testing.assert_array_equal(one.position, got[2].position)
    inline = MeshPool(workers=0)
    assert [i for i, _ in inline.buffers(genomes[:2], [3, 3])] == [0, 1]
    with pytest.raises(ValueError, match="workers"):
        MeshPool(workers=-1)


def test_coalescer_keeps_one_run_in_flight_and_ends_on_the_latest_value():
    started, finished = [], []
    gate = threading.Event()

    def work(value):
        started.append(value)
        future = Future()

        def finish():
            gate.wait(5)
            time.sleep(0.02)
            future.set_result(value * 10)

        threading.Thread(target=finish, daemon=True).start()
        return future

    async def drive():
        c = Coalescer(work, lambda v, r: finished.append((v, r)))
        for v in range(20):  # a slider dragged across 20 steps while the first runs
            c.push(v)
            await asyncio.sleep(0)
        assert c.in_flight and started == [0]
        gate.set()
        deadline = time.monotonic() + 10
        while (c.in_flight or len(finished) < 2) and time.monotonic() < deadline:
            await asyncio.sleep(0.01)
        return c

    c = asyncio.run(drive())
    assert started == [0, 19] and c.runs == 2
    assert finished == [(0, 0), (19, 190)]


def test_coalescer_reports_errors_and_runs_inline_without_a_loop():
    errors, done = [], []

    def work(value):
        future = Future()
        if value < 0:
            future.set_exception(ValueError("negative"))
        else:
            future.set_result(value)
        return future

    c = Coalescer(work, lambda v, r: done.append(r), errors.append)
    c.push(-1)
    c.push(3)
    assert [str(e) for e in errors] == ["negative"] and done == [3] and not c.in_flight


def test_a_killed_worker_costs_one_inline_generation_not_the_widget():
    import os
    import signal as signals

    genomes = humevo.random_genomes(4, rng=5)
    pool = MeshPool(workers=2).start()
    try:
        for pid in list(pool._executor._processes):
            os.kill(pid, signals.SIGKILL)
        time.sleep(0.5)
        got = dict(pool.buffers(genomes, [3] * 4))  # finished in this process
        assert sorted(got) == [0, 1, 2, 3]
        assert pool.start().running  # and the pool is back
        assert len(dict(pool.buffers(genomes, [3] * 4))) == 4
    finally:
        pool.close()


def test_figures_are_meshed_here_while_the_workers_start_then_by_them(monkeypatch):
    genomes = humevo.random_genomes(6, rng=8)
    levels = [3] * 6
    expected = display_buffers(genomes, levels)
    pool = MeshPool(workers=2)
    release, started = threading.Event(), threading.Event()
    start_workers = pool._start_workers

    def slow_start():
        started.set()
        release.wait(60)
        start_workers()

    monkeypatch.setattr(pool, "_start_workers", slow_start)
    try:
        stream = pool.buffers(genomes, levels)
        first = [next(stream), next(stream)]  # the workers are not up: made here, in order
        assert started.is_set() and not pool.running
        assert [i for i, _ in first] == [0, 1]
        release.set()
        pool._starter.join(120)
        assert pool.running
        rest = list(stream)  # the workers make the rest
        assert sorted(i for i, _ in first + rest) == list(range(6))
        for i, b in first + rest:
            np.testing.assert_array_equal(b.position, expected[i].position)
            np.testing.assert_array_equal(b.index, expected[i].index)
    finally:
        release.set()
        pool.close()


@pytest.mark.parametrize("n", [1, 2, 16, 96])
def test_jobs_cover_every_figure_once_in_order_starting_small(n):
    jobs = _display._jobs(0, n, 2)
    assert [i for job in jobs for i in job] == list(range(n))
    assert len(jobs[0]) == 1 and max(len(j) for j in jobs) <= _display._MAX_JOB
    assert _display._jobs(3, 10, 2, chunks=3) == [[3, 4], [5, 6], [7, 8, 9]]


@pytest.mark.parametrize("attempt", range(3))
def test_a_script_that_exits_while_the_workers_start_prints_nothing(attempt):
    # A plain script makes an Evolver (the pool starts in the background) and exits at
    # once: the exit waits for the start, so no half-started worker prints a traceback.
    # Before, about half such runs printed FileNotFoundError from a worker.
    import subprocess
    import sys

    script = "from humevo.widgets import Evolver\nEvolver(population=16, seed=1)\n"
    run = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         timeout=300)
    assert run.returncode == 0
    assert "Traceback" not in run.stderr, run.stderr[-2000:]
