"""Interactive evolution over genomes: pure GA operators and the ask/tell run (paper section 3.2).

The operators (`initial_population`, `crossover`, `mutate`, `breed`) are pure functions over
``(N, 96)`` arrays that take a keyword-only ``numpy.random.Generator`` and never change their
inputs. `Evolution` is the one stateful shell: it holds the history of every generation, the
random state, and optionally a session file that it saves after every change.
"""

from __future__ import annotations

import dataclasses
import functools
import os
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

import numpy as np

from humevo import preference as _preference
from humevo import session as _session
from humevo.genes import LAYER_SLICES, LAYERS, N_GENES, as_genomes

__all__ = [
    "Settings",
    "Record",
    "Evolution",
    "initial_population",
    "crossover",
    "mutate",
    "breed",
    "KINDS",
]

#: Kinds of history record: the first population, a bred generation, a hand edit of one
#: figure, and a fresh random population asked for mid-run.
KINDS: tuple[str, ...] = ("initial", "bred", "edit", "new")

# A cut sits between two loci, so a genome of 96 genes has 95 places to switch parent.
_MAX_POINTS = N_GENES - 1


# --------------------------------------------------------------------------- validation


def _check_rng(rng) -> np.random.Generator:
    if not isinstance(rng, np.random.Generator):
        raise TypeError(
            "rng must be a numpy.random.Generator (use numpy.random.default_rng(seed)), "
            f"got {type(rng).__name__}"
        )
    return rng


def _int(value, name: str, *, lo: int, hi: int | None = None) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        raise TypeError(f"{name} must be an integer, got {type(value).__name__} {value!r}")
    value = int(value)
    if value < lo or (hi is not None and value > hi):
        expected = f">= {lo}" if hi is None else f"in [{lo}, {hi}]"
        raise ValueError(f"{name} must be an integer {expected}, got {value}")
    return value


def _float(value, name: str, *, lo: float = 0.0, hi: float = np.inf) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise TypeError(f"{name} must be a real number, got {type(value).__name__} {value!r}")
    value = float(value)
    if not np.isfinite(value) or value < lo or value > hi:
        expected = f">= {lo:g}" if hi == np.inf else f"in [{lo:g}, {hi:g}]"
        raise ValueError(f"{name} must be a finite number {expected}, got {value!r}")
    return value


def _layer_weights(value) -> tuple[tuple[str, float], ...]:
    """Normalise layer weights to one ``(layer, weight)`` pair per layer, in genome order."""
    if value is None:
        return tuple((layer, 1.0) for layer in LAYERS)
    if isinstance(value, Mapping):
        items = list(value.items())
    elif isinstance(value, Iterable) and not isinstance(value, (str, bytes)):
        try:
            items = [tuple(pair) for pair in value]
        except TypeError:
            items = None
        if items is None or any(len(pair) != 2 for pair in items):
            raise TypeError(
                "layer_weights must be a mapping {layer: weight} or (layer, weight) pairs, "
                f"got {value!r}"
            )
    else:
        raise TypeError(
            f"layer_weights must be a mapping {{layer: weight}} or None, got "
            f"{type(value).__name__}"
        )
    weights = dict.fromkeys(LAYERS, 1.0)
    for layer, weight in items:
        if layer not in weights:
            raise ValueError(f"layer_weights keys must be among {LAYERS}, got {layer!r}")
        weights[layer] = _float(weight, f"layer_weights[{layer!r}]")
    return tuple(weights.items())


def _gene_weights(layer_weights) -> np.ndarray:
    """Per-gene weight, shape (96,), from per-layer weights."""
    weights = np.empty(N_GENES)
    for layer, weight in _layer_weights(layer_weights):
        weights[LAYER_SLICES[layer]] = weight
    return weights


def _indices(values, name: str, size: int) -> tuple[int, ...]:
    """Validate a collection of figure indices into a population of ``size``."""
    if isinstance(values, (int, np.integer)) and not isinstance(values, bool):
        values = (values,)
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise TypeError(
            f"{name} must be a sequence of integer figure indices, got {type(values).__name__}"
        )
    out: list[int] = []
    seen: set[int] = set()
    for value in np.asarray(list(values), dtype=object).ravel().tolist():
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(
                f"{name} must contain integer figure indices, got {type(value).__name__} "
                f"{value!r}"
            )
        value = int(value)
        if not 0 <= value < size:
            raise ValueError(
                f"{name} index {value} out of range for population of {size}"
            )
        if value in seen:
            raise ValueError(f"{name} index {value} given more than once")
        seen.add(value)
        out.append(value)
    return tuple(out)


