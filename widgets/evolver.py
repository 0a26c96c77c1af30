"""The evolution widget: population view, selection, GA controls, history, editing, saving.

`Evolver` is a thin stateful shell (paper section 3.2): the `humevo.evolution.Evolution`
it holds owns every piece of GA state (population, history, settings); the widget keeps
only view state (what is selected, rejected or open in the `GeneEditor`) and turns clicks
into engine calls (the callbacks are in ``_callbacks``). Messages appear beside the button
that caused them.
"""

from __future__ import annotations

import dataclasses
import html

import ipywidgets as W
import numpy as np
import traitlets as T

import humevo
from humevo.evolution import Evolution, Settings
from humevo.model import SHOWN_PROTOTYPE
from humevo.validation import check_choice, check_indices, check_instance, check_int

from ._callbacks import _EvolverCallbacks
from ._coalesce import _running_loop
from ._figures import FigureDisplay, figure_width
from ._three import CELL_GAP, FRAMES, PopulationView
from .controls import ActionBar, taste_text
from .editor import GeneEditor
from .history import HistoryStrip, forward_of, hand_edited, kept_parents, lineage, record_names
from .messages import Messages, reported
from .saving import write_figure

CLICK_MODES = ("select", "reject", "edit")
_SETTING_NAMES = frozenset(f.name for f in dataclasses.fields(Settings))

_CSS = """<style>
.humevo-taste { white-space: nowrap; overflow: hidden; text-overflow: ellipsis; }
.humevo-evolver .jupyter-threejs { max-width: 100%; }
.humevo-evolver .jupyter-threejs canvas { width: 100% !important; height: auto !important; }
</style>"""


