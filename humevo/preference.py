"""A learned model of a person's taste from their selections (paper section 4, future work)."""

from __future__ import annotations

import functools
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from humevo.genes import DEFAULT_ALLELE, GENE_NAMES, N_GENES, as_genomes

__all__ = [
    "Preference",
    "Steer",
    "Explanation",
    "pairs",
    "fit",
    "propose",
    "explain",
    "phrase",
]

#: Regularisation strength of `fit` (the prior precision of every gene weight).
REGULARIZATION = 0.05
#: Weight of a generation relative to the next one in `fit` (1 weighs all alike).
DECAY = 0.95

_NEWTON_STEPS = 50
_NEWTON_TOL = 1e-10


# --------------------------------------------------------------------------- the model


@dataclass(frozen=True, slots=True, eq=False)
class Preference:
    """A fitted Bradley-Terry preference model over genomes.

    Every bred generation says "these figures over those": each selected figure is
    preferred to each unmarked one, and each unmarked one to each rejected one (so a
    selected figure beats a rejected one twice over). The utility is an ideal-point
    model in the *visual coordinates* ``z = (x - 0.5) @ B`` of the genes (see
    `_visual_basis`: the principal directions of how the genes move the placed body,
    scaled by how far they move it),

    ``u(x) = sum_k weights[k] * z_k + weights[96 + k] * z_k ** 2``,

    and ``P(a preferred to b) = sigmoid(u(a) - u(b))``. The squares let the model learn
    that a person wants the body near some shape rather than just "more", so it stops
    pushing once the population is there. Visual coordinates rather than raw genes
    because genes act together on what a person sees (height and leg length both move
    the knees), and because the L2 prior then favours what is visible: a direction
    nobody can see gets little weight.

    Attributes
    ----------
    weights : ndarray of shape (192,), read-only
        Fitted weights of the visual features: 96 linear, then 96 quadratic.
    n_pairs : int
        Number of pairwise comparisons the model was fitted on.
    n_generations : int
        Number of generations (selections) those pairs came from.
    regularization, decay : float
        The fit's L2 strength and per-generation discount.
    """

    weights: np.ndarray
    n_pairs: int = 0
    n_generations: int = 0
    regularization: float = REGULARIZATION
    decay: float = DECAY

    @property
    def linear(self) -> np.ndarray:
        """Utility per unit allele of one gene moved alone from 0.5, shape (96,)."""
        return _visual_basis() @ self.weights[:N_GENES]

    @property
    def quadratic(self) -> np.ndarray:
        """Utility per squared unit allele of one gene moved alone from 0.5, shape (96,).

        With `linear`, moving gene ``j`` alone by ``t`` changes the utility by exactly
        ``linear[j] * t + quadratic[j] * t ** 2``; < 0 means an ideal allele.
        """
        return _visual_basis() ** 2 @ self.weights[N_GENES:]

    def preferred(self) -> np.ndarray:
        """Allele of each gene the model likes best, others at 0.5, shape (96,) in [0, 1]."""
        return _preferred(self.linear, self.quadratic)

    def gain(self) -> np.ndarray:
        """Utility gained by moving each gene alone from 0.5 to `preferred`, shape (96,)."""
        x = self.preferred() - DEFAULT_ALLELE
        return self.linear * x + self.quadratic * x * x

    def utility(self, genomes) -> np.ndarray:
        """Predicted utility of genomes (higher is preferred).

        Parameters
        ----------
        genomes : ndarray of shape (96,) or (N, 96)

        Returns
        -------
        utility : float or ndarray of shape (N,)
        """
        arr, single = as_genomes(genomes, name="genomes")
        u = _features(arr) @ self.weights
        return float(u[0]) if single else u

    def probability(self, a, b) -> np.ndarray:
        """Predicted probability that ``a`` is preferred to ``b``, row by row.

        Parameters
        ----------
        a, b : ndarray of shape (96,) or (N, 96)

        Returns
        -------
        p : float or ndarray of shape (N,)
        """
        return _sigmoid(np.asarray(self.utility(a)) - np.asarray(self.utility(b)))

    @property
    def trained(self) -> bool:
        """Whether the model has seen any comparison."""
        return self.n_pairs > 0


