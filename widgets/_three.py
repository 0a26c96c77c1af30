"""pythreejs adapter: the population grid in one WebGL renderer (paper section 3.2, Figure 8).

Every pythreejs call of the widget layer lives in this module and its parts: ``_cell``
(one grid cell), ``_camera`` (camera glides, level of detail), ``_marks`` (highlight,
labels, picking) and ``_spin`` (the rotation), so a move to another renderer stays inside
them. The grid layout and camera math are in ``_layout``; the moved names are imported
back here, so ``humevo.widgets._three`` still offers them. The rest of ``humevo.widgets``
talks to :class:`PopulationView` with plain NumPy arrays and index lists.

World frame: metres, +Y up, figures face +Z, feet at y = 0 in figure coordinates. The
grid is a wall in the XY plane; each figure stands in its own cell ``Group`` whose
origin is on the figure's vertical axis, so spinning the group turns the figure in place.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable, Sequence

import numpy as np
import pythreejs as p3
from ipywidgets import Dropdown, Layout

from humevo.validation import check_int

from ._buffers import FigureBuffers
from ._camera import _CameraMixin
from ._cell import (  # noqa: F401 - names that lived here, imported back
    _COLORS,
    _EMPTY,
    _OUTLINE_FRAGMENT,
    _OUTLINE_RGB,
    _OUTLINE_VERTEX,
    _RING_COLORS,
    EDITED_LABEL_COLOR,
    LABEL_COLOR,
    LABEL_HEIGHT,
    LABEL_Y,
    OUTLINE_WIDTH,
    STATES,
    _Attribute,
    _Cell,
    _label_scale,
    _no_geometry,
    figure_arrays,
    payload_bytes,
)
from ._layout import (  # noqa: F401 - names that lived here, imported back
    BACKGROUND,
    CELL_GAP,
    CELL_HEIGHT,
    CELL_WIDTH,
    DEGREES_PER_FRAME,
    DRAG_WINDOW_S,
    ELEVATION_DEG,
    FIGURE_MID_HEIGHT,
    FOV,
    FRAMES,
    GLIDE_FPS,
    GLIDE_S,
    IDLE_S,
    MAX_AZIMUTH_DEG,
    POLAR_RANGE_DEG,
    ROTATE_SPEED,
    ROW_CELLS,
    SETTLE_S,
    SPIN_FPS,
    ZOOM_SPEED,
    GridLayout,
    _rotation,
    grid_layout,
    look_at_quaternion,
    spin_quaternions,
)
from ._marks import _MarksMixin, _Picker
from ._spin import _SpinMixin

#: Cells a growing view makes (and lets its caller fill) before the rest.
FIRST_CELLS = 8


class PopulationView(_MarksMixin, _CameraMixin, _SpinMixin):
    """The population as shaded meshes in a grid in ONE pythreejs ``Renderer``.

    Parameters
    ----------
    width, height : int
        Canvas size in CSS pixels.
    facing : bool
        Turn each figure to face the camera's home position, so under perspective every
        figure shows the same side (one off centre would otherwise be seen from an angle).

    Notes
    -----
    Each figure update is a new geometry with new buffer attributes (made once, never
    changed, so the browser sends nothing back for them) that the cell's mesh then holds;
    the models it replaced close with the cell's next update. Rotation is an
    ``AnimationAction`` over one ``QuaternionKeyframeTrack`` per cell; its ``time`` is
    ``jslink``-ed to a frame slider so turning runs in the browser without kernel round
    trips.
    """

    def __init__(self, width: int = 800, height: int = 450, facing: bool = True):
        self.width, self.height = int(width), int(height)
        self.facing = bool(facing)
        # Lambert (per-vertex) shading: a fraction of Phong's cost on software WebGL.
        # States of one colour share one material.
        shared = {colors: p3.MeshLambertMaterial(color=colors[0], emissive=colors[1])
                  for colors in dict.fromkeys(_COLORS.values())}
        self._materials = {state: shared[colors] for state, colors in _COLORS.items()}
        # The same looks for what is drawn while spinning (shown only then; see _cell).
        spin = {colors: p3.MeshLambertMaterial(color=colors[0], emissive=colors[1],
                                               visible=False)
                for colors in dict.fromkeys(_COLORS.values())}
        self._spin_materials = {state: spin[colors] for state, colors in _COLORS.items()}
        self._spinning = False
        # A filled disc, not a thin ring: seen from the grid's low camera a ring is a line
        # of dashes between the feet; a disc is a clear blue patch under them.
        self._ring_geometry = p3.CircleGeometry(radius=0.7, segments=40)
        self._ring_materials = {
            state: p3.MeshBasicMaterial(color=color, side="DoubleSide")
            for state, color in _RING_COLORS.items()
        }
        self._outlines = {
            state: p3.ShaderMaterial(
                vertexShader=_OUTLINE_VERTEX % {"width": repr(OUTLINE_WIDTH)},
                fragmentShader=_OUTLINE_FRAGMENT % rgb, side="BackSide")
            for state, rgb in _OUTLINE_RGB.items()
        }
        #: What a hidden outline holds (one shared, tiny geometry; see _Cell).
        self._no_geometry = _no_geometry()
        self._cell_width = CELL_WIDTH
        self._cells: list[_Cell] = []
        self._count = 0
        self._order: list[int] = []  # figure shown in each grid slot
        self._glide = None  # the running camera glide (an asyncio task)
        self._camera_goal = None  # (position, target) the camera glides to
        self._camera_placed = False  # the first placement jumps (no glide)
        self._settle_handle = None
        self._camera_callbacks: list[Callable[[], None]] = []
        self._picking_row = False
        self._by_model: dict[str, int] = {}
        self.root = p3.Group(name="population")
        # The key light rides with the camera and shines at the world origin. Its target
        # and shadow are given explicitly: left to the browser to create, they come back
        # to the kernel half-made ("Error setting state: t.on is not a function").
        light_target = p3.Object3D(name="light-target")
        key_light = p3.DirectionalLight(
            color="white", intensity=0.75, position=(3, 5, 1), target=light_target,
            shadow=p3.DirectionalLightShadow(camera=p3.OrthographicCamera(-5, 5, 5, -5, 0.5, 50)),
        )
        self.camera = p3.PerspectiveCamera(
            position=(0.0, 2.0, 12.0), fov=FOV, aspect=self.width / self.height,
            near=0.1, far=500.0, children=[key_light],
        )
        # Changing this empty object's name makes the renderer draw one frame.
        self._ticker = p3.Object3D(name="tick0", visible=False)
        self._ticks = 0
        self.scene = p3.Scene(
            children=[
                self.root,
                light_target,
                self._ticker,
                self.camera,
                p3.AmbientLight(color="#ffffff", intensity=0.32),
                p3.HemisphereLight(skyColor="#ffffff", groundColor="#8a7f74", intensity=0.25),
            ],
            background=BACKGROUND,
        )
        self.orbit = p3.OrbitControls(
            controlling=self.camera, screenSpacePanning=True, rotateSpeed=ROTATE_SPEED,
            zoomSpeed=ZOOM_SPEED, minAzimuthAngle=-math.radians(MAX_AZIMUTH_DEG),
            maxAzimuthAngle=math.radians(MAX_AZIMUTH_DEG),
            minPolarAngle=math.radians(POLAR_RANGE_DEG[0]),
            maxPolarAngle=math.radians(POLAR_RANGE_DEG[1]))
        self.picker = _Picker(controlling=self.root, event="click")
        # The browser fires "click" after an orbit drag too; the camera moving in the
        # browser just before a pick tells a drag from a click (a click leaves it still).
        self._camera_moved_at = -math.inf
        self._camera_from_python = False
        self.camera.observe(self._on_camera_change, names=["position", "quaternion"])
        self.renderer = p3.Renderer(
            scene=self.scene,
            camera=self.camera,
            controls=[self.orbit, self.picker],
            width=self.width,
            height=self.height,
            # MSAA multiplies fill cost on software WebGL; 48 figures must stay usable.
            antialias=False,
        )
        self._pick_callbacks: list[Callable[[int], None]] = []
        self._resetting = False
        self.picker.observe(self._on_picker_change, names=["object"])
        self._mixer = None
        self.action = None
        self._time_links: list = []
        self._time_sources: list = []
        self._playing = False
        self._spin_on = False  # turning on the browser's clock (see _spin)
        self._frame_changed_at = -math.inf
        self._idle_handle = None
        self.layout: GridLayout | None = None
        #: "View": the whole grid or one row (the camera glides there).
        self.row_picker = Dropdown(options=[("whole grid", -1)], value=-1, description="View",
                                   style={"description_width": "40px"},
                                   layout=Layout(width="170px"))
        self.row_picker.observe(self._on_row_picked, names=["value"])

    # -- geometry ---------------------------------------------------------------------

    @contextlib.contextmanager
    def batch(self):
        """Send many changes, then draw once (not once per message as they arrive)."""
        with self.renderer.hold():
            yield
        self._ticks += 1
        self._ticker.name = f"tick{self._ticks}"

    @property
    def count(self) -> int:
        """Number of figures shown."""
        return self._count

    def resize(self, n: int, first: Callable[[int], None] | None = None) -> None:
        """Show ``n`` cells; new cells stay empty until :meth:`set_figure` fills them.

        With ``first``, a view growing by more than :data:`FIRST_CELLS` makes that many
        cells, lays them out and calls ``first(k)`` (fill cells ``0..k-1`` now) before
        it makes the rest: the browser draws none of the cells it is sent before it has
        made them all (twelve models a cell).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ValueError(f"n must be an int >= 1, got {n!r}")
        n = int(n)
        old = len(self._cells)
        early = first is not None and n - old > FIRST_CELLS
        if early:
            self._make_cells(old + FIRST_CELLS)
            self._count = n
            self._order = list(range(n))
            self._relayout()
            first(len(self._cells))
        self._make_cells(n)
        if early or n != self._count:
            self._count = n
            self._order = list(range(n))
            self._relayout()
        if n > old:
            self._rebuild_animation()

    def _make_cells(self, n: int) -> None:
        """Make cells up to ``n`` (none are removed) and put them in the scene."""
        old = len(self._cells)
        for i in range(old, n):
            self._cells.append(_Cell(i, None, self._materials, self._ring_geometry,
                                     self._ring_materials, self._outlines, self._no_geometry,
                                     self._spin_materials, registry=self._by_model))
        if n > old:
            self.root.children = tuple(c.group for c in self._cells)

    def set_figures(self, buffers: Sequence) -> None:
        """Show one figure per item of ``buffers``, in order.

        Parameters
        ----------
        buffers : sequence of FigureBuffers or None
            From :func:`figure_arrays` or :mod:`humevo.widgets._display`; ``None`` keeps
            what a shown cell has.
        """
        n = len(buffers)
        if n < 1:
            raise ValueError("set_figures needs at least one figure")
        for i in range(self._count, min(n, len(self._cells))):
            if buffers[i] is None:
                raise ValueError(f"figure {i} is new and needs its buffers")
        for i in range(len(self._cells), n):
            if buffers[i] is None:
                raise ValueError(f"figure {i} is new and needs its buffers")
        self.resize(n)
        for i, b in enumerate(buffers):
            if b is not None:
                for model in self._cells[i].set_buffers(b, spinning=self._spinning):
                    model.close()

    def set_figure(self, index: int, buffers: FigureBuffers) -> None:
        """Replace the geometry of figure ``index``."""
        self._check_index(index)
        if not isinstance(buffers, FigureBuffers):
            raise TypeError(f"buffers must be FigureBuffers, got {type(buffers).__name__}")
        for model in self._cells[index].set_buffers(buffers, spinning=self._spinning):
            model.close()
        if self._cells[index].width + CELL_GAP > self._cell_width + 1e-9:
            self.set_cell_width(self._cells[index].width + CELL_GAP)  # arms never overlap

    def set_cell_width(self, width: float) -> None:
        """Make grid cells ``width`` metres wide (the widest figure plus `CELL_GAP`).

        Rounded up to 0.1 m, at least 1 m; the camera keeps its place. Cells widen at
        once but narrow only for a width `CELL_GAP` smaller: a new width moves every cell
        (at 96 figures some 600 messages), and the widest figure changes every generation.
        """
        width = max(1.0, math.ceil(float(width) * 10 - 1e-6) / 10)
        if not self._count or width > self._cell_width \
                or width < self._cell_width - CELL_GAP - 1e-9:
            self._cell_width = width
            if self._count:
                self._relayout(keep_camera=True)

    @property
    def cell_width(self) -> float:
        """Width of a grid cell in metres."""
        return self._cell_width

    def figure_buffers(self, index: int) -> FigureBuffers | None:
        """The buffers figure ``index`` shows (``None`` while its cell is empty)."""
        self._check_index(index)
        return self._cells[index].buffers

    def figure_vertices(self, index: int) -> np.ndarray:
        """Vertices of figure ``index`` as drawn, (V, 3) metres in its cell's frame."""
        buffers = self.figure_buffers(index)
        if buffers is None:
            return np.zeros((0, 3), np.float32)
        return buffers.vertices()

    # -- layout and camera ------------------------------------------------------------

    def set_order(self, order: Sequence[int]) -> None:
        """Put figure ``order[k]`` in grid slot ``k`` (row by row); figures keep their index.

        Parameters
        ----------
        order : sequence of int
            A permutation of ``range(count)``.
        """
        order = [int(i) for i in order]
        if sorted(order) != list(range(self._count)):
            raise ValueError(f"order must be a permutation of range({self._count}), "
                             f"got {order}")
        if order == self._order:
            return
        self._order = order
        self._relayout(keep_camera=True)

    @property
    def order(self) -> list[int]:
        """Figure shown in each grid slot, row by row."""
        return list(self._order)

    def _relayout(self, keep_camera: bool = False) -> None:
        self.layout = grid_layout(self._count, self.width / self.height, self._cell_width)
        slot = {figure: k for k, figure in enumerate(self._order)}
        for i, cell in enumerate(self._cells):
            visible = i < self._count
            with cell.group.hold_sync():
                cell.group.visible = visible
                if visible:
                    cell.group.position = self.layout.positions[slot[i]]
            if visible:
                cell.set_yaw(self._yaw(self.layout.positions[slot[i]]))
        rows = [("whole grid", -1)] + [(f"row {r + 1}", r) for r in range(self.layout.rows)]
        if [v for _, v in rows] != [v for _, v in self.row_picker.options]:
            self._picking_row = True
            try:
                self.row_picker.options = rows
                self.row_picker.value = -1
            finally:
                self._picking_row = False
        if not keep_camera:
            self.reset_camera()

    def _on_row_picked(self, change) -> None:
        if self._picking_row:
            return
        if change["new"] < 0:
            self.reset_camera()
        else:
            self.focus_row(change["new"])

    def _yaw(self, position) -> float:
        """With `facing`, the turn that points a figure at ``position`` to the grid camera:
        under perspective, figures off centre would otherwise show a different side."""
        if not self.facing:
            return 0.0
        cx, _, cz = self.layout.camera_position
        return math.atan2(cx - position[0], cz - position[2])

    def _check_index(self, index: int) -> None:
        check_int(index, "figure index", lo=0, hi=self._count - 1)
