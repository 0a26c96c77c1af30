"""The prototype body and the designer matrices as data (paper 2.1-2.6).

A :class:`Model` is built from two JSON documents shipped in ``humevo/data``: a
prototype (segments, joints, metaballs, the blend graph) and a designer document
(maximum scales, the part mask M, posture and deformation limits, the high-level W,
Xmin, Xmax). Two prototypes ship (:data:`PROTOTYPES`): ``paper``, the paper's
35 metaballs (``prototype.json`` + ``designer.json``), and ``detailed``
(``detailed-prototype.json`` + ``detailed-designer.json``). :func:`load_model`
returns either, cached; load the documents with :func:`load_prototype_data` /
:func:`load_designer_data`, change the dictionaries, and pass them to
:meth:`Model.from_data`.

Balls blend along the prototype's blend graph (:mod:`humevo.blend_graph`).
"""

from __future__ import annotations

import copy
import json
from dataclasses import dataclass
from functools import cache, lru_cache
from importlib import resources

import numpy as np

from .blend_graph import blend_graph
from .genes import (
    CHEST,
    GENE_INDEX,
    HIGH_LEVEL,
    N_GENES,
    PARTS,
    POSTURE,
    SEGMENTS,
)

_AXIS = {"x": 0, "y": 1, "z": 2}
_MIRROR = np.diag([-1.0, 1.0, 1.0])
#: The low-level genes that high-level genes act on (eq. 12): all but the high-level ones.
N_LOW = N_GENES - len(HIGH_LEVEL)


def _readonly(a) -> np.ndarray:
    arr = np.array(a, dtype=np.float64) if not isinstance(a, np.ndarray) else a.copy()
    arr.flags.writeable = False
    return arr


def _euler_xyz(deg) -> np.ndarray:
    rx, ry, rz = np.radians(np.asarray(deg, dtype=float))
    cx, sx, cy, sy, cz, sz = np.cos(rx), np.sin(rx), np.cos(ry), np.sin(ry), np.cos(rz), np.sin(rz)
    mx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    my = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    mz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    return mz @ my @ mx


def _load_json(name: str) -> dict:
    text = resources.files("humevo.data").joinpath(name).read_text(encoding="utf-8")
    return json.loads(text)


#: The shipped prototypes, by name.
PROTOTYPES: tuple[str, ...] = ("paper", "detailed")
#: The prototype the Python API uses where none is named (the paper's, which the
#: teaching notebooks and the paper's equations are written against).
DEFAULT_PROTOTYPE = "paper"
#: The prototype a person sees where none is named: the command line's ``mesh`` and
#: ``new`` and a new run of the widget.
SHOWN_PROTOTYPE = "detailed"
_FILES = {
    "paper": ("prototype.json", "designer.json"),
    "detailed": ("detailed-prototype.json", "detailed-designer.json"),
}


def _prototype_name(name) -> str:
    if not isinstance(name, str):
        raise TypeError(f"prototype must be one of {PROTOTYPES}, got {type(name).__name__}")
    if name not in _FILES:
        raise ValueError(f"prototype must be one of {PROTOTYPES}, got {name!r}")
    return name


def _shipped(name: str, which: int) -> dict:
    file = _FILES[_prototype_name(name)][which]
    if not resources.files("humevo.data").joinpath(file).is_file():
        raise ValueError(f"prototype {name!r} is not installed (humevo/data/{file} is missing)")
    return _cached_json(file)


def load_prototype_data(name: str = "paper") -> dict:
    """Return a fresh, editable copy of a shipped prototype document.

    Parameters
    ----------
    name : str
        One of :data:`PROTOTYPES` (default ``"paper"``: ``prototype.json``).
    """
    return copy.deepcopy(_shipped(name, 0))


def load_designer_data(name: str = "paper") -> dict:
    """Return a fresh, editable copy of a shipped designer document (see
    :func:`load_prototype_data`)."""
    return copy.deepcopy(_shipped(name, 1))


@cache
def _load_model(name: str) -> Model:
    return Model.from_data(load_prototype_data(name), load_designer_data(name), name=name)


def load_model(name: str = DEFAULT_PROTOTYPE) -> Model:
    """The shipped model of prototype ``name`` (one of :data:`PROTOTYPES`), cached.

    Raises ``ValueError`` for an unknown name or a prototype whose files are missing.
    """
    return _load_model(_prototype_name(name))


