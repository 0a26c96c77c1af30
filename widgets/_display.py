"""Display geometry for the widget: meshes made at the size they are drawn, quantized, in a pool.

The view draws each figure from a mesh marched directly on a grid coarse enough for its
size on screen (marching cubes with the field's gradient normals), instead of meshing at
preview resolution and decimating: the coarse grid costs a third of the meshing time and
none of the decimation. The buffers are quantized for the wire and decoded on the GPU
(``_buffers``).

Meshing runs in a warm process pool (:class:`MeshPool`) that works inside a Jupyter
kernel: 'forkserver' (or 'spawn') workers, started once, import humevo once, one per core.

Nothing here imports ipywidgets or pythreejs; the adapter (``_three``) draws the results.
"""

from __future__ import annotations

import atexit
import math
import multiprocessing
import os
import signal
import threading
from collections.abc import Iterator, Sequence
from concurrent.futures import Future, ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool

import numpy as np

import humevo

from ._buffers import FigureBuffers, _quantize

#: Voxel size in metres of each level of detail, finest first. A figure in a grid of
#: 12-16 is ~100 px tall (level 1, about 4,300 triangles), in a grid of 48 ~60 px (level
#: 2, 3,300), of 96 ~45 px (level 3, 2,500); a figure the camera has moved close to
#: (focus, editor) gets level 0, close to the preview resolution. Coarser grids would be
#: lighter still but lose the hands and forearms, which are thinner than a voxel: at
#: 5 cm 38% of random figures lose more than 3% of their arm span, at 3.5 cm 12%.
LEVELS: tuple[float, ...] = (0.02, 0.035, 0.04, 0.045)
#: A figure at least ``LEVEL_PIXELS[k]`` CSS pixels tall gets level k (else the coarsest).
LEVEL_PIXELS: tuple[float, ...] = (200.0, 90.0, 55.0)

def level_for(pixel_height: float) -> int:
    """Level of detail for a figure drawn ``pixel_height`` CSS pixels tall."""
    for k, pixels in enumerate(LEVEL_PIXELS):
        if pixel_height >= pixels:
            return k
    return len(LEVEL_PIXELS)


def display_buffers(genomes, levels: Sequence[int], mesh_options: dict | None = None
                    ) -> list[FigureBuffers]:
    """Mesh each genome at its level's voxel size and quantize it (in this process).

    Parameters
    ----------
    genomes : array_like of shape (N, 96)
    levels : sequence of N ints
        Level of detail of each figure (index into :data:`LEVELS`).
    mesh_options : dict, optional
        Extra keyword arguments of :func:`humevo.mesh` (picklable: names, not models).

    Returns
    -------
    list of FigureBuffers
    """
    genomes = np.asarray(genomes, dtype=np.float64)
    if genomes.ndim != 2:
        raise ValueError(f"genomes must have shape (N, 96), got {genomes.shape}")
    if len(levels) != len(genomes):
        raise ValueError(f"need one level per genome: {len(genomes)} genomes, "
                         f"{len(levels)} levels")
    options = dict(mesh_options or {})
    out: list[FigureBuffers | None] = [None] * len(genomes)
    for level in sorted(set(levels)):
        if not 0 <= level < len(LEVELS):
            raise ValueError(f"level must be in [0, {len(LEVELS)}), got {level}")
        rows = [i for i, k in enumerate(levels) if k == level]
        meshes = humevo.mesh(genomes[rows], resolution=LEVELS[level], **options)
        for i, m in zip(rows, meshes, strict=True):
            out[i] = _quantize(m.vertices, m.faces, m.normals, level)  # the mesher's: well formed
    return out


def _job(rows, genomes, levels, mesh_options):
    return rows, display_buffers(genomes, levels, mesh_options)


def _warm():
    # Runs once in each worker. "Interrupt kernel" signals the kernel's whole process
    # group: the worker ignores it (the kernel stops waiting for it instead), then fills
    # its caches (the default model).
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    display_buffers(humevo.default_genome()[None, :], [len(LEVELS) - 1])