def _population(population, name: str = "population") -> np.ndarray:
    arr, single = as_genomes(population, name=name)
    if single or arr.shape[0] == 0:
        raise ValueError(
            f"{name} must have shape (N, 96) with N >= 1, got shape {np.shape(population)}"
        )
    return arr


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True, slots=True)
class Settings:
    """The knobs of the evolution interface (paper figure 7), validated on construction.

    Parameters
    ----------
    population : int
        Number of figures in every generation, >= 1.
    deviation : float
        In [0, 1]: how far initial alleles may stray from the default 0.5 (0 gives the
        prototype, 1 the whole [0, 1] range).
    layer_weights : mapping {layer: weight} or None
        Weight in [0, inf) scaling ``deviation`` for each layer of `humevo.genes.LAYERS`;
        missing layers weigh 1.0. Stored as ``(layer, weight)`` pairs for all five layers,
        in genome order (hashable); ``dict(settings.layer_weights)`` gives a mapping.
    mutation_amount : float
        Standard deviation of the Gaussian added to a mutated allele, >= 0.
    mutation_rate : float
        Probability in [0, 1] that a gene of a bred child is mutated.
    crossover_points : int
        Number of switches between the two parents along the genome, in [0, 95];
        0 copies one parent.
    elitism : bool
        Carry the selected figures into the next generation unchanged.
    guidance : float
        In [0, 1]: how much the learned preference model (`humevo.preference`) steers
        breeding. 0 is the plain GA of the paper, draw for draw; above 0, `Evolution.tell`
        breeds ``oversample`` times the population and shows the figures that best balance
        predicted taste (weight ``guidance``) against diversity (``1 - guidance``).
    oversample : int
        Candidates bred per figure shown when ``guidance`` > 0, >= 1.
    """

    population: int = 12
    deviation: float = 0.5
    layer_weights: tuple[tuple[str, float], ...] | None = None
    mutation_amount: float = 0.1
    mutation_rate: float = 0.1
    crossover_points: int = 2
    elitism: bool = False
    guidance: float = 0.0
    oversample: int = 8

    def __post_init__(self):
        set_ = object.__setattr__  # frozen: normalise once, here
        set_(self, "population", _int(self.population, "population", lo=1))
        set_(self, "deviation", _float(self.deviation, "deviation", hi=1.0))
        set_(self, "layer_weights", _layer_weights(self.layer_weights))
        set_(self, "mutation_amount", _float(self.mutation_amount, "mutation_amount"))
        set_(self, "mutation_rate", _float(self.mutation_rate, "mutation_rate", hi=1.0))
        set_(
            self,
            "crossover_points",
            _int(self.crossover_points, "crossover_points", lo=0, hi=_MAX_POINTS),
        )
        if not isinstance(self.elitism, (bool, np.bool_)):
            raise TypeError(
                f"elitism must be a bool, got {type(self.elitism).__name__} {self.elitism!r}"
            )
        set_(self, "elitism", bool(self.elitism))
        set_(self, "guidance", _float(self.guidance, "guidance", hi=1.0))
        set_(self, "oversample", _int(self.oversample, "oversample", lo=1))

    def replace(self, **changes) -> Settings:
        """Return a copy with ``changes`` applied (validated); unknown names are a TypeError."""
        unknown = sorted(set(changes) - set(_SETTING_NAMES))
        if unknown:
            raise TypeError(
                f"unknown setting {unknown[0]!r}; expected one of {', '.join(_SETTING_NAMES)}"
            )
        return dataclasses.replace(self, **changes)

    def to_dict(self) -> dict:
        """JSON-able mapping of the settings (``layer_weights`` as a dict)."""
        out = {name: getattr(self, name) for name in _SETTING_NAMES}
        out["layer_weights"] = dict(self.layer_weights)
        return out

    @classmethod
    def from_dict(cls, data: Mapping) -> Settings:
        """Inverse of `to_dict`; unknown keys are a TypeError, missing ones take defaults.

        Sessions written before ``guidance`` existed therefore load with guidance 0.
        """
        if not isinstance(data, Mapping):
            raise TypeError(f"settings must be a mapping, got {type(data).__name__}")
        return cls().replace(**dict(data))


_SETTING_NAMES: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Settings))


# --------------------------------------------------------------------------- operators


def initial_population(
    n: int, *, deviation: float = 0.5, layer_weights=None, rng: np.random.Generator
) -> np.ndarray:
    """Draw ``n`` random genomes around the default prototype (paper 3.2, paragraphs 2-3).

    Uniform alleles are mapped from [0, 1] to [-1, 1], scaled by ``deviation`` times the
    weight of the gene's layer, mapped back, and clipped to [0, 1] (a weight above
    ``1 / deviation`` pushes that layer's alleles to the extremes more often).

    Parameters
    ----------
    n : int
        Number of genomes, >= 0.
    deviation : float
        Global deviation in [0, 1]; 0 gives ``n`` copies of the default genome.
    layer_weights : mapping {layer: weight} or None
        Per-layer weights in [0, inf); missing layers weigh 1.0.
    rng : numpy.random.Generator

    Returns
    -------
    genomes : ndarray of shape (n, 96), float64 in [0, 1]
    """
    n = _int(n, "n", lo=0)
    deviation = _float(deviation, "deviation", hi=1.0)
    weights = _gene_weights(layer_weights)
    rng = _check_rng(rng)
    return _initial_population(n, deviation, weights, rng)


