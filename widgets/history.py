"""The history strip: generation numbers a person can read, back, forward and jump.

An `Evolution`'s history is a tree of records (bred, new, edited), each addressed by its
position in ``run.history``. People count generations instead: breeding or a new random
population makes the next generation; an edit is an edit *of* the generation it changed,
not a generation of its own; a second generation with the same number (bred again from an
earlier one) is a branch (``2b``), so names and file names stay unique.
`record_names` gives those names; `HistoryStrip` shows the line from the first generation
to the current one (and on to where the person came back from) as buttons.
"""

from __future__ import annotations

import string
from collections.abc import Callable
from dataclasses import dataclass

import ipywidgets as W
import numpy as np

#: Buttons in the strip; older generations are reached by jumping to a shown one first.
STRIP = 14


@dataclass(frozen=True, slots=True)
class RecordName:
    """How a person reads one history record.

    Attributes
    ----------
    number : int
        Generation number (edits keep the number of the generation they change).
    branch : str
        ``""`` for the first breed from a generation, ``"b"``, ``"c"``, ... for later ones.
    edits : int
        Number of hand edits on top of the generation.
    """

    number: int
    branch: str
    edits: int

    @property
    def short(self) -> str:
        """E.g. ``"3"``, ``"2b"``, ``"3 edit 1"``."""
        return f"{self.number}{self.branch}" + (f" edit {self.edits}" if self.edits else "")

    @property
    def text(self) -> str:
        """E.g. ``"generation 3"`` or ``"generation 3, edit 1"``."""
        base = f"generation {self.number}{self.branch}"
        return base + (f", edit {self.edits}" if self.edits else "")

    @property
    def tag(self) -> str:
        """For file names, e.g. ``"g3"`` or ``"g3e1"``."""
        return f"g{self.number}{self.branch}" + (f"e{self.edits}" if self.edits else "")


def record_names(history) -> list[RecordName]:
    """The `RecordName` of every record of ``history`` (an `Evolution`'s ``history``)."""
    names: list[RecordName] = []
    for record in history:
        parent = record.parent_generation
        if record.kind == "initial" or parent is None:
            names.append(RecordName(0, "", 0))
        elif record.kind == "edit":
            p = names[parent]
            names.append(RecordName(p.number, p.branch, p.edits + 1))
        else:  # every generation number is taken once; later ones get b, c, ...
            number = names[parent].number + 1
            earlier = sum(1 for n in names if n.number == number and n.edits == 0)
            branch = ("" if earlier == 0 else string.ascii_lowercase[earlier]
                      if earlier < 26 else f"-{earlier + 1}")
            names.append(RecordName(number, branch, 0))
    return names


def lineage(history, index: int) -> list[int]:
    """Record indices from the first record to ``index``, following parents."""
    out = [index]
    while history[out[-1]].parent_generation is not None:
        out.append(history[out[-1]].parent_generation)
    return out[::-1]


def forward_of(history, current: int, tip: int) -> int | None:
    """The record Forward goes to from ``current``: towards ``tip`` if it lies ahead,
    else the newest record made from ``current``; None if nothing was made from it."""
    line = lineage(history, tip)
    if current in line and line[-1] != current:
        return line[line.index(current) + 1]
    children = [i for i, r in enumerate(history) if r.parent_generation == current]
    return children[-1] if children else None


class HistoryStrip(W.HBox):
    """Back, Forward and one button per generation on the current line (jump to it).

    Call `refresh` after every change of the run; ``on_jump(index)`` is called with the
    history index of a clicked generation button.
    """

    def __init__(self, on_jump: Callable[[int], None]):
        self._on_jump = on_jump
        self.back_button = W.Button(description="Back", icon="arrow-left",
                                    tooltip="Go to the generation this one came from",
                                    layout=W.Layout(width="90px"))
        self.forward_button = W.Button(description="Forward", icon="arrow-right",
                                       tooltip="Go forward again to a generation you left",
                                       layout=W.Layout(width="100px"))
        self._targets: list[int | None] = []
        #: The generation buttons, made as the line grows (up to STRIP): three models
        #: each, which the browser makes before it draws the first figures.
        self.buttons: list[W.Button] = []
        self.more = W.HTML("&hellip;", layout=W.Layout(display="none"))
        #: What stands before the generation buttons: the heading, Back, Forward and the
        #: ellipsis that says the line goes on further back.
        self.heading = (W.HTML("<b>History</b>", layout=W.Layout(margin="0 6px 0 0")),
                        self.back_button, self.forward_button, self.more)
        super().__init__(list(self.heading),
                         layout=W.Layout(align_items="center", flex_flow="row wrap"))
        self.add_class("humevo-history")

    def refresh(self, history, current: int, tip: int) -> None:
        """Show the line through ``current`` (extended on to ``tip`` when it lies ahead)."""
        names = record_names(history)
        line = lineage(history, tip)
        if current not in line:
            line = lineage(history, current)
        shown = line[-STRIP:]
        if current not in shown:  # keep the current one visible
            start = max(0, line.index(current) - STRIP // 2)
            shown = line[start:start + STRIP]
        self.more.layout.display = None if shown[0] != line[0] else "none"
        if len(shown) > len(self.buttons):
            for k in range(len(self.buttons), len(shown)):
                button = W.Button(layout=W.Layout(width="auto", min_width="34px",
                                                  padding="0 6px", display="none"))
                button.on_click(lambda _b, k=k: self._clicked(k))
                self.buttons.append(button)
            self.children = (*self.heading, *self.buttons)
        self._targets = shown + [None] * (len(self.buttons) - len(shown))
        with self.hold_sync():
            for button, index in zip(self.buttons, self._targets, strict=True):
                if index is None:
                    button.layout.display = "none"
                    continue
                record = history[index]
                button.description = names[index].short
                button.button_style = "primary" if index == current else ""
                how = {"initial": "first population", "bred": "bred from your selection",
                       "new": "new random population", "edit": "a figure edited by hand"}
                button.tooltip = f"Go to {names[index].text} ({how[record.kind]})"
                button.layout.display = None
            self.back_button.disabled = history[current].parent_generation is None
            self.forward_button.disabled = forward_of(history, current, tip) is None

    def _clicked(self, k: int) -> None:
        index = self._targets[k]
        if index is not None:
            self._on_jump(index)


def kept_parents(history, index: int) -> list[int | None]:
    """For each figure of record ``index``, the parent it is an unchanged copy of (kept by
    elitism), else None."""
    record = history[index]
    if record.kind != "bred":
        return [None] * len(record.genomes)
    parent = history[record.parent_generation].genomes
    return [p[0] if len(p) == 1 and np.array_equal(g, parent[p[0]]) else None
            for g, p in zip(record.genomes, record.parents, strict=True)]


def hand_edited(history, index: int) -> list[int]:
    """Figures of record ``index`` changed by hand since their generation was made."""
    edited: set[int] = set()
    while history[index].kind == "edit":
        edited.update(np.flatnonzero(history[index].mutated.any(axis=1)).tolist())
        index = history[index].parent_generation
    return sorted(edited)
