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




def _set_array(attribute, array):
    """``attribute`` now holding ``array``, or a new one where the dtype changed
    (three.js keeps a buffer's element type)."""
    if attribute.array.dtype != array.dtype:
        return _Attribute(array=array, normalized=False)
    attribute.array = array
    return attribute


def _no_geometry():
    """A tiny geometry that draws nothing (what hidden outlines hold)."""
    return p3.BufferGeometry(
        attributes={"position": p3.BufferAttribute(array=np.zeros((1, 3), np.float32)),
                    "normal": p3.BufferAttribute(array=np.zeros((1, 3), np.float32))},
        index=p3.BufferAttribute(array=np.zeros(3, np.uint16)))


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
    """A BufferAttribute whose ``version`` (pushed back by the browser after every upload)
    is not echoed back to it: three messages less per figure update."""

    version = CInt(-1, allow_none=False).tag(sync=True, echo_update=False)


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


#: What an empty cell holds until its figure's geometry arrives: one degenerate triangle
#: (nothing is drawn) among the eight corners of the int16 cube. The picker's bounding
#: sphere is computed once from these corners and then kept: it holds every quantized
#: figure (whose positions all lie in that cube), so no figure update has to ask the
#: browser for a new sphere (a message, a state sync back and a scene-wide change event).
_CORNERS = np.array([[x, y, z] for x in (-32767, 32767) for y in (-32767, 32767)
                     for z in (-32767, 32767)], np.int16)
_EMPTY = FigureBuffers(_CORNERS, np.zeros((8, 3), np.int8), np.zeros(3, np.uint16), 1.0,
                       (0.0, 0.0, 0.0), 0)


class _Cell:
    """One grid cell: a spinning group holding a figure mesh, its outline, a floor disc
    (edited) and a number label."""

    def __init__(self, index: int, buffers: FigureBuffers | None, materials: dict,
                 ring_geometry, ring_materials, outlines: dict, no_geometry=None,
                 spin_materials: dict | None = None):
        b = _EMPTY if buffers is None else buffers
        self.geometry = p3.BufferGeometry(
            attributes={
                # int16 steps; the mesh's scale and position turn them into metres.
                "position": _Attribute(array=b.position, normalized=False),
                # int8, normalized: the GPU reads -127..127 as -1..1.
                "normal": _Attribute(array=b.normal, normalized=True),
            },
            index=_Attribute(array=b.index, normalized=False),
        )
        self.buffers = buffers
        # The outline shares the figure's geometry (no extra bytes): its back faces,
        # pushed out along the normals in the shader, show as a rim around the body. It
        # is a child of the figure mesh, so it follows the mesh's placement without
        # messages of its own; while hidden it holds ``no_geometry`` (shared by every
        # cell), so an update of the figure's buffers is one change in the browser, not
        # two (each change there travels up the whole scene graph).
        self._no_geometry = no_geometry if no_geometry is not None else self.geometry
        self.outline = _Mesh(
            geometry=self._no_geometry,
            material=outlines["selected"],
            frustumCulled=False,
            visible=False,
            name=f"outline{index}",
        )
        # What is drawn while the population spins (see SPIN_LEVEL): the figure's own
        # geometry, or for a small figure a lighter index over its vertices. Its
        # materials are shown only while spinning, the figure mesh's only while still.
        # While still it holds ``no_geometry``: a mesh holding the figure's geometry
        # relays each change of its buffers up the scene graph in the browser, and two
        # holders made two relays of every update.
        spin_materials = spin_materials or materials
        self.spin_geometry = p3.BufferGeometry(
            attributes={"position": self.geometry.attributes["position"],
                        "normal": self.geometry.attributes["normal"]},
            index=_Attribute(array=b.index, normalized=False),
        )
        self._light = False  # the spin draws spin_geometry (else the full geometry)
        self.spin = _Mesh(geometry=self._no_geometry, material=spin_materials["normal"],
                          frustumCulled=False, name=f"spin{index}")
        self.mesh = _Mesh(
            geometry=self.geometry,
            material=materials["normal"],
            frustumCulled=False,
            name=f"figure{index}",
            position=b.offset,
            scale=(b.scale,) * 3,
            visible=buffers is not None,
            children=[self.outline, self.spin],
        )
        # CircleGeometry lies in XY; turn it -90 deg about X onto the floor.
        s = math.sqrt(0.5)
        self.ring = _Mesh(
            geometry=ring_geometry,
            material=ring_materials["edited"],
            quaternion=(-s, 0.0, 0.0, s),
            position=(0.0, 0.005, 0.0),
            visible=False,
            name=f"ring{index}",
        )
        # Linear filtering without mipmaps: three.js then takes the text canvas as it is
        # (no "not power of two" warning, no resampling); squareTexture off keeps the
        # glyph height the same for every number.
        self.texture = _TextTexture(string=str(index), color=LABEL_COLOR, size=64,
                                      squareTexture=False, minFilter="LinearFilter",
                                      generateMipmaps=False)
        self.label = _Sprite(
            material=p3.SpriteMaterial(map=self.texture, transparent=True, depthTest=False),
            position=(0.0, LABEL_Y, 0.0),
            scale=_label_scale(str(index)),
            name=f"label{index}",
        )
        self.group = _Group(name=f"cell{index}",
                              children=[self.mesh, self.ring, self.label])
        # The picker's bounding sphere, once, from the corners above (see _EMPTY).
        self.geometry.exec_three_obj_method("computeBoundingSphere")
        self.state = "normal"
        self.edited = False
        self.text = str(index)
        self.yaw = 0.0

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

    def _place(self, visible: bool | None = None) -> None:
        # world = R_y(yaw) (offset + scale * position): the figure turns about its own axis
        b = _EMPTY if self.buffers is None else self.buffers
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        ox, oy, oz = b.offset
        with self.mesh.hold_sync():  # one message (the outline, a child, follows)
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

    def show_spin(self, spinning: bool) -> None:
        """Give the spin mesh what it draws while spinning, or nothing while still."""
        if not spinning:
            geometry = self._no_geometry
        else:
            geometry = self.spin_geometry if self._light else self.geometry
        if self.spin.geometry is not geometry:
            self.spin.geometry = geometry

    def set_buffers(self, buffers: FigureBuffers, spinning: bool = False) -> None:
        attributes = self.geometry.attributes
        old = _EMPTY if self.buffers is None else self.buffers
        light = buffers.spin
        if light is None and buffers.level >= SPIN_LEVEL:  # made elsewhere than quantize
            light = spin_index(buffers)

        def vertices():
            attributes["position"].array = buffers.position
            attributes["normal"].array = buffers.normal

        def indices():
            self.geometry.index = _set_array(self.geometry.index, buffers.index)
            if light is not None:
                self.spin_geometry.index = _set_array(self.spin_geometry.index, light)

        # Order the messages so no index points past the vertices in between.
        if len(buffers.position) >= len(old.position):
            vertices()
            indices()
        else:
            indices()
            vertices()
        self._light = light is not None
        self.show_spin(spinning)
        self.buffers = buffers
        self._place(visible=True)


def _label_scale(text: str) -> tuple[float, float, float]:
    """Sprite scale for a text canvas 66 px high and as wide as the text (Arial 64 px)."""
    glyphs = sum(0.39 if ch in "*.,:;" else 0.56 for ch in text)
    aspect = (math.ceil(glyphs * 64) + 2) / 66
    return (LABEL_HEIGHT * aspect, LABEL_HEIGHT, 1.0)