class MeshPool:
    """A warm pool of processes that make display buffers, one worker per core.

    Workers are started once with the 'forkserver' method where it exists (a fresh
    interpreter that imports humevo once and forks workers from there; safe inside a
    threaded Jupyter kernel), else 'spawn', in a background thread on first use; until
    they are up, and with one core or where processes cannot be started, work runs in
    this process.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default: the cores this process may use).
    """

    def __init__(self, workers: int | None = None):
        if workers is None:
            workers = _cores()
        if isinstance(workers, bool) or not isinstance(workers, int) or workers < 0:
            raise ValueError(f"workers must be an int >= 0, got {workers!r}")
        self.workers = workers
        self._executor: ProcessPoolExecutor | None = None
        self._lock = threading.Lock()
        self._ready = threading.Event()
        self._starter: threading.Thread | None = None
        self._broken = False

    def _pool(self) -> ProcessPoolExecutor | None:
        """The running executor, or ``None`` (run inline) while it is still starting."""
        if self.workers < 2 or self._broken:
            return None
        if self._ready.is_set():
            return self._executor
        with self._lock:
            if self._starter is None:
                # Starting workers takes seconds (a fresh interpreter imports humevo):
                # do it in the background and mesh in this process meanwhile.
                self._starter = threading.Thread(target=self._start_workers, daemon=True,
                                                 name="humevo-mesh-pool-start")
                self._starter.start()
        return None

    def _start_workers(self) -> None:
        methods = multiprocessing.get_all_start_methods()
        context = multiprocessing.get_context(
            "forkserver" if "forkserver" in methods else "spawn")
        if context.get_start_method() == "forkserver":
            context.set_forkserver_preload([__name__])
        try:
            executor = ProcessPoolExecutor(self.workers, mp_context=context, initializer=_warm)
            # Start every worker now, not on the first generation.
            for f in [executor.submit(_cores) for _ in range(self.workers)]:
                f.result(timeout=300)
        except Exception:  # no processes here (sandbox, frozen app): run inline
            self._broken = True
            return
        self._executor = executor
        self._ready.set()

    def start(self, wait: bool = True, timeout: float = 300.0) -> MeshPool:
        """Start the workers now (they also start on first use, in the background)."""
        self._pool()
        if wait and self._starter is not None:
            self._starter.join(timeout)
        return self

    def wait_started(self, timeout: float = 60.0) -> None:
        """Wait until a start under way has finished (workers up, or given up)."""
        starter = self._starter
        if starter is not None and starter is not threading.current_thread():
            starter.join(timeout)

    @property
    def running(self) -> bool:
        """The workers are up (until then, work runs in this process)."""
        return self._ready.is_set()

    def buffers(self, genomes, levels: Sequence[int], mesh_options: dict | None = None,
                *, chunks: int | None = None) -> Iterator[tuple[int, FigureBuffers]]:
        """Yield ``(i, buffers)`` for every genome, about in index order, as they are ready.

        While the workers are still starting, figures are meshed here one at a time (each
        is yielded at once) until the workers are up; they then get the rest. Jobs for the
        workers grow from one figure (the first figures come back at once) to a few,
        and each holds consecutive figures, so the grid fills from its first row.

        Parameters
        ----------
        genomes : array_like of shape (N, 96)
        levels : sequence of N ints
        mesh_options : dict, optional
            Extra keyword arguments of :func:`humevo.mesh`.
        chunks : int, optional
            Split the figures for the workers into this many jobs of equal size instead.
        """
        genomes = np.asarray(genomes, dtype=np.float64)
        levels = [int(k) for k in levels]
        n = len(genomes)
        pool = self._pool() if n > 1 else None
        if pool is None and (n <= 1 or self.workers < 2 or self._broken):
            yield from enumerate(display_buffers(genomes, levels, mesh_options))
            return
        first = 0
        while pool is None and first < n:  # the workers are starting: mesh here meanwhile
            yield first, display_buffers(genomes[first:first + 1], [levels[first]],
                                         mesh_options)[0]
            first += 1
            pool = self._pool()
        if first == n:
            return
        futures: list[Future] = []
        done: set[int] = set(range(first))
        try:
            for rows in _jobs(first, n, self.workers, chunks):
                futures.append(pool.submit(_job, rows, genomes[rows],
                                           [levels[i] for i in rows], mesh_options))
            for future in as_completed(futures):
                rows, out = future.result()
                for i, b in zip(rows, out, strict=True):
                    done.add(i)
                    yield i, b
        except BrokenProcessPool:
            # A worker died (killed, out of memory): start afresh next time, finish here.
            self._restart()
            rest = [i for i in range(n) if i not in done]
            if rest:
                out = display_buffers(genomes[rest], [levels[i] for i in rest], mesh_options)
                yield from zip(rest, out, strict=True)
        finally:
            for future in futures:
                future.cancel()

    def submit(self, genome, level: int, mesh_options: dict | None = None,
               ) -> Future:
        """Make one figure's buffers in the background; a Future of ``FigureBuffers``."""
        genome = np.asarray(genome, dtype=np.float64).reshape(1, -1)
        pool = self._pool()
        if pool is None:
            future: Future = Future()
            try:
                future.set_result(display_buffers(genome, [level], mesh_options)[0])
            except Exception as exc:  # handed to whoever reads the future
                future.set_exception(exc)
            return future
        try:
            inner = pool.submit(_job, [0], genome, [level], mesh_options)
        except BrokenProcessPool:
            self._restart()
            return self.submit(genome, level, mesh_options)
        outer: Future = Future()

        def done(f):
            if f.cancelled():
                outer.cancel()
            elif isinstance(f.exception(), BrokenProcessPool):
                self._restart()
                try:
                    outer.set_result(display_buffers(genome, [level], mesh_options)[0])
                except Exception as exc:  # handed to whoever reads the future
                    outer.set_exception(exc)
            elif f.exception() is not None:
                outer.set_exception(f.exception())
            else:
                outer.set_result(f.result()[1][0])

        inner.add_done_callback(done)
        return outer

    def _restart(self) -> None:
        """Drop a broken executor; the next use starts new workers in the background."""
        with self._lock:
            executor, self._executor = self._executor, None
            self._ready.clear()
            self._starter = None
        if executor is not None:
            executor.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        """Stop the workers."""
        if self._starter is not None:
            self._starter.join(300)
        executor, self._executor = self._executor, None
        self._ready.clear()
        self._starter = None
        if executor is not None:
            executor.shutdown(wait=False, cancel_futures=True)


