"""The blend graph: which groups of metaballs blend smoothly (paper 2.1, extended).

Each metaball may name a ``"group"`` (default: its segment's name).
Balls of a left/right segment, and mirrored balls, get a sided group: ``"l_"`` or
``"r_"`` before the name. The prototype's top-level ``"blend"`` lists pairs
``[group_a, group_b]`` that blend smoothly; a bare name stands for both sides
(``["upper_arm", "forearm"]`` pairs l_upper_arm with l_forearm and r_upper_arm with
r_forearm; ``["pelvis", "thigh"]`` pairs the centre pelvis with each thigh). Balls of
one group always blend. Groups that are not paired stay apart: each group's field
is first lessened by the fields of the groups it is not paired with (clipped at 0),
so where two of them come close each recedes from the other and a gap stays open
(no webbing, and no loop through a touching arm and hip: the body stays genus 0).
The field is then the maximum, over the maximal cliques of the graph, of the summed
field of each clique's groups: paired groups blend smoothly, a chain a - b - c joins
a and c through b only, and the surface stays closed. Without a ``"blend"`` key every
ball blends with every other (one clique).
"""

from __future__ import annotations

import numpy as np


def _check(cond: bool, message: str) -> None:
    if not cond:
        raise ValueError(message)


def blend_graph(groups: list[str], blend) -> tuple[tuple[str, ...], np.ndarray, tuple]:
    """Group names, each ball's group index, and the maximal cliques of the blend graph.

    Parameters
    ----------
    groups : list of str
        Each ball's (sided) group name.
    blend : list of [str, str] or None
        The prototype's ``"blend"`` pairs; ``None``: every group is paired with every
        other (one clique).

    Returns
    -------
    names : tuple of str
        The groups in order of first appearance.
    ball_group : ndarray of int
        Each ball's index into ``names``.
    cliques : tuple of tuple of int
        The maximal cliques of the graph, sorted.

    Raises
    ------
    ValueError
        For a ``blend`` that is not a list of pairs of known group names.
    """
    names = tuple(dict.fromkeys(groups))
    index = {g: i for i, g in enumerate(names)}
    ball_group = np.array([index[g] for g in groups])
    n = len(names)
    if blend is None:
        return names, ball_group, (tuple(range(n)),)
    _check(isinstance(blend, list), f"blend must be a list of [group, group] pairs, got {blend!r}")
    adjacent = [set() for _ in range(n)]

    def sides(name) -> dict[str, int]:
        if name in index:
            return {"": index[name]}
        found = {p: index[p + name] for p in ("l_", "r_") if p + name in index}
        _check(bool(found), f"blend: unknown group {name!r} (groups: {', '.join(names)})")
        return found

    for pair in blend:
        _check(isinstance(pair, list) and len(pair) == 2 and all(isinstance(g, str) for g in pair),
               f"blend: each entry must be a pair [group, group], got {pair!r}")
        a, b = sides(pair[0]), sides(pair[1])
        for side in ("", "l_", "r_"):
            ga = a.get(side, a.get(""))
            gb = b.get(side, b.get(""))
            if ga is not None and gb is not None and ga != gb:
                adjacent[ga].add(gb)
                adjacent[gb].add(ga)
    cliques: list[tuple[int, ...]] = []

    def bron_kerbosch(r: set, p: set, x: set) -> None:  # maximal cliques, with a pivot
        if not p and not x:
            cliques.append(tuple(sorted(r)))
            return
        pivot = max(p | x, key=lambda v: len(adjacent[v] & p))
        for v in sorted(p - adjacent[pivot]):
            bron_kerbosch(r | {v}, p & adjacent[v], x & adjacent[v])
            p = p - {v}
            x = x | {v}

    bron_kerbosch(set(), set(range(n)), set())
    return names, ball_group, tuple(sorted(cliques))


__all__ = ["blend_graph"]
