"""pythreejs adapter for one grid cell: a figure's buffers, outline, floor disc and number label."""

from __future__ import annotations

import math

import numpy as np
import pythreejs as p3
from pythreejs.traits import Euler, Matrix4, Vector3, Vector4
from traitlets import CInt, List

from ._buffers import SPIN_LEVEL, FigureBuffers, quantize, spin_index

STATES = ("normal", "selected", "rejected", "editing")
#: Body colour per state: the body keeps its skin shading when selected; a rejected one
#: turns grey (still shaded). The mark itself is an outline (selected, rejected) and, for
#: a figure edited by hand, a blue disc on the floor, so every combination stays visible.
_COLORS = {
    "normal": ("#d8c2ae", "#000000"),
    "selected": ("#d8c2ae", "#000000"),
    "rejected": ("#7b8290", "#000000"),
    "editing": ("#d8c2ae", "#000000"),
}
_OUTLINE_RGB = {"selected": (1.0, 0.45, 0.0), "rejected": (0.70, 0.15, 0.12)}
_RING_COLORS = {"edited": "#2f74e6"}
#: Outline width as a fraction of the distance to the camera (about 3 px at grid size).
OUTLINE_WIDTH = 0.0028
_OUTLINE_VERTEX = """
void main() {
  vec4 mv = modelViewMatrix * vec4(position, 1.0);
  vec3 n = normalize(normalMatrix * normal);
  // Push the back faces out along the normal by a width that grows with distance,
  // so the outline is a few pixels wide from the grid and from close up alike.
  mv.xyz += n * %(width)s * max(-mv.z, 1.0);
  gl_Position = projectionMatrix * mv;
}
"""
_OUTLINE_FRAGMENT = "void main() { gl_FragColor = vec4(%.3f, %.3f, %.3f, 1.0); }"
#: Number labels: one glyph height for every number (the sprite widens with the text).
LABEL_HEIGHT = 0.3
LABEL_Y = -0.32
LABEL_COLOR = "#30343b"
#: An edited figure's number turns blue too: from the grid's low camera the disc at its
#: feet is only a few pixels high.
EDITED_LABEL_COLOR = "#1f5fd0"




def _no_geometry():
    """A tiny geometry that draws nothing (what hidden outlines hold)."""
    return p3.BufferGeometry(
        attributes={"position": _Attribute(array=np.zeros((1, 3), np.float32)),
                    "normal": _Attribute(array=np.zeros((1, 3), np.float32))},
        index=_Attribute(array=np.zeros(3, np.uint16)))


def figure_arrays(vertices, faces, normals) -> FigureBuffers:
    """Validate one mesh and quantize it to the buffers sent to the browser.

    Returns
    -------
    FigureBuffers
        int16 positions (with the scale and offset the mesh's matrix applies), int8
        normalized normals, uint16 (or uint32) indices.
    """
    return quantize(vertices, faces, normals)


def payload_bytes(buffers: FigureBuffers) -> int:
    """Bytes of the binary buffers one figure sends (positions + normals + index)."""
    return buffers.nbytes


class _Attribute(p3.BufferAttribute):
    """A BufferAttribute made once and never changed, that the browser sends nothing back
    for. The browser makes its attribute with ``version`` 1 (three.js counts each upload
    request) and sends the model its version whenever it differs, and it re-uploads an
    attribute whose array changes and sends the new version each time: one message up,
    and two kernel status messages down, for each array. A model that starts at 1 and
    whose array is never replaced (a figure update makes new attributes) sends none."""

    version = CInt(1, allow_none=False).tag(sync=True, echo_update=False)


def figure_geometry(buffers: FigureBuffers):
    """A new pythreejs geometry for ``buffers``."""
    position = _Attribute(array=buffers.position, normalized=False)  # int16 steps
    normal = _Attribute(array=buffers.normal, normalized=True)  # the GPU reads -1..1
    return p3.BufferGeometry(attributes={"position": position, "normal": normal},
                             index=_Attribute(array=buffers.index, normalized=False))


def light_geometry(geometry, light: np.ndarray):
    """A new geometry drawing the lighter index ``light`` over ``geometry``'s position
    and normal attributes (no bytes but the index)."""
    return p3.BufferGeometry(attributes=dict(geometry.attributes),
                             index=_Attribute(array=light, normalized=False))


_IDENTITY = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]