def resolve_model(model=None, prototype=None) -> Model:
    """The model a public function works with: ``model``, else prototype ``prototype``,
    else the default prototype. Giving both is an error."""
    if model is not None:
        if prototype is not None:
            raise ValueError("give model or prototype, not both")
        if not isinstance(model, Model):
            raise TypeError(f"model must be a humevo.Model or None, got {type(model).__name__}")
        return model
    return load_model(DEFAULT_PROTOTYPE if prototype is None else prototype)


@cache
def _cached_json(name: str) -> dict:
    return _load_json(name)


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ValueError(message)


@lru_cache(maxsize=64)  # Model compares by identity: one entry per model object
def _symmetric(model) -> bool:
    """`Model.is_symmetric`, worked out once per model (it walks every ball's name, and
    every figure placed asks: a fifth of a coarse figure's meshing)."""
    centre_seg = np.array([s == "center" for s in model.segment_side])
    if np.any(model.joint_rest[centre_seg, 0] != 0.0):
        return False
    mirrored = {n[2:] for n in model.ball_names if n.startswith("r_")}
    for b, name in enumerate(model.ball_names):
        if name.startswith(("l_", "r_")) and name[2:] in mirrored:
            continue
        r = model.ball_rotation[b]
        if model.ball_center[b, 0] != 0.0 or np.any(r[0, 1:] != 0) or np.any(r[1:, 0] != 0):
            return False
    return True