def _preferred(a, b) -> np.ndarray:
    """Maximiser over [-0.5, 0.5] of ``a t + b t^2`` per gene, plus 0.5."""
    ends = np.array([-DEFAULT_ALLELE, 1.0 - DEFAULT_ALLELE])
    cands = np.stack([np.full_like(a, ends[0]), np.full_like(a, ends[1])])
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.where(b < 0, -a / (2.0 * b), 0.0)
    cands = np.concatenate([cands, np.clip(vertex, *ends)[None], np.zeros_like(a)[None]])
    value = a * cands + b * cands * cands
    best = cands[np.argmax(value, axis=0), np.arange(a.size)]
    return best + DEFAULT_ALLELE


def empty() -> Preference:
    """The model before any selection: every weight 0, every figure equally liked."""
    return Preference(weights=_readonly(np.zeros(_n_features())))


def _n_features() -> int:
    return 2 * N_GENES


@functools.cache
def _visual_basis() -> np.ndarray:
    """Visual coordinates of the genes, shape (96, 96): ``z = (x - 0.5) @ B``.

    ``J`` holds the move of the joints and metaball sizes of the default body when one
    gene moves by 0.1 (one column per gene), so ``|J t|`` is how much a change ``t`` of
    the genes shows. With ``J^T J / F = V diag(s) V^T``, ``B = V diag(sqrt(s))``
    normalised so a gene moves the body by 1 on average (root mean square): then
    ``|z|`` measures a visible change, and genes that act together on the body (height
    and limb lengths) share coordinates. A floor of 0.1 keeps directions invisible at the
    default body, which may show elsewhere, in the model.
    """
    from humevo.body import place

    base = np.full((N_GENES + 1, N_GENES), DEFAULT_ALLELE)
    base[np.arange(1, N_GENES + 1), np.arange(N_GENES)] += 0.1
    bodies = place(base)
    n = base.shape[0]
    look = np.concatenate(
        [bodies.joints.reshape(n, -1), bodies.half_extent.reshape(n, -1)], axis=1
    )
    jac = (look[1:] - look[0]).T  # (F, 96), metres per 0.1 of allele
    metric = jac.T @ jac / jac.shape[0]
    s, v = np.linalg.eigh(metric)
    scale = np.sqrt(np.maximum(s, 0.0) / np.mean(np.diag(metric)))
    basis = v * np.maximum(scale, 0.1)
    basis.flags.writeable = False
    return basis


def _visual(genomes: np.ndarray) -> np.ndarray:
    """Visual coordinates of genomes, shape (N, 96) (see `_visual_basis`)."""
    return (genomes - DEFAULT_ALLELE) @ _visual_basis()


def _features(genomes: np.ndarray) -> np.ndarray:
    """Feature map, shape (N, 192): visual coordinates, then their squares.

    The squares make the utility an ideal-point model: it can learn that a person wants
    the body near some shape, not just "more" or "less" of something, so it stops pushing
    once the population gets there.
    """
    z = _visual(genomes)
    return np.concatenate([z, z * z], axis=-1)


def _readonly(arr: np.ndarray) -> np.ndarray:
    arr = np.array(arr, dtype=np.float64, copy=True)
    arr.flags.writeable = False
    return arr


def _sigmoid(z):
    # Split by sign so neither branch overflows in exp.
    z = np.asarray(z, dtype=np.float64)
    out = np.empty_like(z)
    pos = z >= 0
    out[pos] = 1.0 / (1.0 + np.exp(-z[pos]))
    ez = np.exp(z[~pos])
    out[~pos] = ez / (1.0 + ez)
    return out[()] if out.ndim == 0 else out


# --------------------------------------------------------------------------- data


def pairs(population, selected, rejected=()) -> np.ndarray:
    """Pairwise preferences implied by one selection, as genome differences.

    Parameters
    ----------
    population : ndarray of shape (M, 96)
        The generation the person judged.
    selected, rejected : sequence of int
        Indices into ``population``; disjoint.

    Returns
    -------
    differences : ndarray of shape (P, 96)
        ``winner - loser`` for every selected-over-unmarked, selected-over-rejected and
        unmarked-over-rejected pair; ``P`` is 0 when every figure was selected.
    """
    pop, _ = as_genomes(population, name="population")
    sel, rej = _check_choice(selected, rejected, pop.shape[0])
    return _pairs(pop, sel, rej)


