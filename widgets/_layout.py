"""Grid layout and camera math of the population view: cells, spin, look-at (no pythreejs)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

#: Frames per revolution: the paper's Y-rotation expression ``($F - 1) * 6`` degrees.
FRAMES = 60
DEGREES_PER_FRAME = 360.0 / FRAMES
#: Frames per second of the spin (one turn in FRAMES / SPIN_FPS = 2.4 s), counted by the
#: browser's animation clock.
SPIN_FPS = 25.0

#: Cell size of the grid in metres: figures are ~1.75 m tall and ~1.8 m across the arms.
#: The view widens cells to the widest figure shown plus `CELL_GAP`, so arms never overlap.
CELL_WIDTH = 2.1
CELL_HEIGHT = 2.4
CELL_GAP = 0.3
FIGURE_MID_HEIGHT = 0.95
FOV = 30.0
#: The browser render loop pauses after the rotation has been still this long (seconds).
IDLE_S = 2.0
#: Seconds a replaced spin animation stays open before its widgets close (the browser
#: may still be making their models when the kernel replaces them).
RETIRE_S = 5.0
#: A pick this soon (seconds) after the camera moved in the browser ends a drag: ignored.
DRAG_WINDOW_S = 0.4
ELEVATION_DEG = 8.0
#: Camera glides (focus, reset) take this long, in this many steps per second.
GLIDE_S = 0.45
GLIDE_FPS = 30
#: focus_row frames at most this many figures of a row across the view.
ROW_CELLS = 7
#: The camera counts as settled after the browser stopped moving it this long (seconds).
SETTLE_S = 0.4
BACKGROUND = "#eef0f3"
#: Orbit: a 150 px drag turns the grid about 25 degrees (three.js' default is 1.0: ~85);
#: the camera stays within these angles of the front view, so the grid never goes edge-on.
ROTATE_SPEED = 0.3
ZOOM_SPEED = 2.5
MAX_AZIMUTH_DEG = 40.0
POLAR_RANGE_DEG = (55.0, 100.0)


@dataclass(frozen=True, slots=True)
class GridLayout:
    """Cell positions and the camera that frames them.

    Attributes
    ----------
    positions : tuple of (x, y, z)
        World position of each cell origin (the figure's feet, on its vertical axis).
    columns, rows : int
        Grid shape; index ``i`` sits at row ``i // columns``, column ``i % columns``.
    camera_position, target : (x, y, z)
        Camera placement looking at ``target``.
    fov : float
        Vertical field of view in degrees.
    """

    positions: tuple[tuple[float, float, float], ...]
    columns: int
    rows: int
    camera_position: tuple[float, float, float]
    target: tuple[float, float, float]
    fov: float


def grid_layout(n: int, aspect: float, cell_width: float = CELL_WIDTH) -> GridLayout:
    """Lay ``n`` figures out in a grid that fills a view of width/height ``aspect``.

    Parameters
    ----------
    n : int
        Number of figures, >= 1.
    aspect : float
        Width over height of the view, > 0.
    cell_width : float
        Width of a cell in metres (the widest figure plus a gap), > 0.

    Returns
    -------
    layout : GridLayout
        A last row that is not full is centred.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")
    if not aspect > 0:
        raise ValueError(f"aspect must be > 0, got {aspect}")
    if not cell_width > 0:
        raise ValueError(f"cell_width must be > 0, got {cell_width}")
    columns = max(1, min(n, round(math.sqrt(n * aspect * CELL_HEIGHT / cell_width))))
    rows = math.ceil(n / columns)
    positions = []
    for i in range(n):
        r, c = divmod(i, columns)
        in_row = min(columns, n - r * columns)
        x = (c - (in_row - 1) / 2) * cell_width
        y = ((rows - 1) / 2 - r) * CELL_HEIGHT - FIGURE_MID_HEIGHT
        positions.append((float(x), float(y), 0.0))
    half = math.tan(math.radians(FOV) / 2)
    width, height = columns * cell_width, rows * CELL_HEIGHT
    distance = 1.04 * max(height / 2 / half, width / 2 / (half * aspect)) + 0.6
    elevation = math.radians(ELEVATION_DEG)
    camera = (0.0, distance * math.sin(elevation), distance * math.cos(elevation))
    return GridLayout(tuple(positions), columns, rows, camera, (0.0, 0.0, 0.0), FOV)


def spin_quaternions(frames: np.ndarray) -> np.ndarray:
    """Quaternions (x, y, z, w) turning a figure about +Y at frame ``F``: ``(F - 1) * 6`` deg.

    Parameters
    ----------
    frames : ndarray of shape (K,)

    Returns
    -------
    quaternions : ndarray of shape (K, 4), float32
    """
    angle = np.radians((np.asarray(frames, dtype=np.float64) - 1.0) * DEGREES_PER_FRAME)
    q = np.zeros((angle.size, 4))
    q[:, 1] = np.sin(angle / 2)
    q[:, 3] = np.cos(angle / 2)
    return q.astype(np.float32)


def _rotation(q) -> np.ndarray:
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = (float(v) for v in q)
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def look_at_quaternion(position, target) -> tuple[float, float, float, float]:
    """Quaternion (x, y, z, w) of a camera at ``position`` looking at ``target``, +Y up.

    The camera looks down its local -Z, as in three.js.
    """
    eye, at = np.asarray(position, float), np.asarray(target, float)
    z = eye - at
    z /= np.linalg.norm(z)
    x = np.cross((0.0, 1.0, 0.0), z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    m = np.column_stack([x, y, z])  # world_from_camera rotation
    w = math.sqrt(max(0.0, 1.0 + m[0, 0] + m[1, 1] + m[2, 2])) / 2
    if w < 1e-6:
        raise ValueError("camera looking straight up or down is not supported")
    qx = (m[2, 1] - m[1, 2]) / (4 * w)
    qy = (m[0, 2] - m[2, 0]) / (4 * w)
    qz = (m[1, 0] - m[0, 1]) / (4 * w)
    return (float(qx), float(qy), float(qz), float(w))
