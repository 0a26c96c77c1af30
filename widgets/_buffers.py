"""Quantized buffers of one figure, as the browser receives them (pure NumPy).

The buffers are quantized for the wire and decoded on the GPU:

* positions: int16, 2 bytes per coordinate, about the figure's vertical axis. A figure
  that fits the box :data:`BOX_HALF` metres about (0, :data:`BOX_CENTRE_Y`, 0) takes that
  box's step (40 um) and centre, the same for every figure, so its mesh's placement (scale
  and position) never changes and a new figure is its arrays alone: no placement message,
  and none of the matrix the browser sends back for it. A larger figure (arms out in the
  rest pose) takes a step of its own about its bounding-box centre;
* normals: int8, ``normalized`` (the GPU maps -127..127 to -1..1; the shader normalizes);
* indices: uint16 when the mesh has fewer than 65,536 vertices.

For figures drawn small, a lighter triangle index over the same vertices is made with the
buffers (in the mesh pool's workers, not in the kernel): see :func:`spin_index`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humevo.validation import check_array, check_int

_INT16 = 32767
#: The shared quantization box (see the module docstring): 2.6 m on a side about the
#: figure's vertical axis, from 5 cm below the feet to 2.55 m (random genomes reach
#: 2.49 m tall; relaxed and a-pose arms span at most 2.2 m).
BOX_CENTRE_Y = 1.25
BOX_HALF = 1.3


@dataclass(frozen=True, slots=True, eq=False)
class FigureBuffers:
    """The quantized buffers of one figure, as the browser receives them.

    Attributes
    ----------
    position : ndarray of shape (V, 3), int16
        ``world = offset + scale * position`` (in the figure's cell frame).
    normal : ndarray of shape (V, 3), int8
        Unit normals times 127.
    index : ndarray of shape (3 F,), uint16 or uint32
    scale : float
        Metres per position step.
    offset : (x, y, z)
        Figure-frame position of ``position == 0`` with the figure's vertical axis
        (bounding-box centre in x and z) at x = z = 0.
    level : int
        Level of detail the mesh was made at (index into ``_display.LEVELS``).
    spin : ndarray of shape (3 F',), optional
        For a figure at level :data:`SPIN_LEVEL` or coarser, the lighter triangle index
        it is drawn with while the population spins (:func:`spin_index`).
    """

    position: np.ndarray
    normal: np.ndarray
    index: np.ndarray
    scale: float
    offset: tuple[float, float, float]
    level: int = 0
    spin: np.ndarray | None = None

    @property
    def nbytes(self) -> int:
        """Bytes of the three binary buffers."""
        return int(self.position.nbytes + self.normal.nbytes + self.index.nbytes)

    def vertices(self) -> np.ndarray:
        """Decoded vertex positions, (V, 3) float32, as the GPU computes them."""
        return (np.asarray(self.offset, np.float32)
                + np.float32(self.scale) * self.position.astype(np.float32))

    def normals(self) -> np.ndarray:
        """Decoded unit normals, (V, 3) float32."""
        n = np.maximum(self.normal.astype(np.float32) / 127.0, -1.0)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


def quantize(vertices, faces, normals, *, level: int = 0) -> FigureBuffers:
    """Quantize one mesh for the wire (see the module docstring).

    Parameters
    ----------
    vertices : array_like of shape (V, 3)
        Metres, figure frame.
    faces : array_like of shape (F, 3)
        Vertex indices.
    normals : array_like of shape (V, 3)
        Unit vertex normals.
    level : int
        Recorded in the result; from :data:`SPIN_LEVEL` on, the result also carries the
        lighter index the figure spins with.

    Returns
    -------
    FigureBuffers
    """
    # humevo's own checks, so a bad mesh gets the message it gets everywhere else
    level = check_int(level, "level", lo=0)
    v = check_array(vertices, "vertices", (None, 3), labels={0: "V"})
    if len(v) == 0:
        raise ValueError("vertices must have shape (V, 3) with V >= 1, got shape (0, 3)")
    n = check_array(normals, "normals", v.shape)
    f = np.asarray(faces)
    corners = check_array(f, "faces", (None, 3), labels={0: "F"})
    if not np.issubdtype(f.dtype, np.integer) and np.any(corners != np.rint(corners)):
        bad = corners[corners != np.rint(corners)][0]
        raise ValueError(f"faces must hold integer vertex indices, got {float(bad)!r}")
    if f.size and (corners.min() < 0 or corners.max() >= len(v)):
        raise ValueError(f"faces must index the {len(v)} vertices (0 to {len(v) - 1}), "
                         f"got indices {int(corners.min())} to {int(corners.max())}")
    return _quantize(v, f, n, level)


def _quantize(v: np.ndarray, f: np.ndarray, n: np.ndarray, level: int) -> FigureBuffers:
    """`quantize` of a mesh known to be well formed (the mesher's, in the pool's
    workers): no checks, which cost a third of quantizing a coarse figure."""
    v = np.asarray(v, dtype=np.float64)
    n = np.asarray(n, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    centre = (lo + hi) / 2
    boxed = centre.copy()
    boxed[1] = BOX_CENTRE_Y
    if np.abs(v - boxed).max() <= BOX_HALF:  # the shared box: the same placement for all
        centre, scale = boxed, BOX_HALF / _INT16
    else:
        scale = max(float((hi - lo).max()) / (2 * _INT16), 1e-9)
    position = np.clip(np.rint((v - centre) / scale), -_INT16, _INT16).astype(np.int16)
    normal = np.clip(np.rint(n * 127.0), -127, 127).astype(np.int8)
    index = f.astype(np.uint16 if len(v) <= 0xFFFF else np.uint32).reshape(-1)
    # The figure's vertical axis (bounding-box centre in x, z) sits on the cell's origin.
    offset = (0.0, float(centre[1]), 0.0)
    out = FigureBuffers(position, normal, index, scale, offset, int(level))
    if level >= SPIN_LEVEL:
        out = FigureBuffers(position, normal, index, scale, offset, int(level), spin_index(out))
    return out


#: While the population spins, figures meshed at level `SPIN_LEVEL` or coarser (small on
#: screen) are drawn from a lighter index over the same vertices: software WebGL pays per
#: triangle, and a spinning grid of 96 is triangle-bound. Vertices closer than
#: `SPIN_CLUSTER` metres (about 2 px for a figure 50 px tall) merge into one of them, which
#: keeps about 28% of the triangles; still, every figure is drawn in full again.
SPIN_LEVEL = 2
SPIN_CLUSTER = 0.07


def spin_index(buffers: FigureBuffers, size: float = SPIN_CLUSTER) -> np.ndarray:
    """A lighter triangle index over the same vertices (vertex clustering).

    Vertices in one ``size``-metre cube of a grid become the first of them; triangles
    that collapse, and repeated ones, are dropped. The index keeps the dtype of
    ``buffers.index`` and refers only to existing vertices, so it draws from the
    figure's own position and normal buffers (no bytes but the index).
    """
    step = max(1, int(round(size / buffers.scale)))
    q = (buffers.position.astype(np.int64) + 32767) // step
    n = 65535 // step + 1
    _, first, inverse = np.unique((q[:, 0] * n + q[:, 1]) * n + q[:, 2], return_index=True,
                                  return_inverse=True)
    f = first[inverse.ravel()][buffers.index.reshape(-1, 3).astype(np.int64)]
    f = f[(f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 0] != f[:, 2])]
    m = len(buffers.position)
    s = np.sort(f, axis=1)
    _, keep = np.unique((s[:, 0] * m + s[:, 1]) * m + s[:, 2], return_index=True)
    return f[np.sort(keep)].astype(buffers.index.dtype).ravel()
