"""The Jupyter widget layer (ipywidgets + pythreejs): imports humevo, never the reverse."""

from .evolver import CLICK_MODES, Evolver

__all__ = ["CLICK_MODES", "Evolver"]