def _check_choice(selected, rejected, size):
    out = []
    for name, values in (("selected", selected), ("rejected", rejected)):
        arr = np.asarray(list(values) if not isinstance(values, np.ndarray) else values)
        if arr.size and (arr.dtype.kind not in "iu" or arr.ndim != 1):
            raise TypeError(f"{name} must be a sequence of integer figure indices, got {values!r}")
        arr = arr.astype(np.intp).reshape(-1)
        if arr.size and (arr.min() < 0 or arr.max() >= size):
            raise ValueError(f"{name} indices must lie in [0, {size - 1}], got {arr.tolist()}")
        if np.unique(arr).size != arr.size:
            raise ValueError(f"{name} repeats a figure index: {arr.tolist()}")
        out.append(arr)
    if np.intersect1d(out[0], out[1]).size:
        raise ValueError("a figure cannot be both selected and rejected")
    return out[0], out[1]


def _pairs(pop, sel, rej) -> np.ndarray:
    pop = _features(pop)
    f = pop.shape[1]
    unmarked = np.setdiff1d(np.arange(pop.shape[0]), np.concatenate([sel, rej]))
    blocks = []
    for win, lose in ((sel, unmarked), (sel, rej), (unmarked, rej)):
        if win.size and lose.size:
            blocks.append((pop[win][:, None, :] - pop[lose][None, :, :]).reshape(-1, f))
    if not blocks:
        return np.zeros((0, f))
    return np.concatenate(blocks)


# --------------------------------------------------------------------------- fitting


def fit(choices: Iterable, *, regularization: float = REGULARIZATION, decay: float = DECAY,
        init: Preference | None = None) -> Preference:
    """Fit the preference model to a sequence of selections, oldest first.

    Minimises ``sum_p c_p log(1 + exp(-w . d_p)) + regularization / 2 |w|^2`` over the
    pairwise differences ``d_p`` of every selection (see `pairs`), where a pair from the
    ``k``-th newest selection weighs ``decay ** k``. A convex problem: Newton steps from
    ``init`` (default all zero) converge in a handful of iterations, so the result does not
    depend on the starting point beyond round-off.

    Parameters
    ----------
    choices : iterable of (population, selected, rejected)
        ``population`` of shape (M, 96) and index sequences into it, oldest first.
    regularization : float
        L2 strength, > 0.
    decay : float
        Per-generation discount in (0, 1].
    init : Preference or None
        Warm start.

    Returns
    -------
    model : Preference
    """
    regularization = float(regularization)
    decay = float(decay)
    if not np.isfinite(regularization) or regularization <= 0:
        raise ValueError(f"regularization must be a finite number > 0, got {regularization!r}")
    if not np.isfinite(decay) or not 0 < decay <= 1:
        raise ValueError(f"decay must be in (0, 1], got {decay!r}")
    if init is not None and not isinstance(init, Preference):
        raise TypeError(f"init must be a Preference or None, got {type(init).__name__}")
    blocks = []
    for k, choice in enumerate(choices):
        try:
            population, selected, rejected = choice
        except (TypeError, ValueError):
            raise TypeError(
                f"choices[{k}] must be a (population, selected, rejected) triple"
            ) from None
        blocks.append(pairs(population, selected, rejected))
    w0 = None if init is None else init.weights
    return _fit(blocks, regularization, decay, w0)


def _fit(blocks: Sequence[np.ndarray], regularization, decay, w0=None) -> Preference:
    n_gen = len(blocks)
    if blocks:
        diffs = np.concatenate(blocks)
        ages = np.repeat(np.arange(n_gen - 1, -1, -1), [len(b) for b in blocks])
        c = decay ** ages
    else:
        diffs, c = np.zeros((0, _n_features())), np.zeros(0)
    f = diffs.shape[1]
    w = np.zeros(f) if w0 is None else np.array(w0, dtype=np.float64)
    if len(diffs):
        eye = regularization * np.eye(f)

        def loss(w):
            return float(c @ np.logaddexp(0.0, -(diffs @ w)) + 0.5 * regularization * w @ w)

        current = loss(w)
        for _ in range(_NEWTON_STEPS):
            p = _sigmoid(diffs @ w)  # P(winner beats loser)
            grad = diffs.T @ (c * (p - 1.0)) + regularization * w
            hess = (diffs.T * (c * p * (1.0 - p))) @ diffs + eye
            step = np.linalg.solve(hess, grad)
            # Backtracking keeps near-separable data (a very consistent person) convergent.
            t = 1.0
            while t > 1e-4:
                trial = loss(w - t * step)
                if trial <= current:
                    break
                t *= 0.5
            w = w - t * step
            current = trial
            if t * t * float(step @ step) < _NEWTON_TOL:
                break
    else:
        w[:] = 0.0
    return Preference(
        weights=_readonly(w), n_pairs=int(len(diffs)), n_generations=n_gen,
        regularization=regularization, decay=decay,
    )