#: Most figures in one job of the pool: larger jobs save a little per-call overhead
#: (about a third of a coarse figure's meshing), smaller ones come back sooner.
_MAX_JOB = 6


def _jobs(first: int, n: int, workers: int, chunks: int | None = None) -> list[list[int]]:
    """Consecutive rows ``first..n-1`` split into jobs for ``workers`` processes.

    The first job of each worker holds one figure, the next two, and so on up to
    :data:`_MAX_JOB`, never more than a share that leaves every worker about two more
    jobs (so no worker is left with a long job when the others are done). With
    ``chunks``: that many jobs of (nearly) equal size.
    """
    rows = list(range(first, n))
    if chunks is not None:
        parts = max(1, min(len(rows), int(chunks)))
        return [rows[j * len(rows) // parts:(j + 1) * len(rows) // parts]
                for j in range(parts)]
    jobs, size, k = [], 1, 0
    while k < len(rows):
        left = len(rows) - k
        take = max(1, min(size, _MAX_JOB, math.ceil(left / (2 * workers))))
        jobs.append(rows[k:k + take])
        k += take
        if len(jobs) % workers == 0:
            size *= 2
    return jobs


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


_shared: MeshPool | None = None


def shared_pool() -> MeshPool:
    """The process-wide pool every view uses (started on first use, stopped at exit)."""
    global _shared
    if _shared is None:
        _shared = MeshPool()
        atexit.register(_shared.close)
        # A script that exits while the workers are still starting: wait for the start
        # before concurrent.futures shuts its executors down at interpreter exit (its
        # hook runs before atexit's), or the half-started workers print tracebacks.
        register = getattr(threading, "_register_atexit", None)
        if register is not None:
            register(_shared.wait_started)
    return _shared


def pixel_height(distance: float, fov_deg: float, canvas_height: float,
                 figure_height: float = 1.75) -> float:
    """On-screen height in pixels of a figure ``distance`` metres from the camera."""
    if distance <= 0:
        return math.inf
    return canvas_height * figure_height / (2 * distance * math.tan(math.radians(fov_deg) / 2))