def _initial_population(n, deviation, gene_weights, rng) -> np.ndarray:
    centred = 2.0 * rng.random((n, N_GENES)) - 1.0  # alleles in [-1, 1]
    centred *= deviation * gene_weights
    return np.clip(0.5 * (centred + 1.0), 0.0, 1.0)


def _origins(n: int, points: int, rng: np.random.Generator) -> np.ndarray:
    """Parent of origin for ``n`` children, shape (n, 96) bool: True takes the second parent.

    Each row starts on a random parent and switches at exactly ``points`` distinct cuts
    drawn uniformly from the 95 places between loci.
    """
    start = rng.random(n) < 0.5
    if points == 0:
        return np.repeat(start[:, None], N_GENES, axis=1)
    # Floyd's sampling of `points` distinct cuts, one vectorised step per cut: exact
    # count, uniform over subsets, and no per-child Python loop.
    cuts = np.zeros((n, _MAX_POINTS), dtype=bool)
    rows = np.arange(n)
    for j in range(_MAX_POINTS - points, _MAX_POINTS):
        t = rng.integers(0, j + 1, n)
        t = np.where(cuts[rows, t], j, t)
        cuts[rows, t] = True
    origin = np.empty((n, N_GENES), dtype=bool)
    origin[:, 0] = start
    origin[:, 1:] = start[:, None] ^ np.logical_xor.accumulate(cuts, axis=1)
    return origin


def crossover(a, b, *, points: int, rng: np.random.Generator, return_origin: bool = False):
    """K-point crossover of two parents (paper 3.2, "Crossover Frequency").

    The child copies genes from one parent (chosen at random), switches to the same locus
    of the other parent, and so on, switching exactly ``points`` times.

    Parameters
    ----------
    a, b : ndarray of shape (96,) or (N, 96)
        Parents; with shape (N, 96), row ``i`` of ``a`` mates with row ``i`` of ``b``.
    points : int
        Number of switches, in [0, 95]; 0 copies one parent whole.
    rng : numpy.random.Generator
    return_origin : bool
        Also return which parent each gene came from.

    Returns
    -------
    child : ndarray, same shape as ``a``
    origin : ndarray of bool, same shape as ``a``
        Only with ``return_origin``: True where the gene came from ``b``.
    """
    a_arr, single = as_genomes(a, name="a")
    b_arr, single_b = as_genomes(b, name="b")
    if a_arr.shape != b_arr.shape or single != single_b:
        raise ValueError(
            f"a and b must have the same shape, got {np.shape(a)} and {np.shape(b)}"
        )
    points = _int(points, "points", lo=0, hi=_MAX_POINTS)
    rng = _check_rng(rng)
    origin = _origins(a_arr.shape[0], points, rng)
    child = np.where(origin, b_arr, a_arr)
    if single:
        child, origin = child[0], origin[0]
    return (child, origin) if return_origin else child


def mutate(genomes, *, sigma: float, rate: float, rng: np.random.Generator):
    """Gaussian mutation of a random subset of genes (paper 3.2, mutation amount and frequency).

    Parameters
    ----------
    genomes : ndarray of shape (96,) or (N, 96)
    sigma : float
        Standard deviation of the added noise (the mutation amount), >= 0.
    rate : float
        Per-gene probability of mutation (the mutation frequency), in [0, 1].
    rng : numpy.random.Generator

    Returns
    -------
    mutated_genomes : ndarray, same shape as ``genomes``, clipped to [0, 1]
    mutated : ndarray of bool, same shape as ``genomes``
        True where the allele changed (a gene drawn for mutation that clipping leaves at
        its bound, or that ``sigma`` 0 leaves alone, is not marked).
    """
    arr, single = as_genomes(genomes, name="genomes")
    sigma = _float(sigma, "sigma")
    rate = _float(rate, "rate", hi=1.0)
    rng = _check_rng(rng)
    out, changed = _mutate(arr, sigma, rate, rng)
    return (out[0], changed[0]) if single else (out, changed)


def _mutate(arr, sigma, rate, rng):
    drawn = np.flatnonzero(rng.random(arr.shape) < rate)
    out = arr.copy()
    flat = out.reshape(-1)
    # Noise only for the drawn genes: at rate 0.1 that is a tenth of the normals.
    flat[drawn] = np.clip(flat[drawn] + rng.normal(0.0, sigma, drawn.size), 0.0, 1.0)
    return out, out != arr


