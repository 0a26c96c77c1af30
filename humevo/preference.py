"""A learned model of a person's taste from their selections (paper section 4, future work)."""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from humevo.explanation import Explanation, Steer, explain, phrase
from humevo.genes import DEFAULT_ALLELE, N_GENES, as_genomes
from humevo.looks import in_basis, visual, visual_basis
from humevo.model import Model
from humevo.validation import (
    check_array,
    check_float,
    check_instance,
    check_int,
    check_rng,
    check_selection,
    readonly,
)

__all__ = [
    "Preference",
    "Steer",
    "Explanation",
    "visual_basis",
    "visual",
    "features",
    "pairs",
    "fit",
    "fit_pairs",
    "empty",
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
    `visual_basis`: the principal directions of how the genes move the placed body,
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
    basis : ndarray of shape (96, 96), read-only, or None
        The visual basis the weights are in (`visual_basis` of the body `Model` the run
        uses); None means the default model's.
    """

    weights: np.ndarray
    n_pairs: int = 0
    n_generations: int = 0
    regularization: float = REGULARIZATION
    decay: float = DECAY
    basis: np.ndarray | None = None

    @property
    def visual_basis(self) -> np.ndarray:
        """The (96, 96) visual basis of the weights (see `visual_basis`)."""
        return visual_basis() if self.basis is None else self.basis

    @property
    def linear(self) -> np.ndarray:
        """Utility per unit allele of one gene moved alone from 0.5, shape (96,)."""
        return self.visual_basis @ self.weights[:N_GENES]

    @property
    def quadratic(self) -> np.ndarray:
        """Utility per squared unit allele of one gene moved alone from 0.5, shape (96,).

        With `linear`, moving gene ``j`` alone by ``t`` changes the utility by exactly
        ``linear[j] * t + quadratic[j] * t ** 2``; < 0 means an ideal allele.
        """
        return self.visual_basis ** 2 @ self.weights[N_GENES:]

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
        u = _features(arr, self.visual_basis) @ self.weights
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


def empty(*, model: Model | None = None) -> Preference:
    """The model before any selection: every weight 0, every figure equally liked.

    ``model`` is the body `Model` whose visual basis the weights use (default model).
    """
    return Preference(weights=readonly(np.zeros(_n_features())), basis=visual_basis(model))


def _n_features() -> int:
    return 2 * N_GENES


def features(genomes, *, model: Model | None = None) -> np.ndarray:
    """Feature map of the utility, shape (N, 192): visual coordinates, then their squares.

    The squares make the utility an ideal-point model: it can learn that a person wants
    the body near some shape, not just "more" or "less" of something, so it stops pushing
    once the population gets there.
    """
    arr, _ = as_genomes(genomes, name="genomes")
    return _features(arr, visual_basis(model))


def _features(genomes: np.ndarray, basis: np.ndarray) -> np.ndarray:
    z = in_basis(genomes, basis)
    return np.concatenate([z, z * z], axis=-1)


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


def pairs(population, selected, rejected=(), *, model: Model | None = None) -> np.ndarray:
    """Pairwise preferences implied by one selection, as differences of `features`.

    Parameters
    ----------
    population : ndarray of shape (M, 96)
        The generation the person judged.
    selected, rejected : sequence of int
        Indices into ``population``; disjoint.
    model : Model or None
        The body model whose visual basis the features use (default model).

    Returns
    -------
    differences : ndarray of shape (P, 192)
        ``features(winner) - features(loser)`` for every selected-over-unmarked,
        selected-over-rejected and unmarked-over-rejected pair; ``P`` is 0 when every
        figure was selected. `fit_pairs` fits the model to a list of these.
    """
    pop, _ = as_genomes(population, name="population")
    sel, rej = check_selection(selected, rejected, pop.shape[0], allow_empty=True)
    return _pairs(pop, np.asarray(sel, dtype=np.intp), np.asarray(rej, dtype=np.intp),
                  visual_basis(model))


def _pairs(pop, sel, rej, basis) -> np.ndarray:
    pop = _features(pop, basis)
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
        init: Preference | None = None, model: Model | None = None) -> Preference:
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
    model : Model or None
        The body model whose visual basis the features use (default model).

    Returns
    -------
    preference : Preference
    """
    blocks = []
    for k, choice in enumerate(choices):
        try:
            population, selected, rejected = choice
        except (TypeError, ValueError):
            raise TypeError(
                f"choices[{k}] must be a (population, selected, rejected) triple"
            ) from None
        blocks.append(pairs(population, selected, rejected, model=model))
    return fit_pairs(blocks, regularization=regularization, decay=decay, init=init,
                     model=model)


def fit_pairs(blocks: Sequence[np.ndarray], *, regularization: float = REGULARIZATION,
              decay: float = DECAY, init: Preference | None = None,
              model: Model | None = None) -> Preference:
    """Fit the model to the pairwise differences of a sequence of selections, oldest first.

    The array-level form of `fit`, for a caller that keeps the differences of earlier
    selections (`humevo.evolution.Evolution` does) instead of the populations.

    Parameters
    ----------
    blocks : sequence of ndarray of shape (P_k, 192)
        One block per selection, as `pairs` returns them, oldest first.
    regularization, decay, init :
        As in `fit`.
    model : Model or None
        The body model ``blocks`` were computed with (its basis is stored in the result).

    Returns
    -------
    preference : Preference
    """
    regularization = check_float(regularization, "regularization", lo_open=True)
    decay = check_float(decay, "decay", hi=1.0, lo_open=True)
    if init is not None:
        check_instance(init, "init", Preference, "Preference or None")
    blocks = [check_array(block, f"blocks[{k}]", (None, _n_features()), labels={0: "P"})
              for k, block in enumerate(blocks)]
    w0 = None if init is None else init.weights
    return _fit(blocks, regularization, decay, w0, visual_basis(model))


def _fit(blocks: Sequence[np.ndarray], regularization, decay, w0, basis) -> Preference:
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
        weights=readonly(w, np.float64), n_pairs=int(len(diffs)), n_generations=n_gen,
        regularization=regularization, decay=decay, basis=basis,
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
    check_instance(model, "model", Preference)
    rng = check_rng(rng)
    population = check_int(population, "population", lo=1, hi=cand.shape[0])
    keep = check_int(keep, "keep", lo=0, hi=population)
    guidance = check_float(guidance, "guidance", hi=1.0)
    return _propose(cand, model.weights, model.visual_basis, population, guidance, rng, keep)


def _propose(cand, weights, basis, population, guidance, rng, keep=0) -> np.ndarray:
    c = cand.shape[0]
    u = _features(cand, basis) @ weights
    # Ranks, not raw utilities: one extreme prediction must not squash the rest to 0.
    ranks = np.argsort(np.argsort(u, kind="stable"), kind="stable")
    utility = ranks / (c - 1) if c > 1 and np.ptp(u) > 0 else np.zeros(c)
    # Diversity is measured on what the person sees: distance in visual coordinates.
    cand = in_basis(cand, basis)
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
