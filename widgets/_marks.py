"""Highlight, labels and picking of the population view (pythreejs adapter, part of ``_three``)."""

from __future__ import annotations

import copy
import time
from collections.abc import Callable, Sequence

import pythreejs as p3

from ._cell import EDITED_LABEL_COLOR, LABEL_COLOR, STATES, _label_scale
from ._layout import DRAG_WINDOW_S


def _quiet_picker():
    """``Picker`` whose pick results the kernel does not echo back to the browser.

    ipywidgets answers every change the browser sends with an echo of it; for a click
    that is the pick (point, face, object, ...) sent back before the kernel's answer,
    the highlight, and one more message for the browser to take in before it.
    """
    traits = {}
    for name in ("distance", "point", "instanceId", "face", "faceNormal", "faceVertices",
                 "index", "faceIndex", "modifiers", "object", "picked", "uv", "indices"):
        trait = copy.copy(p3.Picker.class_traits()[name])
        trait.metadata = {**trait.metadata, "echo_update": False}
        traits[name] = trait
    return type("Picker", (p3.Picker,), {**traits, "__doc__": p3.Picker.__doc__})


_Picker = _quiet_picker()


class _MarksMixin:
    """The marks half of :class:`~humevo.widgets._three.PopulationView`: each figure's
    highlight state (outline, edited disc), its number label, and clicks on figures
    (the ``Picker``). It uses the view's cells, materials and picker, which
    ``PopulationView.__init__`` makes."""

    # -- highlight --------------------------------------------------------------------

    def set_states(self, states: Sequence[str], edited: Sequence[int] = ()) -> None:
        """Set the highlight of each shown figure.

        Parameters
        ----------
        states : sequence of str
            One of :data:`STATES` per figure: ``"selected"`` and ``"rejected"`` draw an
            outline (orange, red) around the shaded body.
        edited : sequence of int
            Figures changed by hand (or open in the editor): a blue disc at their feet,
            shown together with any outline.
        """
        if len(states) != self._count:
            raise ValueError(f"need {self._count} states, got {len(states)}")
        edited = set(edited)
        for i, (cell, state) in enumerate(zip(self._cells, states, strict=False)):
            if state not in STATES:
                raise ValueError(f"state must be one of {STATES}, got {state!r}")
            if state == "editing":  # the older name for an edited figure
                state, is_edited = "normal", True
            else:
                is_edited = i in edited
            if is_edited != cell.edited:
                cell.set_edited(is_edited)
                cell.edited = is_edited
                cell.texture.color = EDITED_LABEL_COLOR if is_edited else LABEL_COLOR
            if state == cell.state:
                continue
            cell.set_materials(state, self._materials[state])
            cell.set_outline(self._outlines.get(state))
            cell.state = state

    def states(self) -> list[str]:
        """The highlight state of each shown figure."""
        return [c.state for c in self._cells[: self._count]]

    def edited(self) -> list[int]:
        """Figures shown with the edited disc."""
        return [i for i, c in enumerate(self._cells[: self._count]) if c.edited]

    def set_labels(self, texts: Sequence[str]) -> None:
        """Set the number label under each shown figure (e.g. ``"3"`` or ``"3*"``)."""
        if len(texts) != self._count:
            raise ValueError(f"need {self._count} labels, got {len(texts)}")
        for cell, text in zip(self._cells, texts, strict=False):
            text = str(text)
            if text != cell.text:
                with cell.label.hold_sync():
                    cell.texture.string = text
                    cell.label.scale = _label_scale(text)
                cell.text = text

    def labels(self) -> list[str]:
        """The label of each shown figure."""
        return [c.text for c in self._cells[: self._count]]

    # -- picking ----------------------------------------------------------------------

    def on_pick(self, callback: Callable[[int], None]) -> None:
        """Call ``callback(index)`` when a figure is clicked in the browser."""
        self._pick_callbacks.append(callback)

    def pick(self, index: int) -> None:
        """Act as if figure ``index`` were clicked: the same path a browser click takes."""
        self._check_index(index)
        self.picker.object = self._cells[index].mesh

    def _on_picker_change(self, change) -> None:
        if self._resetting or change["new"] is None:
            return
        dragged = time.monotonic() - self._camera_moved_at < DRAG_WINDOW_S
        index = self._by_model.get(change["new"].model_id)
        try:
            if not (dragged or index is None or index >= self._count):
                for callback in self._pick_callbacks:
                    callback(index)
        finally:
            # Clear the pick so that clicking the same figure again is a new change:
            # after the callbacks, so that their answer (the highlight) goes out first.
            self._resetting = True
            try:
                self.picker.object = None
            finally:
                self._resetting = False