def breed(population, selected, *, settings: Settings, rng: np.random.Generator, rejected=()):
    """Breed the next generation from the figures a person selected (paper 3.2).

    The mating pool is the selection (rejected figures never enter it). Each child comes
    from a random pair of distinct pool members by ``settings.crossover_points``-point
    crossover, then Gaussian mutation; a pool of one breeds by mutation alone. With
    ``settings.elitism`` the selected figures come first, unchanged (the first
    ``settings.population`` of them if there are more). The result always has
    ``settings.population`` figures.

    Parameters
    ----------
    population : ndarray of shape (M, 96)
        The current generation.
    selected : sequence of int
        Indices into ``population`` of the figures chosen as parents; at least one, no
        repeats.
    settings : Settings
    rng : numpy.random.Generator
    rejected : sequence of int
        Indices of figures marked as rejected; none may also be selected.

    Returns
    -------
    children : ndarray of shape (N, 96)
        ``N = settings.population``.
    parents : list of tuple of int
        For each child, the indices into ``population`` of the parents that gave it genes,
        the parent of its first gene first: two for a crossover child, one for an elite, a
        child of a pool of one, or a zero-point crossover.
    mutated : ndarray of bool, shape (N, 96)
        True for genes changed by mutation.
    """
    pop = _population(population)
    if not isinstance(settings, Settings):
        raise TypeError(f"settings must be a Settings, got {type(settings).__name__}")
    rng = _check_rng(rng)
    sel, rej = _selection(selected, rejected, pop.shape[0])
    return _breed(pop, sel, settings, rng)


def _selection(selected, rejected, size: int) -> tuple[tuple[int, ...], tuple[int, ...]]:
    sel = _indices(selected, "selected", size)
    rej = _indices(rejected, "rejected", size)
    if not sel:
        raise ValueError(
            "selected must name at least one figure to breed from; got an empty selection "
            "(use new_population() for a fresh random start)"
        )
    both = sorted(set(sel) & set(rej))
    if both:
        raise ValueError(f"figure {both[0]} is both selected and rejected")
    return sel, rej


def _breed(pop, sel, settings: Settings, rng):
    n = settings.population
    pool = np.asarray(sel, dtype=np.intp)
    n_elite = min(len(pool), n) if settings.elitism else 0
    n_child = n - n_elite
    m = len(pool)
    # Pairs of distinct pool members, drawn for all children at once.
    first = rng.integers(0, m, n_child)
    if m > 1:
        second = (first + rng.integers(1, m, n_child)) % m
    else:
        second = first
    a_idx, b_idx = pool[first], pool[second]
    origin = _origins(n_child, settings.crossover_points, rng)
    children = np.where(origin, pop[b_idx], pop[a_idx])
    children, mutated = _mutate(
        children, settings.mutation_amount, settings.mutation_rate, rng
    )
    lead = np.where(origin[:, 0], b_idx, a_idx).tolist()
    if m == 1 or settings.crossover_points == 0:
        child_parents = [(i,) for i in lead]
    else:
        other = np.where(origin[:, 0], a_idx, b_idx).tolist()
        child_parents = list(zip(lead, other, strict=True))
    elite = pool[:n_elite]
    genomes = np.concatenate([pop[elite], children])
    mutated = np.concatenate([np.zeros((n_elite, N_GENES), dtype=bool), mutated])
    parents = [(int(i),) for i in elite] + child_parents
    return genomes, parents, mutated


def _next_generation(pop, sel, rej, settings: Settings, rng, earlier_pairs):
    """Breed as the GA does or, with guidance, oversample and let the preference model pick.

    ``earlier_pairs()`` gives the pairwise differences of the earlier selections (oldest
    first); the model is fitted on them plus this selection. With guidance 0 this is
    `_breed` exactly: no extra random draws, no model, and the pairs are never built.
    """
    if settings.guidance == 0.0:
        return _breed(pop, sel, settings, rng)
    model = _preference._fit(
        [*earlier_pairs(), _pairs_of(pop, sel, rej)], _preference.REGULARIZATION,
        _preference.DECAY,
    )
    n = settings.population
    many = dataclasses.replace(settings, population=n * settings.oversample)
    candidates, parents, mutated = _breed(pop, sel, many, rng)
    keep = min(len(sel), n) if settings.elitism else 0
    chosen = _preference._propose(candidates, model.weights, n, settings.guidance, rng, keep)
    return candidates[chosen], [parents[i] for i in chosen], mutated[chosen]


def _pairs_of(pop, sel, rej) -> np.ndarray:
    return _preference._pairs(
        pop, np.asarray(sel, dtype=np.intp), np.asarray(rej, dtype=np.intp)
    )


