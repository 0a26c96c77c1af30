"""The Evolver's callbacks: what each button, click and setting change does."""

from __future__ import annotations

import functools
import os

from .controls import SettingsPanel, taste_text
from .history import record_names
from .messages import reported
from .saving import SavePanel, saved_text


class _EvolverCallbacks:
    """The callbacks half of :class:`~humevo.widgets.evolver.Evolver`: each turns one event
    (a button, a figure picked, a setting changed) into calls of the widget's public API,
    with any error shown beside the control that caused it."""

    def _build_panels(self) -> tuple[SettingsPanel, SavePanel]:
        """The settings and save panels, made and wired on first use."""
        if self._panels is None:
            settings = SettingsPanel(self.run)
            saving = SavePanel(self.run.path or "humevo-session.json")
            self._panels = (settings, saving)
            settings.on_change(self._on_setting_change)
            saving.save_selected_button.on_click(self._on_save_selected)
            saving.save_session_button.on_click(self._on_save_session)
            self.messages.boxes.update(saving=saving.message, session=saving.session_message)
            for box, panel in zip(self.panels.children, self._panels, strict=True):
                box.children = (panel,)
        return self._panels

    @reported("message")
    def _on_panels_selected_index_change(self, _change) -> None:
        # opening either panel makes both (a failure shows in the message box)
        self._build_panels()

    @property
    def settings_panel(self) -> SettingsPanel:
        """The *Settings* panel (GA settings in plain words)."""
        return self._build_panels()[0]

    @property
    def saving(self) -> SavePanel:
        """The *Save figures and session* panel."""
        return self._build_panels()[1]

    def _guarded(self, action, question: str | None = None) -> None:
        """Run ``action`` now, or after a Yes when it would drop an edit (or ``question``)."""
        if self.editor.dirty:
            question = (f"Discard your changes to figure {self.editing}? (Apply keeps them.)"
                        + (f" {question}" if question else ""))
        if question is None:
            action()
        else:
            self.confirm_bar.ask(question, action)

    @reported("message")
    def _first_draw(self) -> None:
        """The first population, drawn once the cell that made the widget has shown it."""
        try:
            if self.display.genomes is None:  # (unless something in that cell drew it)
                self._show_population()
        finally:
            self._build_panels()  # after the figures (see Evolver.__init__)

    @reported("message")
    def _on_confirm(self, _button) -> None:
        self.confirm_bar.answer()

    @reported("message")
    def _on_pick(self, index: int) -> None:
        """A click on figure ``index`` (from the browser's picker, or `view.pick`)."""
        if self.click_mode == "edit":
            if index != self.editing:
                self._guarded(functools.partial(self.edit, index))
            return
        name = "selected" if self.click_mode == "select" else "rejected"
        marks = list(getattr(self, name))
        marks.remove(index) if index in marks else marks.append(index)
        setattr(self, name, marks)

    @reported("message")
    def _on_clear(self, _button) -> None:
        self.selected, self.rejected = [], []

    @reported("message")
    def _on_next(self, _button) -> None:
        if not self.selected:
            raise ValueError("Select at least one figure you like (click it) first.")
        self._guarded(self.next_generation)

    @reported("message")
    def _on_back(self, _button) -> None:
        self._guarded(self.back)

    @reported("message")
    def _on_forward(self, _button) -> None:
        self._guarded(self.forward)

    @reported("message")
    def _on_jump(self, index: int) -> None:
        if index != self.run.generation:
            self._guarded(functools.partial(self.go_to, index))

    @reported("message")
    def _on_new(self, _button) -> None:
        def new():
            self.new_population()
            self.click_mode = "select"

        self._guarded(new, f"Replace all {len(self.run.current.genomes)} figures with new "
                           "random ones? (History keeps these.)")

    @reported("message")
    def _on_reset_view(self, _button) -> None:
        self.view.reset_camera()

    @reported("message")
    def _on_setting_change(self, changes: dict) -> None:
        self.run.update_settings(**changes)
        self.taste.value = taste_text(self.run)
        if "guidance" in changes:
            self._order_view()

    def _on_editor_genome(self, change) -> None:
        if self.editing is not None and change["new"] is not None:
            self.display.preview(self.editing, change["new"])

    @reported("editor")
    def _on_apply_edit(self, _button) -> None:
        self.apply_edit()

    @reported("editor")
    def _on_close_editor(self, _button) -> None:
        self._guarded(self.close_editor)

    def _save(self, indices) -> str:
        """Write figures ``indices`` as the save panel says; HTML of what was written."""
        population, tag = self.run.ask(), record_names(self.run.history)[self.run.generation].tag
        figures = [(i, self.editor.genome, self.editor.dirty) if i == self.editing
                   else (i, population[i], False) for i in indices]
        return self.saving.save(figures, tag)

    @reported("editor")
    def _on_save_this(self, _button) -> None:
        self.editor_message.value = self._save([self.editing])

    @reported("saving")
    def _on_save_selected(self, _button) -> None:
        if not self.selected:
            raise ValueError("Select the figures to save first (click them), or open one "
                             "in the editor and use Save this figure.")
        self.saving.message.value = self._save(self.selected)

    @reported("session")
    def _on_save_session(self, _button) -> None:
        path = os.path.abspath(os.path.expanduser(self.saving.session_path.value))
        self.save_session(path)
        self.saving.session_message.value = saved_text(path, "humevo session JSON")
