"""Simulated users with hidden target bodies, to measure how fast evolution finds a body.

A simulated user has a target genome in mind and, in each generation, selects the ``k``
figures whose bodies look nearest to it and rejects the ``r`` that look farthest. "Looks"
is measured on the placed body (`humevo.place`: joint positions and metaball sizes, in
metres), not on the genes, so genes that barely change the figure barely matter; noise on
the judged distances models a person who is not sure. `generations_to_target` runs a whole
session (plain GA or guided) until a shown figure comes within a distance of the target.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from humevo.body import place
from humevo.evolution import Evolution, Settings, initial_population
from humevo.genes import as_genomes

__all__ = ["SimulatedUser", "appearance", "distance", "generations_to_target"]


def appearance(genomes) -> np.ndarray:
    """What a figure looks like, as numbers: joint positions and metaball half sizes.

    Parameters
    ----------
    genomes : ndarray of shape (N, 96)

    Returns
    -------
    features : ndarray of shape (N, F)
        Joint positions ``(19 x 3)`` then metaball support half extents ``(B x 3)``,
        metres.
    """
    arr, _ = as_genomes(genomes, name="genomes")
    bodies = place(arr)
    n = arr.shape[0]
    return np.concatenate([bodies.joints.reshape(n, -1), bodies.half_extent.reshape(n, -1)],
                          axis=1)


def distance(genomes, target) -> np.ndarray:
    """Root-mean-square difference in `appearance` from a target genome, metres.

    Parameters
    ----------
    genomes : ndarray of shape (N, 96)
    target : ndarray of shape (96,)

    Returns
    -------
    distance : ndarray of shape (N,)
    """
    a = appearance(genomes)
    t = appearance(np.asarray(target)[None, :])
    return np.sqrt(np.mean((a - t) ** 2, axis=1))


@dataclass(frozen=True, slots=True, eq=False)
class SimulatedUser:
    """A person with a target body in mind who picks the figures that look nearest.

    Attributes
    ----------
    target : ndarray of shape (96,)
        The hidden target genome.
    select : int
        Figures selected per generation (the nearest, as judged).
    reject : int
        Figures rejected per generation (the farthest, as judged).
    noise : float
        Standard deviation of the judging error, as a fraction of the spread (standard
        deviation) of the true distances in the generation shown; 0 judges perfectly.
    """

    target: np.ndarray
    select: int = 3
    reject: int = 2
    noise: float = 0.0

    def choose(self, population, *, rng: np.random.Generator):
        """Judge a generation.

        Parameters
        ----------
        population : ndarray of shape (N, 96)
        rng : numpy.random.Generator
            Draws the judging error.

        Returns
        -------
        selected, rejected : list of int
        distance : ndarray of shape (N,)
            The true distances, metres.
        """
        d = distance(population, self.target)
        judged = d + self.noise * d.std() * rng.standard_normal(d.shape)
        order = np.argsort(judged, kind="stable")
        k = min(self.select, len(d))
        r = min(self.reject, len(d) - k)
        return order[:k].tolist(), (order[len(d) - r:].tolist() if r else []), d


def generations_to_target(user: SimulatedUser, settings: Settings, *, within: float,
                          max_generations: int = 60, seed=None) -> tuple[int, np.ndarray]:
    """Evolve with a simulated user until a shown figure is ``within`` metres of the target.

    Parameters
    ----------
    user : SimulatedUser
    settings : Settings
        The session's settings (population, guidance, ...).
    within : float
        Success distance, metres.
    max_generations : int
        Give up after this many bred generations.
    seed : int, numpy.random.Generator or None
        Seeds the session and the user's judging error (SPEC 7).

    Returns
    -------
    generations : int
        Bred generations until success: 0 if the first population already has such a
        figure, ``max_generations + 1`` if none came within reach.
    best : ndarray of shape (G,)
        Nearest distance shown in each generation, metres.
    """
    rng = np.random.default_rng(seed)
    run = Evolution(settings=settings, seed=rng.spawn(1)[0])
    best = []
    for generation in range(max_generations + 1):
        selected, rejected, d = user.choose(run.ask(), rng=rng)
        best.append(float(d.min()))
        if best[-1] <= within:
            return generation, np.array(best)
        if generation < max_generations:
            run.tell(selected, rejected)
    return max_generations + 1, np.array(best)


def random_target(*, deviation: float = 0.8, rng: np.random.Generator) -> np.ndarray:
    """A target genome drawn like an initial figure with ``deviation``, shape (96,)."""
    return initial_population(1, deviation=deviation, rng=rng)[0]