# --------------------------------------------------------------------------- random state

# Bit generators whose state numpy can restore by name; PCG64 is default_rng's.
_BIT_GENERATORS = ("PCG64", "PCG64DXSM", "Philox", "SFC64", "MT19937")


def _state_to_json(state):
    if isinstance(state, dict):
        return {key: _state_to_json(value) for key, value in state.items()}
    if isinstance(state, np.ndarray):  # MT19937 keeps its key as a uint32 array
        return state.tolist()
    if isinstance(state, np.integer):
        return int(state)
    return state


def _generator_from_state(state) -> np.random.Generator:
    name = state.get("bit_generator") if isinstance(state, dict) else None
    if name not in _BIT_GENERATORS:
        raise ValueError(f"unknown random generator state {name!r}; expected one of "
                         f"{_BIT_GENERATORS}")
    bit_generator = getattr(np.random, name)()
    state = dict(state)
    if name == "MT19937":
        inner = dict(state["state"])
        inner["key"] = np.asarray(inner["key"], dtype=np.uint32)
        state["state"] = inner
    bit_generator.state = state
    return np.random.Generator(bit_generator)


# --------------------------------------------------------------------------- the run


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, copy=True)
    arr.flags.writeable = False
    return arr


@dataclass(frozen=True, slots=True, eq=False)
class Record:
    """One entry of an `Evolution` history: a population and how it was made.

    Attributes
    ----------
    genomes : ndarray of shape (N, 96), read-only
        The population.
    kind : str
        ``"initial"`` (first population), ``"bred"`` (from a selection), ``"edit"`` (one
        figure changed by hand) or ``"new"`` (fresh random population mid-run).
    settings : Settings
        Settings in force when the record was made.
    parent_generation : int or None
        Index in the history of the generation this one was made from (None for the
        initial one; for ``"new"``, the generation the person was on).
    selected, rejected : tuple of int
        For ``"bred"``: the selection and rejection, as indices into the parent
        generation, that produced this one; empty otherwise.
    parents : tuple of tuple of int
        For each figure, indices into the parent generation of the figures it came from:
        one or two for ``"bred"``, itself for ``"edit"``, empty for ``"initial"``/``"new"``.
    mutated : ndarray of bool, shape (N, 96), read-only
        Genes changed by mutation (``"bred"``) or by hand (``"edit"``).
    rng_state : dict
        ``bit_generator.state`` just before the record was drawn; `Evolution.replay` uses
        it to recompute the record.
    """

    genomes: np.ndarray
    kind: str
    settings: Settings
    parent_generation: int | None = None
    selected: tuple[int, ...] = ()
    rejected: tuple[int, ...] = ()
    parents: tuple[tuple[int, ...], ...] = ()
    mutated: np.ndarray | None = None
    rng_state: dict = field(default_factory=dict)

    def to_dict(self) -> dict:
        """JSON-able mapping; ``mutated`` is stored as gene indices per figure."""
        return {
            "kind": self.kind,
            "parent_generation": self.parent_generation,
            "settings": self.settings.to_dict(),
            "selected": list(self.selected),
            "rejected": list(self.rejected),
            "parents": [list(p) for p in self.parents],
            "mutated": [np.flatnonzero(row).tolist() for row in self.mutated],
            "genomes": self.genomes.tolist(),
            "rng_state": self.rng_state,
        }


def _record(genomes, kind, settings, *, parent_generation=None, selected=(), rejected=(),
            parents=None, mutated=None, rng_state) -> Record:
    genomes = _readonly(genomes)
    if parents is None:
        parents = ((),) * genomes.shape[0]
    if mutated is None:
        mutated = np.zeros(genomes.shape, dtype=bool)
    return Record(
        genomes=genomes,
        kind=kind,
        settings=settings,
        parent_generation=parent_generation,
        selected=tuple(int(i) for i in selected),
        rejected=tuple(int(i) for i in rejected),
        parents=tuple(tuple(int(i) for i in p) for p in parents),
        mutated=_readonly(mutated),
        rng_state=_state_to_json(rng_state),
    )