@dataclass(frozen=True, slots=True, eq=False)
class Model:
    """Prototype geometry and designer matrices as read-only arrays.

    Segments are in topological order (parents first); ``S`` = 19 segments and
    ``B`` = 35 metaballs for the shipped prototype. All positions are rest-pose
    world coordinates in metres.
    """

    segment_names: tuple[str, ...]
    joint_names: tuple[str, ...]
    segment_parent: np.ndarray  # (S,) int, -1 for the root
    segment_gene: np.ndarray  # (S,) index into genes.SEGMENTS
    segment_side: tuple[str, ...]  # "center" | "left" | "right"
    joint_rest: np.ndarray  # (S, 3) joint (pivot) of each segment
    axis_of: np.ndarray  # (S, 3) local axis index of (width, length, depth)
    ball_names: tuple[str, ...]
    ball_segment: np.ndarray  # (B,) int
    ball_center: np.ndarray  # (B, 3)
    ball_radii: np.ndarray  # (B, 3) visible radii
    ball_rotation: np.ndarray  # (B, 3, 3) segment_from_ball rotation at rest
    ball_strength: np.ndarray  # (B,)
    ball_exponent: np.ndarray  # (B,)
    ball_group: np.ndarray  # (B,) index into group_names
    group_names: tuple[str, ...]
    blend_cliques: tuple[tuple[int, ...], ...]  # maximal cliques of the blend graph
    chest_balls: np.ndarray  # (2,) indices of the chest pair (left first)
    iso_level: float
    segment_s_max: np.ndarray  # (12,)
    part_s_max: float
    part_mask: np.ndarray  # (5, S) eq. (6) M, expanded to all segments
    posture_joint: np.ndarray  # (S,) index into posture joints, -1 if none
    posture_default: np.ndarray  # (J,) degrees
    posture_min: np.ndarray  # (J, 2) degrees
    posture_max: np.ndarray  # (J, 2)
    chest_attributes: tuple[str, ...]
    chest_default: np.ndarray  # (A,)
    chest_weight: np.ndarray  # (A, 4)
    chest_min: np.ndarray  # (A, 4)
    chest_max: np.ndarray  # (A, 4)
    high_weight: np.ndarray  # (91, 5) eq. (12) W
    high_min: np.ndarray  # (91, 5) Xmin
    high_max: np.ndarray  # (91, 5) Xmax
    prototype_data: dict
    designer_data: dict
    name: str = "custom"

    @property
    def blends_all(self) -> bool:
        """Whether every ball blends with every other (one clique: the paper's field)."""
        return len(self.blend_cliques) == 1

    @property
    def n_segments(self) -> int:
        return len(self.segment_names)

    @property
    def n_balls(self) -> int:
        return len(self.ball_names)

    @property
    def support_factor(self) -> np.ndarray:
        """Support radius over visible radius of each ball, shape (B,)."""
        ratio = np.clip(self.iso_level / self.ball_strength, 0.0, 1.0 - 1e-9)
        return 1.0 / np.sqrt(1.0 - np.cbrt(ratio))

    @property
    def is_symmetric(self) -> bool:
        """Whether every body built from this model mirrors exactly across X = 0.

        Left/right segments and mirrored balls are symmetric by construction; a
        centre segment is symmetric when its joint and its unmirrored balls sit on
        X = 0 and their rotations do not mix X with Y or Z. Posture turns about X
        and keeps the symmetry.
        """
        return _symmetric(self)

    @classmethod
    def from_data(cls, prototype: dict | None = None, designer: dict | None = None, *,
                  name: str = "custom") -> Model:
        """Build a model from prototype and designer dictionaries (defaults: the shipped
        ``paper`` ones); ``name`` labels it (sessions record it)."""
        label = str(name)
        prototype = load_prototype_data() if prototype is None else copy.deepcopy(prototype)
        designer = load_designer_data() if designer is None else copy.deepcopy(designer)
        _check(prototype.get("format") == "humevo-prototype",
               "prototype must be a humevo-prototype document (key 'format')")
        _check(designer.get("format") == "humevo-designer",
               "designer must be a humevo-designer document (key 'format')")
        seg_names: list[str] = []
        joints: list[str] = []
        parents: list[int] = []
        genes: list[int] = []
        sides: list[str] = []
        joint_rest: list[np.ndarray] = []
        axes: list[list[int]] = []
        index: dict[str, int] = {}
        axes_table = prototype["axes"]
        for spec in prototype["segments"]:
            side = spec.get("side", "center")
            _check(side in ("center", "left"),
                   f"segment {spec['name']!r}: side must be 'center' or 'left', got {side!r}")
            _check(spec["gene"] in SEGMENTS,
                   f"segment {spec['name']!r}: gene must be one of {SEGMENTS}, "
                   f"got {spec['gene']!r}")
            amap = axes_table[spec["axes"]]
            axis_row = [_AXIS[amap["width"]], _AXIS[amap["length"]], _AXIS[amap["depth"]]]
            _check(sorted(axis_row) == [0, 1, 2],
                   f"axes {spec['axes']!r} must use x, y and z once each")
            variants = [("", "center")] if side == "center" else [("l_", "left"), ("r_", "right")]
            for prefix, s in variants:
                name = prefix + spec["name"]
                parent = spec["parent"]
                if parent is not None:
                    pname = parent if parent in index else prefix + parent
                    _check(pname in index,
                           f"segment {spec['name']!r}: parent {parent!r} must come before it")
                    parents.append(index[pname])
                else:
                    parents.append(-1)
                pos = np.array(spec["joint_position"], dtype=float)
                if s == "right":
                    pos = _MIRROR @ pos
                index[name] = len(seg_names)
                seg_names.append(name)
                joints.append(prefix + spec["joint"])
                genes.append(SEGMENTS.index(spec["gene"]))
                sides.append(s)
                joint_rest.append(pos)
                axes.append(axis_row)
        _check(parents.count(-1) == 1, "prototype must have exactly one root segment")

        ball_names, ball_seg, centres, radii, rots, strengths, exps = [], [], [], [], [], [], []
        groups: list[str] = []
        chest: list[int] = []
        for spec in prototype["metaballs"]:
            base = spec["segment"]
            mirror = bool(spec.get("mirror", False))
            if base in index:
                variants = [("l_", index[base], False), ("r_", index[base], True)] if mirror \
                    else [("", index[base], False)]
            else:
                _check("l_" + base in index, f"metaball {spec['name']!r}: unknown segment {base!r}")
                variants = [("l_", index["l_" + base], False), ("r_", index["r_" + base], True)]
            rot0 = _euler_xyz(spec.get("rotation_deg", [0.0, 0.0, 0.0]))
            group = spec.get("group")
            _check(group is None or (isinstance(group, str) and group != ""),
                   f"metaball {spec['name']!r}: group must be a non-empty string, got {group!r}")
            for prefix, seg, flip in variants:
                groups.append(seg_names[seg] if group is None else prefix + group)
                c = np.array(spec["center"], dtype=float)
                r = np.array(spec["radii"], dtype=float)
                _check(r.shape == (3,) and bool(np.all(r > 0)),
                       f"metaball {spec['name']!r}: radii must be 3 positive numbers, got {r}")
                rot = _MIRROR @ rot0 @ _MIRROR if flip else rot0
                if flip:
                    c = _MIRROR @ c
                if spec["name"] == "chest":
                    chest.append(len(ball_names))
                ball_names.append(prefix + spec["name"])
                ball_seg.append(seg)
                centres.append(c)
                radii.append(r)
                rots.append(rot)
                strengths.append(float(spec.get("strength", 1.0)))
                exps.append(float(spec.get("exponent", 2.0)))
        _check(len(chest) == 2, "prototype must have one mirrored metaball named 'chest'")
        group_names, ball_group, cliques = blend_graph(groups, prototype.get("blend"))

        n_seg = len(seg_names)
        seg_gene = np.array(genes)
        s_max = np.array([designer["segment_s_max"][s] for s in SEGMENTS], dtype=float)
        _check(bool(np.all(s_max > 1.0)), "segment_s_max values must be > 1")
        mask_unique = np.zeros((len(PARTS), len(SEGMENTS)))
        for p, part in enumerate(PARTS):
            for seg, w in designer["part_mask"][part].items():
                _check(seg in SEGMENTS, f"part_mask[{part!r}]: unknown segment {seg!r}")
                mask_unique[p, SEGMENTS.index(seg)] = float(w)
        part_mask = mask_unique[:, seg_gene]

        post = designer["posture"]
        pjoints = post["joints"]
        posture_joint = np.full(n_seg, -1)
        for s, jname in enumerate(joints):
            bare = jname[2:] if jname[:2] in ("l_", "r_") else jname
            if bare in pjoints:
                posture_joint[s] = pjoints.index(bare)
        pmin = np.array([post[p]["min_deg"] for p in POSTURE], dtype=float).T
        pmax = np.array([post[p]["max_deg"] for p in POSTURE], dtype=float).T

        ch = designer["chest"]
        attrs = tuple(ch["attributes"])
        cw = np.zeros((len(attrs), len(CHEST)))
        cmin = np.zeros_like(cw)
        cmax = np.zeros_like(cw)
        cdef = np.array(ch["default"], dtype=float)
        for k, param in enumerate(CHEST):
            for attr, (w, lo, hi) in ch[param].items():
                _check(attr in attrs, f"chest[{param!r}]: unknown attribute {attr!r}")
                i = attrs.index(attr)
                cw[i, k], cmin[i, k], cmax[i, k] = w, lo, hi
        # Attributes a parameter does not touch sit at the default (L then adds 0).
        cmin = np.where(cw == 0, cdef[:, None], cmin)
        cmax = np.where(cw == 0, cdef[:, None], cmax)

        hw = np.zeros((N_LOW, len(HIGH_LEVEL)))
        hmin = np.zeros_like(hw)
        hmax = np.zeros_like(hw)
        for k, h in enumerate(HIGH_LEVEL):
            for gene, (w, lo, hi) in designer["high_level"][h].items():
                _check(gene in GENE_INDEX and GENE_INDEX[gene] < N_LOW,
                       f"high_level[{h!r}]: {gene!r} is not a lower-level gene")
                i = GENE_INDEX[gene]
                hw[i, k], hmin[i, k], hmax[i, k] = w, lo, hi

        return cls(
            segment_names=tuple(seg_names),
            joint_names=tuple(joints),
            segment_parent=_readonly(np.array(parents)),
            segment_gene=_readonly(seg_gene),
            segment_side=tuple(sides),
            joint_rest=_readonly(np.array(joint_rest)),
            axis_of=_readonly(np.array(axes)),
            ball_names=tuple(ball_names),
            ball_segment=_readonly(np.array(ball_seg)),
            ball_center=_readonly(np.array(centres)),
            ball_radii=_readonly(np.array(radii)),
            ball_rotation=_readonly(np.array(rots)),
            ball_strength=_readonly(np.array(strengths)),
            ball_exponent=_readonly(np.array(exps)),
            ball_group=_readonly(ball_group),
            group_names=group_names,
            blend_cliques=cliques,
            chest_balls=_readonly(np.array(chest)),
            iso_level=float(prototype["iso_level"]),
            segment_s_max=_readonly(s_max),
            part_s_max=float(designer["part_s_max"]),
            part_mask=_readonly(part_mask),
            posture_joint=_readonly(posture_joint),
            posture_default=_readonly(np.array(post["default_deg"], dtype=float)),
            posture_min=_readonly(pmin),
            posture_max=_readonly(pmax),
            chest_attributes=attrs,
            chest_default=_readonly(cdef),
            chest_weight=_readonly(cw),
            chest_min=_readonly(cmin),
            chest_max=_readonly(cmax),
            high_weight=_readonly(hw),
            high_min=_readonly(hmin),
            high_max=_readonly(hmax),
            prototype_data=prototype,
            designer_data=designer,
            name=label,
        )


def default_model() -> Model:
    """The model of the default prototype (:data:`DEFAULT_PROTOTYPE`), cached."""
    return load_model(DEFAULT_PROTOTYPE)


__all__ = [
    "DEFAULT_PROTOTYPE",
    "SHOWN_PROTOTYPE",
    "Model",
    "PROTOTYPES",
    "default_model",
    "load_designer_data",
    "load_model",
    "load_prototype_data",
    "resolve_model",
]