def _quiet(cls, *extra):
    """``cls`` whose placement (and ``extra`` trait names) is not echoed back to the
    browser: the browser sends these back after the kernel sets them (with the matrix it
    made) or after making the object, and ipywidgets would echo all of that once more
    (a message and, in the browser, a change relayed up the whole scene graph, for each
    object; at 96 figures some 800 messages while the widget starts)."""
    def quiet(trait):
        return trait.tag(sync=True, echo_update=False)

    traits = {
        "position": quiet(Vector3(default_value=[0, 0, 0])),
        "quaternion": quiet(Vector4(default_value=[0, 0, 0, 1])),
        "rotation": quiet(Euler(default_value=[0, 0, 0, "XYZ"])),
        "scale": quiet(Vector3(default_value=[1, 1, 1])),
        "matrix": quiet(Matrix4(default_value=_IDENTITY)),
    }
    extras = {"morphTargetInfluences": lambda: List(), "version": lambda: CInt(0)}
    traits.update({name: quiet(extras[name]()) for name in extra})
    if "version" in extra:  # a texture: no placement
        traits = {"version": traits["version"]}
    return type(cls.__name__, (cls,), {**traits, "__doc__": cls.__doc__})


_Mesh = _quiet(p3.Mesh, "morphTargetInfluences")
_Group = _quiet(p3.Group)
_Sprite = _quiet(p3.Sprite)
_TextTexture = _quiet(p3.TextTexture, "version")


#: Where an empty cell's mesh stands (it draws nothing until its figure arrives).
_EMPTY = FigureBuffers(np.zeros((1, 3), np.int16), np.zeros((1, 3), np.int8),
                       np.zeros(3, np.uint16), 1.0, (0.0, 0.0, 0.0), 0)