def _record_from_dict(data, index: int) -> Record:
    where = f"history[{index}]"
    if not isinstance(data, Mapping):
        raise ValueError(f"{where} must be an object")
    kind = data["kind"]
    if kind not in KINDS:
        raise ValueError(f"{where}.kind must be one of {KINDS}, got {kind!r}")
    parent = data["parent_generation"]
    if kind == "initial":
        if parent is not None:
            raise ValueError(f"{where}: an initial record has no parent_generation")
    elif isinstance(parent, bool) or not isinstance(parent, int) or not 0 <= parent < index:
        raise ValueError(
            f"{where}.parent_generation must be an earlier generation in [0, {index - 1}], "
            f"got {parent!r}"
        )
    genomes = _population(data["genomes"], name=f"{where}.genomes")
    n = genomes.shape[0]
    parents = data["parents"]
    mutated_lists = data["mutated"]
    if len(parents) != n or len(mutated_lists) != n:
        raise ValueError(f"{where}: parents and mutated must have one entry per figure ({n})")
    mutated = np.zeros(genomes.shape, dtype=bool)
    for row, genes in enumerate(mutated_lists):
        mutated[row, _indices(genes, f"{where}.mutated[{row}]", N_GENES)] = True
    settings = Settings.from_dict(data["settings"])
    return _record(
        genomes, kind, settings,
        parent_generation=parent,
        selected=_index_list(data["selected"], f"{where}.selected"),
        rejected=_index_list(data["rejected"], f"{where}.rejected"),
        parents=[_index_list(p, f"{where}.parents") for p in parents],
        mutated=mutated,
        rng_state=data["rng_state"],
    )


def _index_list(values, name: str) -> tuple[int, ...]:
    if not isinstance(values, list) or any(
        isinstance(v, bool) or not isinstance(v, int) or v < 0 for v in values
    ):
        raise ValueError(f"{name} must be a list of non-negative integers, got {values!r}")
    return tuple(values)


