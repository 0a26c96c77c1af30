"""The gene editor: one figure's 96 genes as labelled sliders (paper section 3.2, Figure 8(e)).

`GeneEditor` holds the figure being edited as two traits, ``index`` and ``genome``; the
population stays in the `Evolution` that `Evolver` owns, which observes ``genome`` to
redraw the figure live and applies or discards the edit. Every gene appears once: the
five high-level genes on top with their end words (thin - heavy, ...), the other layers
below, by display names from `humevo.gene_table`.
"""

from __future__ import annotations

import functools
import html

import ipywidgets as W
import numpy as np
import traitlets as T

from humevo.genes import GENE_INDEX, LAYERS, N_GENES, gene_table
from humevo.limits import quote
from humevo.validation import check_float, check_int

#: Section titles of the layers below the high-level genes.
_SECTIONS = {
    "segment": "Body segments",
    "part": "Whole parts (legs, arms, torso)",
    "posture": "Posture",
    "deformation": "Bust",
}


def _readonly(genome) -> np.ndarray:
    arr = np.array(genome, dtype=np.float64, copy=True)
    arr.flags.writeable = False
    return arr


class GeneEditor(W.VBox):
    """Sliders for the genes of one figure; changes show at once, apply or discard them.

    Parameters
    ----------
    generation_label : str
        How the title names the generation the figure belongs to (e.g. ``"generation 3"``).

    Attributes
    ----------
    sliders : dict {gene index: ipywidgets.FloatSlider}
        One slider per gene, 96 in all, built when a figure is first opened (or this is
        first read).
    apply_button, revert_button, save_button, close_button : ipywidgets.Button
        "Apply to population", "Revert", "Save this figure", "Close editor"; `Evolver`
        wires them to the run.
    title : ipywidgets.HTML
        Names the figure being edited.
    """

    index = T.Int(None, allow_none=True, help="Index of the figure being edited, or None.")
    genome = T.Instance(np.ndarray, allow_none=True,
                        help="Its genes as edited, shape (96,), read-only; None when closed.")
    generation_label = T.Unicode("", help="The generation the figure belongs to, for the title.")

    def __init__(self, **kwargs):
        self._original: np.ndarray | None = None
        self._quiet = False
        self._sliders: dict[int, W.FloatSlider] = {}
        self.title = W.HTML()
        self.apply_button = W.Button(
            description="Apply to population", button_style="success", icon="check",
            tooltip="Put the edited figure into the population (an edit of this generation)",
            layout=W.Layout(width="190px", flex="0 0 auto"))
        self.revert_button = W.Button(description="Revert", icon="undo",
                                      tooltip="Undo the slider changes not yet applied",
                                      layout=W.Layout(flex="0 0 auto"))
        self.save_button = W.Button(description="Save this figure", icon="save",
                                    button_style="info",
                                    layout=W.Layout(width="160px", flex="0 0 auto"),
                                    tooltip="Write this figure, as edited, to a mesh file")
        self.close_button = W.Button(description="Close editor", icon="times",
                                     layout=W.Layout(flex="0 0 auto"))
        self.revert_button.on_click(lambda _b: self.revert())
        # The 96 rows (some 500 widgets) are built when a figure is first opened: building
        # them costs about as much as the rest of the Evolver, and the browser has to make
        # every one of them before it can show the widget at all.
        self._body = W.VBox()
        self.buttons = W.HBox([self.apply_button, self.revert_button, self.save_button,
                               self.close_button])
        super().__init__(children=[self.title, self._body, self.buttons], **kwargs)
        self.add_class("humevo-editor")
        self._refresh_title()

    @property
    def sliders(self) -> dict[int, W.FloatSlider]:
        """One slider per gene, 96 in all (built on first use)."""
        self._build()
        return self._sliders

    @property
    def layers(self) -> W.Accordion:
        """The sections of the genes below the high-level ones (built on first use)."""
        self._build()
        return self._layers

    def _build(self) -> None:
        if self._sliders:
            return
        table = gene_table()
        high = [self._row(g) for g in table if g.layer == "high_level"]
        sections, titles = [], []
        for layer in LAYERS[:-1]:
            rows = [self._row(g) for g in table if g.layer == layer]
            sections.append(W.VBox(rows, layout=W.Layout(max_height="320px", overflow="auto")))
            titles.append(f"{_SECTIONS[layer]} ({len(rows)} genes)")
        self._layers = W.Accordion(children=sections, titles=tuple(titles))
        self._layers.selected_index = None
        self._body.children = [
            W.HTML("<b>Overall build</b> (the figure changes as a slider moves)"),
            W.VBox(high), W.HTML("<b>Details</b>"), self._layers]

    def _row(self, gene) -> W.HBox:
        slider = W.FloatSlider(value=0.5, min=0.0, max=1.0, step=0.01, readout_format=".2f",
                               continuous_update=True, layout=W.Layout(width="240px"),
                               tooltip=f"{gene.label} (gene {gene.name})")
        slider.observe(functools.partial(self._on_slider_change, gene.index), names=["value"])
        self._sliders[gene.index] = slider
        name = W.HTML(f"<span title='gene {html.escape(gene.name)}'>"
                      f"{html.escape(gene.label)}</span>",
                      layout=W.Layout(width="170px"))
        low = W.HTML(f"<span style='color:#555'>{html.escape(gene.low)}</span>",
                     layout=W.Layout(width="56px", justify_content="flex-end"))
        high = W.HTML(f"<span style='color:#555'>{html.escape(gene.high)}</span>",
                      layout=W.Layout(width="56px"))
        return W.HBox([name, low, slider, high], layout=W.Layout(align_items="center"))

    # ------------------------------------------------------------------ public API

    @property
    def is_open(self) -> bool:
        """Whether a figure is open."""
        return self.index is not None

    @property
    def original(self) -> np.ndarray | None:
        """The figure's genes as they are in the population (what Revert goes back to)."""
        return self._original

    @property
    def dirty(self) -> bool:
        """Whether the sliders changed genes that are not applied yet."""
        return self.is_open and not np.array_equal(self.genome, self._original)

    def load(self, index: int, genome) -> None:
        """Show figure ``index`` with genes ``genome`` (shape (96,)), discarding any edit."""
        genome = _readonly(genome)
        if genome.shape != (N_GENES,):
            raise ValueError(f"genome must have shape (96,), got shape {genome.shape}")
        self._original = genome
        with self.hold_trait_notifications():
            self.index = int(index)
            self.genome = genome
        self._set_sliders(genome)

    def unload(self) -> None:
        """Show no figure (the caller has applied or discarded the edit)."""
        self._original = None
        with self.hold_trait_notifications():
            self.index = None
            self.genome = None

    def set_gene(self, gene, value: float) -> None:
        """Set one gene (by index or code name) as its slider does."""
        if not self.is_open:
            raise RuntimeError("no figure is open in the editor; call edit(index) first")
        if isinstance(gene, str):
            if gene not in GENE_INDEX:
                raise ValueError(f"unknown gene name {quote(gene)}; see humevo.genes.GENE_NAMES")
            gene = GENE_INDEX[gene]
        # humevo.validation's checks: a slider would clamp a value outside [0, 1] silently.
        gene = check_int(gene, "gene", lo=0, hi=N_GENES - 1)
        value = check_float(value, "value", lo=0.0, hi=1.0)
        genome = self.genome.copy()
        genome[gene] = value
        self.genome = _readonly(genome)
        # The genome takes the exact value; the slider only shows it. Its echo (a value
        # on the slider's step) is within half a step of the gene: _on_slider_change
        # ignores it.
        self.sliders[gene].value = value

    def revert(self) -> None:
        """Go back to the genes the figure has in the population."""
        if self.is_open:
            self.genome = self._original
            self._set_sliders(self._original)

    # ------------------------------------------------------------------ internals

    @T.observe("index", "generation_label")
    def _on_index_change(self, _change) -> None:
        self._refresh_title()

    def _refresh_title(self) -> None:
        if self.index is None:
            self.title.value = "<b>No figure open</b>"
            return
        where = f" of {html.escape(self.generation_label)}" if self.generation_label else ""
        self.title.value = f"<b class='humevo-editor-title'>Editing figure {self.index}{where}</b>"

    def _on_slider_change(self, gene: int, change) -> None:
        if self._quiet or self.genome is None:
            return
        value = change["new"]
        # A slider the kernel sets to a gene's value (0.339) is put on its step in the
        # browser (0.34), which sends that value back: taken as an edit, opening a figure
        # changed its 96 genes a little, marked it edited and re-meshed it some 20 times.
        # A move by a person is at least a step from what the slider showed, so at least
        # half a step from the gene's value.
        if abs(value - self.genome[gene]) < 0.5 * self._sliders[gene].step - 1e-9:
            return
        genome = self.genome.copy()
        genome[gene] = value
        self.genome = _readonly(genome)

    def _set_sliders(self, genome) -> None:
        self._quiet = True
        try:
            with self.hold_sync():
                for gene, slider in self.sliders.items():
                    slider.value = float(genome[gene])
        finally:
            self._quiet = False