class Evolver(_EvolverCallbacks, W.VBox):
    """Interactive evolution of human figures in a notebook (paper section 3.2).

    Parameters
    ----------
    run : Evolution, optional
        The run to show and drive (e.g. ``Evolution.load(path)``). Without it a new
        run is started from ``**new_run``.
    width, height : int
        Size of the 3D view in pixels; it is scaled to the width of the cell.
    pose : str
        Pose the figures are drawn in (`humevo.POSES`; default ``"relaxed"``, arms at the
        sides, so figures stand closer); the *Pose* menu changes it.
    **new_run
        Only without ``run``: `Settings` fields (``population=12``, ...) and `Evolution`
        arguments (``seed``, ``path``, ``autosave``, ``overwrite``, ``prototype``, default
        ``"detailed"``) of the new run.

    Attributes
    ----------
    run : Evolution
        The engine; scripts read ``run.ask()``, ``run.history`` and so on.
    view : PopulationView
        The 3D population view (one pythreejs renderer).
    editor : GeneEditor
        The gene editor (traits ``index`` and ``genome``).
    next_button, new_button : ipywidgets.Button
        "Make next generation" and "New population"; Back and Forward are in `history`.

    Examples
    --------
    >>> evo = Evolver.resume("my-session.json", population=12, seed=1)  # doctest: +SKIP
    >>> evo = Evolver(Evolution.load("old.json"))                     # doctest: +SKIP
    """

    selected = T.List(T.Int(), help="Indices of the selected figures, in the order picked.")
    rejected = T.List(T.Int(), help="Indices of figures marked as rejected (never mate).")
    editing = T.Int(None, allow_none=True, help="Index of the figure open in the editor.")
    click_mode = T.Enum(CLICK_MODES, "select", help="What clicking a figure does.")

    def __init__(self, run: Evolution | None = None, *, width: int = 1100, height: int = 560,
                 pose: str = "relaxed", **new_run):
        check_choice(pose, "pose", humevo.POSES)
        if run is None:
            run = self._new_run(new_run)
        elif new_run:
            raise TypeError(f"Evolver(run) takes no run arguments; got {sorted(new_run)}")
        else:
            check_instance(run, "run", Evolution, "humevo Evolution")
        self.run = run
        self.view = PopulationView(width=width, height=height)
        # display geometry (level of detail, pool, live edits): humevo.widgets._figures
        # the pool meshes by names (picklable): a custom model is drawn as its prototype
        options = {"pose": pose}
        if run.prototype in humevo.PROTOTYPES:
            options["prototype"] = run.prototype
        self.display = FigureDisplay(self.view, mesh_options=options,
                                     error=lambda e: self.messages.problem("message", e))
        self.pose_picker = W.Dropdown(options=humevo.POSES, value=pose, description="Pose",
                                      layout=W.Layout(width="200px"))
        self._tip = run.generation  # where Forward leads back to
        self.bytes_sent = 0  # geometry payload of the last population update
        self.output = W.Output(layout=W.Layout(max_height="160px", overflow="auto"))

        self._build_view()
        self._build_actions()
        self.editor = GeneEditor(layout=W.Layout(display="none", border="1px solid #3d8bfd",
                                                 padding="4px"))
        self.editor_message = W.HTML(layout=W.Layout(margin="0 0 0 10px", flex="1 1 auto"))
        self.editor.buttons.children += (self.editor_message,)
        self.messages = Messages({"message": self.message, "editor": self.editor_message},
                                 self.output)
        self._wire()

        # The two panels (some 70 models) are made after the first figures are sent, or
        # when first opened or used: the browser makes every model it is sent before the
        # ones sent after it, so models ahead of the figures delay the first picture.
        self._panels = None
        self.panels = W.Accordion(children=[W.VBox(), W.VBox()],
                                  titles=("Settings", "Save figures and session"))
        self.panels.observe(self._on_panels_selected_index_change, names=["selected_index"])
        super().__init__(children=[
            W.HTML(_CSS), self.history, self.view.renderer,
            W.HBox([self.play, self.frame, self.reset_view_button, self.view.row_picker,
                    self.pose_picker]),
            self.actions,
            self.editor, self.panels, self.output,
        ], layout=W.Layout(width="100%"))
        self.add_class("humevo-evolver")
        # In a kernel the widget is displayed when the cell ends: draw the figures from its
        # event loop right after, one by one as they are meshed (not all before display).
        loop = _running_loop()
        if loop is None:
            self._show_population()
        else:
            loop.call_soon(self._first_draw)

    @staticmethod
    def _new_run(new_run: dict) -> Evolution:
        fields = {k: new_run.pop(k) for k in list(new_run) if k in _SETTING_NAMES}
        if fields:
            if "settings" in new_run:
                raise TypeError("give either settings= or setting fields such as "
                                f"{sorted(fields)[0]}=, not both")
            new_run["settings"] = Settings(**fields)
        new_run.setdefault("prototype", SHOWN_PROTOTYPE)  # the detailed body
        return Evolution(**new_run)

    # ------------------------------------------------------------------ building

    def _build_view(self):
        self.frame = W.IntSlider(value=1, min=1, max=FRAMES, description="Rotate",
                                 readout=False, continuous_update=True,
                                 layout=W.Layout(width="420px"))
        # Spinning runs on the browser's clock (no message a frame); the slider turns the
        # figures to one frame, through a link in the browser.
        self.play = W.ToggleButton(value=False, description="Spin", icon="refresh",
                                   tooltip="Turn every figure round and round",
                                   layout=W.Layout(width="90px"))
        self.play.observe(lambda change: self.view.spin(change["new"]), names=["value"])
        self.view.link_frame(self.frame)
        self.reset_view_button = W.Button(description="Reset view", icon="home",
                                          tooltip="Show the whole population again")
        self.history = HistoryStrip(on_jump=self._on_jump)
        self.view.renderer.layout.max_width = "100%"
        self.view.renderer.layout.height = "auto"

    def _build_actions(self):
        self.actions = a = ActionBar()
        self.mode_buttons, self.selection_label, self.clear_button = (
            a.mode_buttons, a.selection_label, a.clear_button)
        self.next_button, self.new_button, self.progress, self.status = (
            a.next_button, a.new_button, a.progress, a.status)
        self.message, self.taste, self.confirm_bar = a.message, a.taste, a.confirm_bar

    def _wire(self):
        W.link((self.mode_buttons, "value"), (self, "click_mode"))
        self.clear_button.on_click(self._on_clear)
        self.next_button.on_click(self._on_next)
        self.new_button.on_click(self._on_new)
        self.history.back_button.on_click(self._on_back)
        self.history.forward_button.on_click(self._on_forward)
        self.reset_view_button.on_click(self._on_reset_view)
        self.confirm_bar.yes.on_click(self._on_confirm)
        self.editor.apply_button.on_click(self._on_apply_edit)
        self.editor.close_button.on_click(self._on_close_editor)
        self.editor.save_button.on_click(self._on_save_this)
        self.editor.observe(self._on_editor_genome, names=["genome"])
        self.view.on_pick(self._on_pick)
        self.pose_picker.observe(self._on_pose_change, names=["value"])
        self.observe(self._on_marks_change, names=["selected", "rejected", "editing"])

    # ------------------------------------------------------------------ public API

    @classmethod
    def resume(cls, path, *, width: int = 1100, height: int = 560, **new_run) -> Evolver:
        """Continue the session autosaved at ``path``, or start one there if there is none.

        Re-running a cell with ``Evolver.resume("my.json")`` after a crashed or restarted
        kernel picks up exactly where the last change left off.

        Parameters
        ----------
        path : str or os.PathLike
            Session file; autosaved after every change.
        width, height :
            Size of the 3D view, as for `Evolver`.
        **new_run
            Used only when a new session is started: `Settings` fields and
            `Evolution.open`'s own arguments (``seed``, ``settings``, ...).
        """
        pose = new_run.pop("pose", "relaxed")
        fields = {k: new_run.pop(k) for k in list(new_run) if k in _SETTING_NAMES}
        if fields:
            new_run["settings"] = Settings(**fields)
        new_run.setdefault("prototype", SHOWN_PROTOTYPE)  # for a new session only
        return cls(Evolution.open(path, **new_run), width=width, height=height, pose=pose)

    @property
    def last_error(self) -> BaseException | None:
        """The exception the last action showed (None if it went well)."""
        return self.messages.last_error

    @property
    def population(self) -> np.ndarray:
        """The current population, shape (N, 96) (a copy, from the engine)."""
        return self.run.ask()

    @property
    def generation_name(self) -> str:
        """How the current generation is called, e.g. ``"generation 3, edit 1"``."""
        return record_names(self.run.history)[self.run.generation].text

    def next_generation(self) -> None:
        """Breed the next generation from `selected` (moving away from `rejected`)."""
        self._discard_edit()
        self.run.tell(list(self.selected), list(self.rejected))
        self._moved(marks=((), ()))

    def back(self) -> None:
        """Go back to the parent generation; the selection made there is shown again."""
        self._discard_edit()
        self.run.back()
        self._moved()

    def forward(self) -> None:
        """Go forward again, towards the generation `back` came from."""
        target = forward_of(self.run.history, self.run.generation, self._tip)
        if target is None:
            raise ValueError("nothing was made from this generation yet, so there is no "
                             "forward")
        self.go_to(target)

    def go_to(self, generation: int) -> None:
        """Jump to any record of the history (an index into ``run.history``)."""
        self._discard_edit()
        self.run.back(generation)
        self._moved()

    def new_population(self) -> None:
        """Draw a fresh random population with the current settings."""
        self._discard_edit()
        self.run.new_population()
        self._moved(marks=((), ()))

    def edit(self, index: int) -> None:
        """Open figure ``index`` in the editor (any edit not applied is discarded)."""
        index = self._check_index(index)
        self._discard_edit()
        self.editor.generation_label = self.generation_name
        self.editor.load(index, self.run.ask()[index])
        self.editing = index
        self.editor.layout.display = None
        self.view.focus(index)

    def set_gene(self, gene, value: float) -> None:
        """Set one gene of the figure in the editor (by index or name), as a slider does."""
        self.editor.set_gene(gene, value)

    def apply_edit(self) -> None:
        """Put the edited figure back into the population: an edit of this generation."""
        if self.editing is None:
            raise RuntimeError("no figure is open in the editor")
        genome = self.editor.genome
        self.run.edit(self.editing, genome)
        self.close_editor()
        self._moved(marks=(self.selected, self.rejected))

    def close_editor(self) -> None:
        """Close the editor, discarding changes not applied."""
        self._discard_edit()
        self.editor.unload()
        self.editing = None
        self.editor.layout.display = "none"
        self.view.reset_camera()

    def save_figure(self, index: int, path, resolution="export", *, rigged: bool = False):
        """Write figure ``index`` as GLB/OBJ/STL/PLY (by suffix), meshed at ``resolution``.

        The figure open in the editor is saved as edited. Returns the absolute path.
        """
        index = self._check_index(index)
        genome = (self.editor.genome if self.editing == index else self.run.ask()[index])
        return write_figure(genome, path, rigged=rigged, resolution=resolution,
                            model=self.run.model, pose=self.pose_picker.value)

    def save_session(self, path=None) -> None:
        """Save the session (the engine's history and settings) to ``path`` or its own path."""
        self.run.save(path)

    # ------------------------------------------------------------------ view updates

    def _moved(self, marks=None) -> None:
        """Show the run's current generation; ``marks`` = (selected, rejected) to show, or
        None for the choice that bred the generation ahead (towards where Forward goes)."""
        history, current = self.run.history, self.run.generation
        if marks is None:
            ahead = forward_of(history, current, self._tip)
            bred = ahead is not None and history[ahead].kind == "bred"
            marks = (history[ahead].selected, history[ahead].rejected) if bred else ((), ())
        if current not in lineage(history, self._tip):
            self._tip = current
        # No dimming while the figures are drawn: the progress bar counts them, and on
        # software WebGL each frame of a fading canvas costs the page a full composite.
        self._show_population(marks)

    @reported("message")
    def _on_pose_change(self, change) -> None:
        self.display.set_mesh_options(pose=change["new"])
        self._show_population((tuple(self.selected), tuple(self.rejected)))

    def _show_population(self, marks=((), ())) -> None:
        genomes = self.run.ask()
        self.progress.layout.visibility = "visible"
        self.status.value = f"Drawing {len(genomes)} figures&hellip;"
        try:
            self.view.set_cell_width(
                figure_width(genomes, self.run.model, self.pose_picker.value) + CELL_GAP)
            # figures are drawn as they are meshed; the bar counts them
            self.bytes_sent = self.display.show(genomes, progress=self._on_progress)
            with self.view.batch():  # order, marks and labels: one frame
                self._order_view()
                with self.hold_trait_notifications():
                    self.selected = [i for i in marks[0] if i < len(genomes)]
                    self.rejected = [i for i in marks[1] if i < len(genomes)]
                self._refresh_marks()
                self._refresh_status()
        finally:
            self.progress.layout.visibility = "hidden"

    def _order_view(self) -> None:
        """With *Learn my taste* on, lay the figures out by learned preference, best first."""
        scores = None
        if self.run.settings.guidance > 0:
            taste = self.run.preference()
            if taste.trained:
                scores = taste.utility(self.run.ask())
        self.display.order_by(scores)

    def _on_progress(self, done: int, total: int) -> None:
        with self.progress.hold_sync():
            self.progress.max = max(total, 1)
            self.progress.value = done if total else 1

    def _refresh_marks(self) -> None:
        states = ["normal"] * self.view.count
        for i in self.rejected:
            states[i] = "rejected"
        for i in self.selected:
            states[i] = "selected"
        edited = set(hand_edited(self.run.history, self.run.generation))
        self.view.set_states(states, edited=edited | ({self.editing} - {None}))
        sel = ", ".join(map(str, self.selected)) or "none"
        rej = ", ".join(map(str, self.rejected)) or "none"
        self.selection_label.value = (
            f"<span class='humevo-selected'>Selected: <b>{sel}</b></span>"
            f" &nbsp; Rejected: {rej}")

    def _refresh_status(self) -> None:
        record = self.run.current
        names = record_names(self.run.history)
        name = names[self.run.generation].text
        how = {"initial": "first population", "new": "new random figures",
               "edit": "a figure edited by hand"}.get(record.kind)
        if record.kind == "bred":
            how = f"bred from {names[record.parent_generation].text}"
        survivors = kept_parents(self.run.history, self.run.generation)
        kept = [f"{i}*" for i, s in enumerate(survivors) if s is not None]
        kept = f" &middot; {', '.join(kept)}: your picks, kept" if kept else ""
        self.status.value = (f"<b class='humevo-status'>{html.escape(name.capitalize())}</b>"
                             f" &middot; {how} &middot; {len(record.genomes)} figures"
                             f"{kept}")
        self.view.set_labels([f"{i}*" if s is not None else str(i)
                              for i, s in enumerate(survivors)])
        self.history.refresh(self.run.history, self.run.generation, self._tip)
        self.taste.value = taste_text(self.run)

    # ------------------------------------------------------------------ traits

    @T.validate("selected", "rejected")
    def _validate_marks(self, proposal):
        # humevo.validation's message, raised as the TraitError traitlets expects; a figure
        # marked twice is marked once (in the order first picked).
        name = proposal["trait"].name
        try:
            indices = check_indices(proposal["value"], name, len(self.run.current.genomes),
                                    unique=False)
        except (TypeError, ValueError) as exc:
            raise T.TraitError(str(exc)) from None
        return list(dict.fromkeys(indices))

    def _on_marks_change(self, change) -> None:
        # Selected and rejected are disjoint: the newest mark of a figure wins.
        other = {"selected": "rejected", "rejected": "selected"}.get(change["name"])
        if other is not None:
            clash = set(change["new"]) & set(getattr(self, other))
            if clash:
                setattr(self, other, [i for i in getattr(self, other) if i not in clash])
        self._refresh_marks()

    # ------------------------------------------------------------------ helpers

    def _discard_edit(self) -> None:
        """Show the figure in the editor as it is in the population again."""
        index = self.editing
        if index is None:
            return
        self.display.preview(index, self.run.ask()[index])
        self.editor.unload()
        self.editing = None
        self.editor.layout.display = "none"

    def _check_index(self, index) -> int:
        # The engine's check and message (Evolution.edit): one mistake, one message.
        return check_int(index, "index", lo=0, hi=len(self.run.current.genomes) - 1)