class Evolution:
    """An interactive evolution run: ask for the population, tell it what you like.

    Parameters
    ----------
    settings : Settings or None
        Initial settings (default ``Settings()``).
    seed : int, numpy.random.Generator or None
        Seed or generator (SPEC 7); the same seed and the same calls give the same run.
    path : str, os.PathLike or None
        Session file. With ``autosave`` the run is saved there now and after every
        `tell`, `edit`, `back`, `new_population` and `update_settings`.
    autosave : bool
        Save to ``path`` after every change.
    overwrite : bool
        Allow a new run to replace an existing file at ``path``; without it that is a
        ``FileExistsError`` (use `Evolution.load` to continue a saved run).

    Examples
    --------
    >>> run = Evolution(settings=Settings(population=8), seed=1)
    >>> population = run.ask()            # (8, 96)
    >>> population = run.tell([0, 3])     # breed from figures 0 and 3
    >>> run.generation
    1
    """

    def __init__(self, settings: Settings | None = None, seed=None, path=None,
                 autosave: bool = True, *, overwrite: bool = False):
        if settings is None:
            settings = Settings()
        if not isinstance(settings, Settings):
            raise TypeError(f"settings must be a Settings, got {type(settings).__name__}")
        self._settings = settings
        self._rng = np.random.default_rng(seed)
        self.path = None if path is None else os.fspath(path)
        self.autosave = bool(autosave)
        state = self._rng.bit_generator.state
        genomes = _initial_population(
            settings.population, settings.deviation,
            _gene_weights(settings.layer_weights), self._rng,
        )
        self._history: list[Record] = [_record(genomes, "initial", settings, rng_state=state)]
        self._current = 0
        self._pair_cache: dict[int, np.ndarray] = {}
        self._preference_cache = None  # (history length, Preference)
        if self.path is not None and self.autosave:
            if os.path.exists(self.path) and not overwrite:
                raise FileExistsError(
                    f"session file {self.path} already exists; use Evolution.load() to "
                    "continue it or pass overwrite=True to replace it"
                )
            self.save()

    # ------------------------------------------------------------------ reading

    def ask(self) -> np.ndarray:
        """The current population, shape (N, 96), float64 (a writable copy)."""
        return self._history[self._current].genomes.copy()

    @property
    def generation(self) -> int:
        """Index in `history` of the current generation."""
        return self._current

    @property
    def current(self) -> Record:
        """The current history record."""
        return self._history[self._current]

    @property
    def history(self) -> list[Record]:
        """Every record so far, in the order made (a new list; records are immutable)."""
        return list(self._history)

    @property
    def settings(self) -> Settings:
        """Settings the next `tell` or `new_population` will use."""
        return self._settings

    @property
    def parents(self) -> tuple[tuple[int, ...], ...]:
        """For each current figure, indices of its parents in the parent generation."""
        return self._history[self._current].parents

    def children_of(self, generation: int) -> list[int]:
        """Indices of the records made from ``generation`` (its branches)."""
        generation = self._generation_index(generation)
        return [i for i, r in enumerate(self._history) if r.parent_generation == generation]

    # ------------------------------------------------------------------ changing

    def update_settings(self, **changes) -> Settings:
        """Change settings for the following generations; returns the new settings."""
        self._settings = self._settings.replace(**changes)
        self._autosave()
        return self._settings

    def tell(self, selected, rejected=(), **overrides) -> np.ndarray:
        """Breed the next generation from the selected figures and make it current.

        Parameters
        ----------
        selected : sequence of int
            Indices into the current population; at least one.
        rejected : sequence of int
            Indices of figures never to mate; disjoint from ``selected``.
        **overrides
            `Settings` fields to change for this and later generations.

        Returns
        -------
        population : ndarray of shape (N, 96)
            The new current population (a copy).
        """
        settings = self._settings.replace(**overrides) if overrides else self._settings
        pop = self._history[self._current].genomes
        sel, rej = _selection(selected, rejected, pop.shape[0])
        state = self._rng.bit_generator.state
        genomes, parents, mutated = _next_generation(
            pop, sel, rej, settings, self._rng,
            functools.partial(self._earlier_pairs, len(self._history)),
        )
        self._settings = settings
        self._append(_record(
            genomes, "bred", settings, parent_generation=self._current, selected=sel,
            rejected=rej, parents=parents, mutated=mutated, rng_state=state,
        ))
        return self.ask()

    def back(self, generation: int | None = None) -> np.ndarray:
        """Make an earlier generation current; the next `tell` branches from it.

        Parameters
        ----------
        generation : int or None
            Index into `history`; default the parent of the current generation.

        Returns
        -------
        population : ndarray of shape (N, 96)
        """
        if generation is None:
            generation = self._history[self._current].parent_generation
            if generation is None:
                raise ValueError("generation 0 is the first generation; there is none before it")
        self._current = self._generation_index(generation)
        self._autosave()
        return self.ask()

    def edit(self, index: int, genome) -> np.ndarray:
        """Replace one figure's genes by hand, recorded as a new ``"edit"`` generation.

        Parameters
        ----------
        index : int
            Figure index in the current population.
        genome : ndarray of shape (96,) or mapping {gene name: allele}
            The new genes; a mapping changes only the named genes of the figure.

        Returns
        -------
        population : ndarray of shape (N, 96)
        """
        pop = self._history[self._current].genomes
        index = _int(index, "index", lo=0, hi=pop.shape[0] - 1)
        if isinstance(genome, Mapping):
            from humevo.genes import GENE_INDEX

            new = pop[index].copy()
            for name, value in genome.items():
                if name not in GENE_INDEX:
                    raise ValueError(f"unknown gene name {name!r}; see humevo.genes.GENE_NAMES")
                new[GENE_INDEX[name]] = _float(value, f"genome[{name!r}]", hi=1.0)
        else:
            new, single = as_genomes(genome, name="genome")
            if not single:
                raise ValueError(f"genome must have shape (96,), got shape {np.shape(genome)}")
            new = new[0]
        genomes = pop.copy()
        genomes[index] = new
        mutated = np.zeros(genomes.shape, dtype=bool)
        mutated[index] = genomes[index] != pop[index]
        self._append(_record(
            genomes, "edit", self._settings, parent_generation=self._current,
            parents=[(i,) for i in range(pop.shape[0])], mutated=mutated,
            rng_state=self._rng.bit_generator.state,
        ))
        return self.ask()

    def new_population(self, **overrides) -> np.ndarray:
        """Draw a fresh random population (recorded as ``"new"``) and make it current.

        Parameters
        ----------
        **overrides
            `Settings` fields to change for this and later generations.
        """
        settings = self._settings.replace(**overrides) if overrides else self._settings
        state = self._rng.bit_generator.state
        genomes = _initial_population(
            settings.population, settings.deviation,
            _gene_weights(settings.layer_weights), self._rng,
        )
        self._settings = settings
        self._append(_record(
            genomes, "new", settings, parent_generation=self._current, rng_state=state
        ))
        return self.ask()

    def replay(self, generation: int) -> np.ndarray:
        """Recompute a generation from its recorded parent, selection, settings and RNG state.

        Returns the genomes, shape (N, 96); for an ``"edit"`` record, the stored ones. A
        check that the history is self-consistent; the run itself is unchanged.
        """
        record = self._history[self._generation_index(generation)]
        rng = _generator_from_state(record.rng_state)
        s = record.settings
        if record.kind in ("initial", "new"):
            return _initial_population(
                s.population, s.deviation, _gene_weights(s.layer_weights), rng
            )
        if record.kind == "bred":
            pop = self._history[record.parent_generation].genomes
            index = self._generation_index(generation)
            return _next_generation(
                pop, record.selected, record.rejected, s, rng,
                functools.partial(self._earlier_pairs, index),
            )[0]
        return record.genomes.copy()

    # ------------------------------------------------------------------ taste

    def preference(self) -> _preference.Preference:
        """The preference model fitted on every selection in the history, oldest first.

        Every ``"bred"`` record counts, on every branch: its selected figures are preferred
        to the unmarked ones and those to the rejected ones (see `humevo.preference.fit`).
        """
        # The history only grows, so the model depends on its length alone; the widget
        # asks for explanations after every change and should not refit each time.
        n = len(self._history)
        if self._preference_cache is None or self._preference_cache[0] != n:
            model = _preference._fit(
                self._earlier_pairs(n), _preference.REGULARIZATION, _preference.DECAY,
            )
            self._preference_cache = (n, model)
        return self._preference_cache[1]

    def explain(self, top: int = 5) -> _preference.Explanation:
        """The genes the person seems to be steering, strongest first.

        Returns a `humevo.preference.Explanation`; ``str()`` of it reads like
        ``"taller, heavier, wider hips"``.
        """
        return _preference.explain(self.preference(), top=top)

    def _earlier_pairs(self, end: int) -> list[np.ndarray]:
        """Pairwise differences of each ``"bred"`` record in ``history[:end]``, cached."""
        cache = self._pair_cache  # records are immutable and only appended
        out = []
        for i, record in enumerate(self._history[:end]):
            if record.kind != "bred":
                continue
            if i not in cache:
                pop = self._history[record.parent_generation].genomes
                cache[i] = _pairs_of(pop, record.selected, record.rejected)
            out.append(cache[i])
        return out

    # ------------------------------------------------------------------ sessions

    def to_dict(self) -> dict:
        """The whole run as a JSON-able session object (format ``humevo-session`` v1)."""
        return {
            "format": _session.FORMAT,
            "version": _session.VERSION,
            "generation": self._current,
            "settings": self._settings.to_dict(),
            "rng_state": _state_to_json(self._rng.bit_generator.state),
            "history": [record.to_dict() for record in self._history],
        }

    @classmethod
    def from_dict(cls, data, *, path=None, autosave: bool = True) -> Evolution:
        """Rebuild a run from `to_dict` output; malformed data is a ``ValueError``.

        Parameters
        ----------
        data : dict
            A session object.
        path : str, os.PathLike or None
            Session file for later autosaves (nothing is written now).
        autosave : bool
        """
        _session.check_header(data)
        try:
            history = data["history"]
            if not isinstance(history, list) or not history:
                raise ValueError("history must be a non-empty list")
            records = [_record_from_dict(r, i) for i, r in enumerate(history)]
            if records[0].kind != "initial":
                raise ValueError("history[0] must be the initial generation")
            for i, record in enumerate(records):
                if record.kind in ("bred", "edit"):
                    size = records[record.parent_generation].genomes.shape[0]
                    for name in ("selected", "rejected"):
                        _indices(getattr(record, name), f"history[{i}].{name}", size)
                    if any(j >= size for p in record.parents for j in p):
                        raise ValueError(
                            f"history[{i}].parents index out of range for population of {size}"
                        )
            current = data["generation"]
            if isinstance(current, bool) or not isinstance(current, int) or not (
                0 <= current < len(records)
            ):
                raise ValueError(
                    f"generation must be in [0, {len(records) - 1}], got {current!r}"
                )
            settings = Settings.from_dict(data["settings"])
            rng = _generator_from_state(data["rng_state"])
        except (KeyError, TypeError, AttributeError, ValueError) as exc:
            message = f"missing key {exc}" if isinstance(exc, KeyError) else str(exc)
            raise ValueError(f"invalid humevo session: {message}") from None
        run = cls.__new__(cls)
        run._settings = settings
        run._rng = rng
        run.path = None if path is None else os.fspath(path)
        run.autosave = bool(autosave)
        run._history = records
        run._current = current
        run._pair_cache = {}
        run._preference_cache = None
        return run

    def save(self, path=None) -> None:
        """Save the run atomically to ``path`` (default: the run's own path)."""
        path = self.path if path is None else path
        if path is None:
            raise ValueError("save() needs a path: pass one, or create the run with path=")
        _session.write_session(path, self.to_dict())

    @classmethod
    def load(cls, path, *, autosave: bool = True) -> Evolution:
        """Load a saved run; later changes autosave back to ``path``.

        Raises ``ValueError`` for a truncated file, one from a newer version, or one that
        is not a session; the file is never changed by loading.
        """
        data = _session.read_session(path)
        try:
            return cls.from_dict(data, path=path, autosave=autosave)
        except ValueError as exc:
            raise ValueError(f"{os.fspath(path)}: {exc}") from None

    # ------------------------------------------------------------------ internals

    def _generation_index(self, generation) -> int:
        return _int(generation, "generation", lo=0, hi=len(self._history) - 1)

    def _append(self, record: Record) -> None:
        self._history.append(record)
        self._current = len(self._history) - 1
        self._autosave()

    def _autosave(self) -> None:
        if self.autosave and self.path is not None:
            self.save()

    def __repr__(self) -> str:
        return (
            f"Evolution(generation={self._current}, history={len(self._history)}, "
            f"population={self._history[self._current].genomes.shape[0]}, "
            f"path={self.path!r})"
        )
