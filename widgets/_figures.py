"""What the population view shows: each figure's geometry, kept in step with its genome.

:class:`FigureDisplay` sits between the widget (genomes) and the pythreejs adapter
(buffers). It re-meshes only figures whose genome or level of detail changed, sends each
one as soon as the pool has made it (the first figures of a generation appear while the
rest are still being meshed), refines figures when the camera comes close to them, and
turns a stream of editor slider values into re-meshes with at most one in flight.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np

# The first figures are meshed in this process while the pool starts: load with the widget
# what the mesher imports on first use (scipy's sparse graphs and ndimage, 0.3-0.6 s),
# not in the first figure's time.
import scipy.ndimage  # noqa: F401
import scipy.sparse.csgraph  # noqa: F401

import humevo

from ._coalesce import Coalescer
from ._display import MeshPool, shared_pool

#: Seconds between bursts of figures sent while a generation is meshed (after the first).
FLUSH_S = 0.25
#: Each burst after the first holds this many times as many figures as the one before:
#: the browser draws the whole grid once per burst (at 96 figures on software WebGL some
#: 150 ms of its CPU a frame), so 96 figures come in four bursts (1, 4, 16, the rest).
GROWTH = 4


def figure_width(genomes, model, pose) -> float:
    """Widest figure (metres, along X) of ``genomes`` in ``pose``, without meshing.

    The placed metaballs' visible extents and a little for the blending: cells this wide
    plus a gap keep neighbours' arms apart from the first figure drawn on, and figures
    with lowered arms stand closer.
    """
    b = humevo.place(genomes, model=model, pose=pose)
    visible = b.half_extent[..., 0] / model.support_factor
    right = (b.centers[..., 0] + visible).max(axis=1)
    left = (b.centers[..., 0] - visible).min(axis=1)
    return float(np.max(right - left)) + 0.1


class FigureDisplay:
    """Keep ``view``'s figures in step with genomes.

    Parameters
    ----------
    view : PopulationView
        The adapter that draws the buffers.
    pool : MeshPool, optional
        Where meshing runs (the process-wide :func:`shared_pool` by default).
    mesh_options : dict, optional
        Extra keyword arguments of :func:`humevo.mesh` (picklable, e.g. a prototype name).
    error : callable, optional
        ``error(exc)`` for exceptions of background work (the widget shows them).

    Attributes
    ----------
    bytes_sent : int
        Geometry bytes of the last :meth:`show`.
    """

    def __init__(self, view, *, pool: MeshPool | None = None, mesh_options: dict | None = None,
                 error: Callable[[BaseException], None] | None = None):
        self.view = view
        self.pool = shared_pool() if pool is None else pool
        # start the workers now, in the background (a fresh interpreter takes seconds)
        self.pool.start(wait=False)
        self.mesh_options = dict(mesh_options or {})
        self.bytes_sent = 0
        self._genomes: np.ndarray | None = None  # what each cell shows, (N, 96)
        self._showing = False
        self._epoch = 0  # bumped by show(): live previews of an older population are stale
        self._live = Coalescer(self._live_work, self._live_done, error)
        view.on_camera_settled(self.refine)

    def set_mesh_options(self, **options) -> None:
        """Change keyword arguments of :func:`humevo.mesh` (e.g. ``pose``); the next
        :meth:`show` re-meshes every figure."""
        self.mesh_options.update(options)
        self._genomes = None

    @property
    def genomes(self) -> np.ndarray | None:
        """The genomes the view shows (a copy)."""
        return None if self._genomes is None else self._genomes.copy()

    def show(self, genomes, progress: Callable[[int, int], None] | None = None) -> int:
        """Show ``genomes``: re-mesh the figures that changed, each sent as it is ready.

        Parameters
        ----------
        genomes : array_like of shape (N, 96)
        progress : callable, optional
            ``progress(done, total)`` after each figure sent (and once with 0 first).

        Returns
        -------
        int
            Geometry bytes sent.
        """
        genomes = np.array(genomes, dtype=np.float64)
        if genomes.ndim != 2 or len(genomes) < 1:
            raise ValueError(f"genomes must have shape (N, 96) with N >= 1, got {genomes.shape}")
        self._epoch += 1
        n = len(genomes)
        old = self._genomes
        same = np.zeros(n, bool)
        if old is not None:
            m = min(n, len(old))
            same[:m] = np.all(old[:m] == genomes[:m], axis=1)
        self._genomes = genomes
        self.bytes_sent, sent, wanted = 0, [], []

        def first(k: int) -> None:  # a growing view made its first k cells: fill them
            # levels as the grid is laid out now (as if every figure were sent at once)
            wanted.extend(self.view.levels())
            todo = self._todo(range(k), same, wanted)
            sent.extend(todo)
            # every cell from k on is new (empty), so it is sent too
            self.bytes_sent += self._send(todo, wanted, progress, total=len(todo) + n - k)

        self._showing = True  # a resize glides the camera: no refine of the old figures
        try:
            self.view.resize(n, first=first)
        finally:
            self._showing = False
        same[sent] = True
        wanted = wanted or self.view.levels()
        todo = self._todo(range(n), same, wanted)
        self.bytes_sent += self._send(todo, wanted, progress, done=len(sent),
                                      total=len(sent) + len(todo))
        return self.bytes_sent

    def _todo(self, rows, same, wanted) -> list[int]:
        """The rows whose genome changed or whose cell shows a coarser level than wanted."""
        shown = self.view.shown_levels()
        return [i for i in rows if not same[i] or _finer(wanted[i], shown[i])]

    def refine(self) -> int:
        """Re-mesh the figures the camera now sees larger than their level of detail suits.

        Figures that became smaller keep their finer mesh (nothing to send); a changed
        genome is meshed at the level its figure has on screen then.
        """
        if self._showing or self._genomes is None or len(self._genomes) != self.view.count:
            return 0
        shown, wanted = self.view.shown_levels(), self.view.levels()
        todo = [i for i in range(len(self._genomes)) if _finer(wanted[i], shown[i])]
        return self._send(todo, wanted, None)

    def _send(self, todo, levels, progress, done: int = 0, total: int | None = None) -> int:
        """Mesh and send the figures ``todo``; ``progress`` counts on from ``done``."""
        count = len(todo) + done if total is None else total
        if progress is not None and done == 0:
            progress(0, count)
        if not todo:
            return 0
        nbytes = 0
        stream = self.pool.buffers(self._genomes[todo], [levels[i] for i in todo],
                                   self.mesh_options)
        # The first figure is sent at once, the rest in bursts that grow GROWTH-fold and
        # come at most every FLUSH_S: the browser draws the whole grid again after each
        # burst (on software WebGL a frame and a page composite, 60-200 ms of its CPU,
        # taken from the meshing), so a generation costs a few frames, not one a figure.
        wave, pending, flushed = 1, [], None
        for k, buffers in stream:
            pending.append((todo[k], buffers))
            now = time.monotonic()
            if flushed is None or (len(pending) >= wave and now - flushed >= FLUSH_S):
                done += self._flush(pending, progress, count, done)
                pending, flushed, wave = [], now, GROWTH * wave
            nbytes += buffers.nbytes
        if pending:
            self._flush(pending, progress, count, done)
        return nbytes

    def _flush(self, pending, progress, total, done) -> int:
        # One frame for the burst: drawn as its messages arrive, a burst of 32 figures
        # took the browser several frames of the whole grid (software WebGL).
        with self.view.batch():
            for index, buffers in pending:
                self.view.set_figure(index, buffers)
        if progress is not None:
            progress(done + len(pending), total)
        return len(pending)

    def order_by(self, scores=None) -> list[int]:
        """Lay the figures out best first (row by row) by ``scores``; ``None``: by index.

        Parameters
        ----------
        scores : array_like of shape (N,), optional
            Higher first (e.g. the learned preference's utility); ties keep index order.

        Returns
        -------
        list of int
            The figure in each grid slot.
        """
        n = self.view.count
        if scores is None:
            order = list(range(n))
        else:
            scores = np.asarray(scores, dtype=np.float64)
            if scores.shape != (n,) or not np.all(np.isfinite(scores)):
                raise ValueError(f"scores must be {n} finite numbers, got shape {scores.shape}")
            order = [int(i) for i in np.argsort(-scores, kind="stable")]
        self.view.set_order(order)
        return order

    # -- live editing -------------------------------------------------------------------

    def preview(self, index: int, genome) -> None:
        """Show ``genome`` as figure ``index`` (an editor slider moved).

        Re-meshing runs in the pool; while one runs, newer values only replace the one
        waiting, so the figure follows the slider with at most one re-mesh in flight.
        Without an event loop (plain Python) the figure is updated before this returns.
        """
        index = int(index)
        if self._genomes is None or not 0 <= index < len(self._genomes):
            raise IndexError(f"index must be a shown figure, got {index}")
        genome = np.array(genome, dtype=np.float64)
        if not self._live.in_flight and np.array_equal(self._genomes[index], genome):
            return
        self._live.push((self._epoch, index, genome))

    @property
    def preview_in_flight(self) -> bool:
        """A live re-mesh is running."""
        return self._live.in_flight

    @property
    def preview_runs(self) -> int:
        """How many live re-meshes were started (fewer than the values pushed)."""
        return self._live.runs

    def _live_work(self, request):
        _, index, genome = request
        level = self.view.levels()[index]
        return self.pool.submit(genome, level, self.mesh_options)

    def _live_done(self, request, buffers) -> None:
        epoch, index, genome = request
        if epoch != self._epoch or index >= len(self._genomes):
            return  # a new population came in meanwhile
        self.view.set_figure(index, buffers)
        self._genomes[index] = genome


def _finer(wanted: int, shown: int | None) -> bool:
    return shown is None or wanted < shown