class _Cell:
    """One grid cell: a spinning group holding a figure mesh, its outline, a floor disc
    (edited) and a number label."""

    def __init__(self, index: int, buffers: FigureBuffers | None, materials: dict,
                 ring_geometry, ring_materials, outlines: dict, no_geometry=None,
                 spin_materials: dict | None = None, registry: dict | None = None):
        b = _EMPTY if buffers is None else buffers
        self.index = index
        #: model id -> cell index of every part a click can hit (the view's picking map)
        self._registry = {} if registry is None else registry
        # Until its figure arrives the cell holds ``no_geometry`` (shared by every cell);
        # each figure then comes in geometries of its own (see set_buffers).
        self._no_geometry = no_geometry if no_geometry is not None else _no_geometry()
        self.geometry = self._no_geometry
        self._light = None  # a small figure's lighter index (see show_spin)
        self.spin_geometry = None  # the geometry drawing it, made when first spun
        self._retired: list = []  # models the last update replaced (see set_buffers)
        self.buffers = None
        # The outline shares the figure's geometry (no extra bytes): its back faces,
        # pushed out along the normals in the shader, show as a rim around the body. It
        # is a child of the figure mesh, so it follows the mesh's placement without
        # messages of its own; while hidden it holds ``no_geometry``, so a figure update
        # is one change in the browser, not two (each change there travels up the whole
        # scene graph).
        self.outline = _Mesh(
            geometry=self._no_geometry,
            material=outlines["selected"],
            visible=False,
            name=f"outline{index}",
        )
        # What is drawn while the population spins (see SPIN_LEVEL): the figure's own
        # geometry, or for a small figure a lighter index over its vertices. Its
        # materials are shown only while spinning, the figure mesh's only while still.
        # Made when the population first spins (see show_spin), and while still it holds
        # ``no_geometry``: two holders of the figure's geometry made two relays of every
        # change in the browser.
        self._spin_materials = spin_materials or materials
        self.spin = None
        self.mesh = _Mesh(
            geometry=self._no_geometry,
            material=materials["normal"],
            name=f"figure{index}",
            position=b.offset,
            scale=(b.scale,) * 3,
            visible=False,
            children=[self.outline],
        )
        # The floor disc of an edited figure, made when the figure is first edited: the
        # browser makes every model it is sent before it draws any, and each mesh it
        # makes sends the kernel a message back.
        self._ring_parts = (ring_geometry, ring_materials["edited"])
        self.ring = None
        # Linear filtering without mipmaps: three.js then takes the text canvas as it is
        # (no "not power of two" warning, no resampling); squareTexture off keeps the
        # glyph height the same for every number.
        self.texture = _TextTexture(string=str(index), color=LABEL_COLOR, size=64,
                                      squareTexture=False, minFilter="LinearFilter",
                                      generateMipmaps=False)
        label_scale = _label_scale(str(index))
        self.label = _Sprite(
            material=p3.SpriteMaterial(map=self.texture, transparent=True, depthTest=False),
            position=(0.0, LABEL_Y, 0.0),
            scale=label_scale,
            name=f"label{index}",
        )
        self.group = _Group(name=f"cell{index}", children=[self.mesh, self.label])
        for part in (self.mesh, self.outline, self.label):
            self._registry[part.model_id] = index
        self.state = "normal"
        self.edited = False
        self.text = str(index)
        self.yaw = 0.0
        if buffers is not None:
            self.set_buffers(buffers)

    def set_yaw(self, yaw: float) -> None:
        """Turn the figure ``yaw`` radians about its vertical axis (+Y), under the spin."""
        if yaw != self.yaw:
            self.yaw = yaw
            self._place()

    def set_outline(self, material) -> None:
        """Draw the outline in ``material`` around the figure; ``None`` hides it."""
        with self.outline.hold_sync():
            if material is None:
                self.outline.visible = False
                self.outline.geometry = self._no_geometry
            else:
                self.outline.geometry = self.geometry
                self.outline.material = material
                self.outline.visible = True

    def _place(self, visible: bool | None = None, geometry=None) -> None:
        # world = R_y(yaw) (offset + scale * position): the figure turns about its own axis
        b = _EMPTY if self.buffers is None else self.buffers
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        ox, oy, oz = b.offset
        with self.mesh.hold_sync():  # one message (the outline, a child, follows)
            if geometry is not None:
                self.mesh.geometry = geometry
            self.mesh.position = (c * ox + s * oz, oy, -s * ox + c * oz)
            self.mesh.quaternion = (0.0, math.sin(self.yaw / 2), 0.0, math.cos(self.yaw / 2))
            self.mesh.scale = (b.scale,) * 3
            if visible is not None:
                self.mesh.visible = visible

    @property
    def width(self) -> float:
        """Width in x (metres) of the figure shown; 0 for an empty cell."""
        b = self.buffers
        if b is None or len(b.position) == 0:
            return 0.0
        return float(np.ptp(b.position[:, 0].astype(np.float64))) * b.scale

    @property
    def level(self) -> int | None:
        return None if self.buffers is None else self.buffers.level

    def set_edited(self, edited: bool) -> None:
        """Show (``True``) or hide the floor disc; the disc is made when first shown."""
        if edited and self.ring is None:
            # CircleGeometry lies in XY; turn it -90 deg about X onto the floor.
            s = math.sqrt(0.5)
            geometry, material = self._ring_parts
            self.ring = _Mesh(geometry=geometry, material=material,
                              quaternion=(-s, 0.0, 0.0, s), position=(0.0, 0.005, 0.0),
                              name=f"ring{self.index}")
            self._registry[self.ring.model_id] = self.index
            self.group.children = (*self.group.children, self.ring)
        elif self.ring is not None:
            self.ring.visible = edited

    def set_materials(self, state: str, material) -> None:
        """Draw the figure in ``material`` (and its spin in the spin look of ``state``)."""
        self.mesh.material = material
        if self.spin is not None:
            self.spin.material = self._spin_materials[state]

    def show_spin(self, spinning: bool) -> None:
        """Give the spin mesh what it draws while spinning, or nothing while still."""
        if not spinning:
            if self.spin is not None and self.spin.geometry is not self._no_geometry:
                self.spin.geometry = self._no_geometry
            return
        if self._light is not None and self.spin_geometry is None:
            self.spin_geometry = light_geometry(self.geometry, self._light)
        geometry = self.geometry if self.spin_geometry is None else self.spin_geometry
        if self.spin is None:
            self.spin = _Mesh(geometry=geometry, material=self._spin_materials[self.state],
                              name=f"spin{self.index}")
            self._registry[self.spin.model_id] = self.index
            self.mesh.children = (*self.mesh.children, self.spin)
        elif self.spin.geometry is not geometry:
            self.spin.geometry = geometry

    def set_buffers(self, buffers: FigureBuffers, spinning: bool = False) -> list:
        """Show ``buffers``; returns models for the caller to close now.

        Each figure comes in new geometries (:func:`figure_geometry`): the browser makes
        them and sends nothing back, where replacing the arrays of existing attributes
        had it send each attribute's new version (one message up and two status
        messages down per array, four arrays a figure). The models an update replaces
        are returned by the update after it, when the browser has long moved on to
        others: closed with that update's messages, they cost no frame of their own.
        """
        light = buffers.spin
        if light is None and buffers.level >= SPIN_LEVEL:  # made elsewhere than quantize
            light = spin_index(buffers)
        old = [] if self.geometry is self._no_geometry else _models(self.geometry)
        if self.spin_geometry is not None:
            old += [self.spin_geometry, self.spin_geometry.index]
        close, self._retired = self._retired, old
        # the lighter geometry is made when the figure spins (most generations never do)
        self.geometry, self._light, self.spin_geometry = figure_geometry(buffers), light, None
        self.buffers = buffers
        self._place(visible=True, geometry=self.geometry)
        if self.outline.visible:
            self.outline.geometry = self.geometry
        self.show_spin(spinning)
        return close


def _models(geometry) -> list:
    """A figure geometry and its attribute models."""
    return [geometry, geometry.index, *geometry.attributes.values()]


def _label_scale(text: str) -> tuple[float, float, float]:
    """Sprite scale for a text canvas 66 px high and as wide as the text (Arial 64 px)."""
    glyphs = sum(0.39 if ch in "*.,:;" else 0.56 for ch in text)
    aspect = (math.ceil(glyphs * 64) + 2) / 66
    return (LABEL_HEIGHT * aspect, LABEL_HEIGHT, 1.0)