# --------------------------------------------------------------------------- proposing


def propose(candidates, model: Preference, *, population: int, guidance: float,
            rng: np.random.Generator, keep: int = 0) -> np.ndarray:
    """Choose ``population`` of the candidates, balancing predicted taste and diversity.

    Greedy: each pick maximises ``guidance * utility + (1 - guidance) * novelty``, where
    ``utility`` is the model's prediction rescaled to [0, 1] over the candidates and
    ``novelty`` is the distance in visual coordinates (see `Preference`) to the nearest
    figure already picked, rescaled to [0, 1] (farthest-point sampling). Guidance 1
    takes the best predicted figures; guidance 0 spreads the picks as widely as
    possible. Ties break at random.

    Parameters
    ----------
    candidates : ndarray of shape (C, 96)
        Bred candidates, ``C >= population``.
    model : Preference
    population : int
        Number of figures to choose, in [1, C].
    guidance : float
        Balance in [0, 1].
    rng : numpy.random.Generator
        Breaks ties.
    keep : int
        The first ``keep`` candidates are chosen first, unconditionally (elites), in
        [0, population].

    Returns
    -------
    chosen : ndarray of int, shape (population,)
        Indices into ``candidates``, in the order picked; the first ``keep`` are
        ``0 .. keep - 1``.
    """
    cand, _ = as_genomes(candidates, name="candidates")
    if not isinstance(model, Preference):
        raise TypeError(f"model must be a Preference, got {type(model).__name__}")
    if not isinstance(rng, np.random.Generator):
        raise TypeError(f"rng must be a numpy.random.Generator, got {type(rng).__name__}")
    c = cand.shape[0]
    for name, value, lo, hi in (("population", population, 1, c), ("keep", keep, 0, population)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
            raise TypeError(f"{name} must be an integer, got {type(value).__name__}")
        if not lo <= value <= hi:
            raise ValueError(f"{name} must be in [{lo}, {hi}] for {c} candidates, got {value}")
    if isinstance(guidance, bool) or not isinstance(guidance, (int, float, np.number)) or not (
        0.0 <= float(guidance) <= 1.0
    ):
        raise ValueError(f"guidance must be a number in [0, 1], got {guidance!r}")
    return _propose(cand, model.weights, int(population), float(guidance), rng, int(keep))


def _propose(cand, weights, population, guidance, rng, keep=0) -> np.ndarray:
    c = cand.shape[0]
    u = _features(cand) @ weights
    # Ranks, not raw utilities: one extreme prediction must not squash the rest to 0.
    ranks = np.argsort(np.argsort(u, kind="stable"), kind="stable")
    utility = ranks / (c - 1) if c > 1 and np.ptp(u) > 0 else np.zeros(c)
    # Diversity is measured on what the person sees: distance in visual coordinates.
    cand = _visual(cand)
    # Random order breaks ties fairly; argmax then takes the first of equal scores.
    order = rng.permutation(c)
    cand, utility = cand[order], utility[order]
    taken = np.zeros(c, dtype=bool)
    nearest = np.full(c, np.inf)
    chosen = []

    def take(i):
        chosen.append(i)
        taken[i] = True
        np.minimum(nearest, np.linalg.norm(cand - cand[i], axis=1), out=nearest)

    for j in range(keep):
        take(int(np.flatnonzero(order == j)[0]))
    while len(chosen) < population:
        if chosen:
            free = nearest[~taken]
            top = free.max()
            novelty = nearest / top if top > 0 else np.zeros(c)
        else:
            novelty = np.ones(c)
        score = guidance * utility + (1.0 - guidance) * novelty
        score[taken] = -np.inf
        take(int(np.argmax(score)))
    return order[np.asarray(chosen, dtype=np.intp)]


# --------------------------------------------------------------------------- explaining


@dataclass(frozen=True, slots=True)
class Steer:
    """One gene the model thinks the person is steering.

    Attributes
    ----------
    gene : str
        Gene name (`humevo.genes.GENE_NAMES`).
    index : int
        Its position in the genome.
    direction : int
        +1 when the person favours alleles above the default 0.5, -1 below.
    preferred : float
        The allele the model likes best, in [0, 1].
    gain : float
        Utility gained by moving this gene alone from 0.5 to ``preferred`` (in logits:
        a gain of 1 makes such a figure preferred about 73% of the time).
    share : float
        ``gain`` as a fraction of the total over all genes.
    phrase : str
        Plain words, e.g. ``"taller"`` or ``"wider hips"``.
    """

    gene: str
    index: int
    direction: int
    preferred: float
    gain: float
    share: float
    phrase: str


@dataclass(frozen=True, slots=True)
class Explanation:
    """What the model has learned, strongest first; ``str()`` gives `text`.

    Attributes
    ----------
    steers : tuple of Steer
    text : str
        E.g. ``"taller, heavier, wider hips"``, or a note that nothing is learned yet.
    """

    steers: tuple[Steer, ...]
    text: str

    def __str__(self) -> str:
        return self.text


_HIGH = {
    "weight": ("heavier", "lighter"),
    "height": ("taller", "shorter"),
    "muscle": ("more muscular", "less muscular"),
    "age": ("older", "younger"),
    "gender": ("more masculine", "more feminine"),
}
_DIM = {
    "length": ("longer", "shorter"),
    "width": ("wider", "narrower"),
    "depth": ("deeper", "shallower"),
    "thickness": ("thicker", "thinner"),
    "size": ("bigger", "smaller"),
}
_NOUN = {
    "pelvis": "hips", "lower_trunk": "waist", "upper_trunk": "chest", "neck": "neck",
    "head": "head", "shoulder": "shoulders", "upper_arm": "upper arms",
    "forearm": "forearms", "hand": "hands", "thigh": "thighs", "calf": "calves",
    "foot": "feet", "legs": "legs", "arms": "arms", "trunk": "torso",
}
_PART_NOUN = {"upper_trunk": "upper torso", "lower_trunk": "lower torso"}
_OTHER = {
    "posture.pelvic_tilt": ("more pelvic tilt", "less pelvic tilt"),
    "posture.back_arch": ("more arched back", "straighter back"),
    "chest.size": ("bigger bust", "smaller bust"),
    "chest.depth": ("deeper bust", "flatter bust"),
    "chest.orientation": ("bust turned up", "bust turned down"),
    "chest.curvature": ("rounder bust", "flatter bust curve"),
}


def phrase(gene: str, direction: int) -> str:
    """Plain words for moving ``gene`` up (``direction`` +1) or down (-1).

    Examples
    --------
    >>> phrase("height", 1), phrase("segment.pelvis.width", 1), phrase("part.legs.length", -1)
    ('taller', 'wider hips', 'shorter legs')
    """
    if gene not in GENE_NAMES:
        raise ValueError(f"unknown gene name {gene!r}; see humevo.genes.GENE_NAMES")
    if direction not in (1, -1):
        raise ValueError(f"direction must be +1 or -1, got {direction!r}")
    pick = 0 if direction > 0 else 1
    if gene in _HIGH:
        return _HIGH[gene][pick]
    if gene in _OTHER:
        return _OTHER[gene][pick]
    layer, name, dim = gene.split(".")
    noun = _PART_NOUN.get(name, _NOUN[name]) if layer == "part" else _NOUN[name]
    return f"{_DIM[dim][pick]} {noun}"


def explain(model: Preference, top: int = 5) -> Explanation:
    """The genes the model weighs most, with direction and plain words.

    Parameters
    ----------
    model : Preference
    top : int
        Number of genes to name, >= 1.

    Returns
    -------
    explanation : Explanation
        ``steers`` strongest first; ``text`` joins their phrases, e.g.
        ``"taller, heavier, wider hips"``.
    """
    if not isinstance(model, Preference):
        raise TypeError(f"model must be a Preference, got {type(model).__name__}")
    if isinstance(top, bool) or not isinstance(top, (int, np.integer)) or top < 1:
        raise ValueError(f"top must be an integer >= 1, got {top!r}")
    gain = model.gain()
    preferred = model.preferred()
    total = float(gain.sum())
    if not model.trained or total <= 0.0:
        return Explanation((), "no preference learned yet (select some figures)")
    order = np.argsort(-gain, kind="stable")[: int(top)]
    steers = tuple(
        Steer(
            gene=GENE_NAMES[i], index=int(i), direction=_direction(preferred[i]),
            preferred=float(preferred[i]), gain=float(gain[i]),
            share=float(gain[i] / total), phrase=phrase(GENE_NAMES[i], _direction(preferred[i])),
        )
        for i in order
        if gain[i] > 0
    )
    return Explanation(steers, ", ".join(s.phrase for s in steers))


def _direction(allele: float) -> int:
    return 1 if allele > DEFAULT_ALLELE else -1
