"""The 96-gene genome: names, layers and defaults (paper sections 2.2-2.6, 3.2)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

#: The twelve unique segments with segment-sizing genes (paper 2.2); left and
#: right segments share one set (lateral symmetry).
SEGMENTS: tuple[str, ...] = (
    "pelvis",
    "lower_trunk",
    "upper_trunk",
    "neck",
    "head",
    "shoulder",
    "upper_arm",
    "forearm",
    "hand",
    "thigh",
    "calf",
    "foot",
)
#: Higher-level parts with part-sizing genes (paper 2.3).
PARTS: tuple[str, ...] = ("legs", "arms", "trunk", "upper_trunk", "lower_trunk")
#: The five sizing parameters, in the paper's order of discussion.
DIMENSIONS: tuple[str, ...] = ("length", "width", "depth", "thickness", "size")
POSTURE: tuple[str, ...] = ("pelvic_tilt", "back_arch")
CHEST: tuple[str, ...] = ("size", "depth", "orientation", "curvature")
HIGH_LEVEL: tuple[str, ...] = ("weight", "height", "muscle", "age", "gender")
#: Layer names, in genome order.
LAYERS: tuple[str, ...] = ("segment", "part", "posture", "deformation", "high_level")

N_GENES = 96
DEFAULT_ALLELE = 0.5


def _names() -> tuple[tuple[str, str], ...]:
    rows = [(f"segment.{s}.{d}", "segment") for s in SEGMENTS for d in DIMENSIONS]
    rows += [(f"part.{p}.{d}", "part") for p in PARTS for d in DIMENSIONS]
    rows += [(f"posture.{p}", "posture") for p in POSTURE]
    rows += [(f"chest.{c}", "deformation") for c in CHEST]
    rows += [(h, "high_level") for h in HIGH_LEVEL]
    return tuple(rows)


_ROWS = _names()
#: Gene names in genome order.
GENE_NAMES: tuple[str, ...] = tuple(name for name, _ in _ROWS)
#: Layer of each gene, in genome order.
GENE_LAYERS: tuple[str, ...] = tuple(layer for _, layer in _ROWS)
GENE_INDEX: dict[str, int] = {name: i for i, name in enumerate(GENE_NAMES)}
assert len(GENE_NAMES) == N_GENES

#: Slice of the genome holding each layer.
LAYER_SLICES: dict[str, slice] = {
    "segment": slice(0, 60),
    "part": slice(60, 85),
    "posture": slice(85, 87),
    "deformation": slice(87, 91),
    "high_level": slice(91, 96),
}


#: Plain words for the body parts in gene names (display names, not code names).
_PLACE = {
    "pelvis": "Hips", "lower_trunk": "Waist", "upper_trunk": "Chest", "neck": "Neck",
    "head": "Head", "shoulder": "Shoulders", "upper_arm": "Upper arms", "forearm": "Forearms",
    "hand": "Hands", "thigh": "Thighs", "calf": "Calves", "foot": "Feet",
}
_PART_PLACE = {"legs": "Whole legs", "arms": "Whole arms", "trunk": "Whole torso",
               "upper_trunk": "Whole upper torso", "lower_trunk": "Whole lower torso"}
#: (low end, high end) of each sizing dimension and named gene, in plain words.
_ENDS = {
    "length": ("short", "long"), "width": ("narrow", "wide"), "depth": ("shallow", "deep"),
    "thickness": ("thin", "thick"), "size": ("small", "big"),
    "posture.pelvic_tilt": ("less", "more"), "posture.back_arch": ("straight", "arched"),
    "chest.size": ("small", "big"), "chest.depth": ("flat", "deep"),
    "chest.orientation": ("down", "up"), "chest.curvature": ("flat", "round"),
    "weight": ("thin", "heavy"), "height": ("short", "tall"), "muscle": ("weak", "strong"),
    "age": ("young", "old"), "gender": ("female", "male"),
}
_LABELS = {
    "posture.pelvic_tilt": "Pelvic tilt", "posture.back_arch": "Back arch",
    "chest.size": "Bust size", "chest.depth": "Bust depth",
    "chest.orientation": "Bust orientation", "chest.curvature": "Bust curvature",
    "weight": "Body weight", "height": "Height", "muscle": "Muscle", "age": "Age",
    "gender": "Gender",
}


def _display(name: str) -> tuple[str, str, str]:
    """(display name, low-end word, high-end word) of gene ``name``."""
    if name in _LABELS:
        low, high = _ENDS[name]
        return _LABELS[name], low, high
    layer, place, dim = name.split(".")
    where = _PART_PLACE[place] if layer == "part" else _PLACE[place]
    low, high = _ENDS[dim]
    return f"{where}: {dim}", low, high


@dataclass(frozen=True, slots=True)
class Gene:
    """One row of the gene table.

    Attributes
    ----------
    index : int
        Position in the genome.
    name : str
        Code name, e.g. ``"segment.lower_trunk.thickness"``.
    layer : str
        One of `LAYERS`.
    default : float
        Default allele (0.5).
    label : str
        Display name in plain words, e.g. ``"Waist: thickness"``.
    low, high : str
        What an allele of 0 and of 1 look like, e.g. ``"thin"`` and ``"heavy"``.
    """

    index: int
    name: str
    layer: str
    default: float
    label: str = ""
    low: str = ""
    high: str = ""


def gene_table() -> tuple[Gene, ...]:
    """Return the 96 genes in genome order.

    Returns
    -------
    table : tuple of Gene
        ``index``, ``name``, ``layer``, ``default`` (0.5), display ``label`` and the
        ``low``/``high`` end words of every gene.
    """
    return tuple(
        Gene(i, name, layer, DEFAULT_ALLELE, *_display(name))
        for i, (name, layer) in enumerate(_ROWS)
    )


def layer_mask(layer: str) -> np.ndarray:
    """Boolean mask of shape (96,) selecting the genes of ``layer``."""
    if layer not in LAYER_SLICES:
        raise ValueError(f"layer must be one of {LAYERS}, got {layer!r}")
    mask = np.zeros(N_GENES, dtype=bool)
    mask[LAYER_SLICES[layer]] = True
    return mask


def default_genome() -> np.ndarray:
    """Return the default genome: shape (96,), every allele 0.5."""
    return np.full(N_GENES, DEFAULT_ALLELE)


def random_genomes(n: int, *, rng=None) -> np.ndarray:
    """Draw ``n`` genomes uniformly from [0, 1]^96.

    Parameters
    ----------
    n : int
        Number of genomes, >= 0.
    rng : int, numpy.random.Generator or None
        Seed or generator (SPEC 7).

    Returns
    -------
    genomes : ndarray of shape (n, 96), float64
    """
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 0:
        raise ValueError(f"n must be a non-negative integer, got {n!r}")
    rng = np.random.default_rng(rng)
    return rng.random((int(n), N_GENES))


def as_genomes(genomes, *, name: str = "genomes") -> tuple[np.ndarray, bool]:
    """Validate a genome or stack of genomes.

    Returns the float64 array of shape (N, 96) and whether the input was a single
    genome. Raises ``TypeError`` for non-numeric input and ``ValueError`` for a
    wrong shape, NaN/inf or alleles outside [0, 1].
    """
    arr = np.asarray(genomes)
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.floating) or np.issubdtype(arr.dtype, np.integer)
    ) or arr.dtype == bool:
        raise TypeError(f"{name} must be a real numeric array, got dtype {arr.dtype}")
    single = arr.ndim == 1
    if arr.ndim not in (1, 2) or arr.shape[-1] != N_GENES:
        raise ValueError(
            f"{name} must have shape (96,) or (N, 96), got shape {arr.shape}"
        )
    arr = np.atleast_2d(arr).astype(np.float64)
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got NaN or inf")
    if arr.size and (arr.min() < 0.0 or arr.max() > 1.0):
        raise ValueError(
            f"{name} alleles must lie in [0, 1], got range "
            f"[{arr.min():.4g}, {arr.max():.4g}]"
        )
    return arr, single


def as_genome(genome, *, name: str = "genome") -> np.ndarray:
    """One genome, validated as `as_genomes` does, as a float64 array of shape (96,)."""
    arr, single = as_genomes(genome, name=name)
    if not single:
        raise ValueError(f"{name} must have shape (96,), got shape {np.shape(genome)}")
    return arr[0]


def genome_from_mapping(values: dict) -> np.ndarray:
    """Genome from a ``{gene name: allele}`` mapping; unnamed genes stay at 0.5.

    Each allele must be a real number in [0, 1] (a string such as ``"0.8"`` or a bool is
    a ``TypeError``, as in a list genome).
    """
    from .jsonio import real_value
    from .limits import quote

    if not isinstance(values, Mapping):
        raise TypeError(f"values must be a mapping of gene names to alleles, got "
                        f"{type(values).__name__}")
    genome = default_genome()
    for key, value in values.items():
        if key not in GENE_INDEX:
            raise ValueError(f"unknown gene name {quote(key)}; see `humevo genes`")
        genome[GENE_INDEX[key]] = real_value(value, f"gene {quote(key)}")
    as_genomes(genome, name="genome")
    return genome
