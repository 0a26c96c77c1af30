"""Static matplotlib drawings of bodies for notebooks: meshes, metaballs, the joint tree.

Meshes are drawn with the same orthographic projection and shading as the CLI's contact
sheet (`humevo.cli_session.render_sheet`); every function draws onto an ``Axes`` the
caller owns, or returns a new ``matplotlib.figure.Figure``.
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from .body import Bodies
from .cli_session import _view
from .model import Model, default_model

SKIN = np.array([0.85, 0.78, 0.72])
VIEWS = ("front", "side")


def _check_view(view: str) -> str:
    if view not in VIEWS:
        raise ValueError(f"view must be one of {VIEWS}, got {view!r}")
    return view


def _screen(points: np.ndarray, view: str) -> np.ndarray:
    """World points (..., 3) to screen (..., 2) as `_view` projects them."""
    if view == "front":
        return points[..., [0, 1]]
    return np.stack([-points[..., 2], points[..., 1]], axis=-1)


def _frame(ax, title: str | None) -> None:
    ax.set_aspect("equal")
    ax.set_xticks([])
    ax.set_yticks([])
    for spine in ax.spines.values():
        spine.set_visible(False)
    if title:
        ax.set_title(title, fontsize=9)


def draw_mesh(ax, mesh, *, view: str = "front", color=SKIN, title: str | None = None):
    """Draw a shaded mesh on ``ax`` (orthographic front or side view, painter's order).

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    mesh : Mesh
        ``vertices`` (V, 3) in metres, +Y up, facing +Z; ``faces`` (F, 3).
    view : {"front", "side"}
    color : RGB triple in [0, 1]
    title : str, optional

    Returns
    -------
    PolyCollection
    """
    polys, shade = _view(mesh.vertices, mesh.faces, _check_view(view))
    colours = np.ones((len(shade), 4))
    colours[:, :3] = shade[:, None] * np.asarray(color, dtype=float)
    coll = PolyCollection(polys, facecolors=colours, edgecolors="none", antialiased=False)
    ax.add_collection(coll)
    if len(polys):
        pts = polys.reshape(-1, 2)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        pad = 0.03 * float((hi - lo).max())
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    _frame(ax, title)
    return coll


def draw_metaballs(ax, bodies: Bodies, i: int = 0, *, model: Model | None = None,
                   view: str = "front", cmap: str = "tab20", alpha: float = 0.45):
    """Draw figure ``i``'s metaballs as their projected visible ellipses, one colour a segment.

    Each ball is the image of a unit sphere under its world-from-ball map, shrunk to its
    visible radii (`Model.support_factor`); its orthographic outline is the ellipse of
    the projected 2 x 3 map.
    """
    model = default_model() if model is None else model
    view = _check_view(view)
    import matplotlib

    colours = matplotlib.colormaps[cmap]
    a = np.linalg.inv(bodies.local_from_world[i]) / model.support_factor[:, None, None]
    rows = [0, 1] if view == "front" else [2, 1]
    centres = _screen(bodies.centers[i], view)
    patches = []
    for b in range(model.n_balls):
        a2 = a[b][rows]
        if view == "side":
            a2 = a2 * np.array([[-1.0], [1.0]])
        vals, vecs = np.linalg.eigh(a2 @ a2.T)  # outline: x^T (A2 A2^T)^-1 x = 1
        angle = float(np.degrees(np.arctan2(vecs[1, 1], vecs[0, 1])))
        width, height = 2 * np.sqrt(np.maximum(vals[::-1], 0.0))
        seg = int(model.ball_segment[b])
        patch = Ellipse(tuple(centres[b]), float(width), float(height), angle=angle,
                        facecolor=colours(seg % colours.N), edgecolor="0.2", lw=0.5,
                        alpha=alpha)
        ax.add_patch(patch)
        patches.append(patch)
    lo = (bodies.centers[i] - bodies.half_extent[i] / model.support_factor[:, None]).min(0)
    hi = (bodies.centers[i] + bodies.half_extent[i] / model.support_factor[:, None]).max(0)
    box = _screen(np.stack([lo, hi]), view)
    ax.set_xlim(box[:, 0].min() - 0.05, box[:, 0].max() + 0.05)
    ax.set_ylim(box[:, 1].min() - 0.05, box[:, 1].max() + 0.05)
    _frame(ax, None)
    return patches


def draw_joints(ax, bodies: Bodies, i: int = 0, *, model: Model | None = None,
                view: str = "front", labels: bool = False, color="k"):
    """Draw figure ``i``'s joint tree: a dot per joint, a line from each to its parent."""
    model = default_model() if model is None else model
    view = _check_view(view)
    pts = _screen(bodies.joints[i], view)
    for s, p in enumerate(model.segment_parent.tolist()):
        if p >= 0:
            ax.plot(pts[[p, s], 0], pts[[p, s], 1], color=color, lw=1.2)
    ax.plot(pts[:, 0], pts[:, 1], "o", color=color, ms=3)
    if labels:
        for s, name in enumerate(model.joint_names):
            if not name.startswith("r_"):
                ax.annotate(name, pts[s], xytext=(3, 3), textcoords="offset points",
                            fontsize=6)
    _frame(ax, None)


def population_figure(meshes, *, titles=None, view: str = "front", columns: int = 6,
                      inch_per_metre: float = 1.6, color=SKIN) -> Figure:
    """A figure with one shaded view per mesh, all at one scale, on a shared ground line.

    Parameters
    ----------
    meshes : sequence of Mesh
    titles : sequence of str, optional
        One per mesh (default ``#0``, ``#1``, ...).
    view : {"front", "side"}
    columns : int
    inch_per_metre : float
        Drawing scale, so figures of different calls compare.
    color : RGB triple

    Returns
    -------
    matplotlib.figure.Figure
    """
    view = _check_view(view)
    meshes = list(meshes)
    if not meshes:
        raise ValueError("meshes must hold at least one mesh")
    titles = [f"#{k}" for k in range(len(meshes))] if titles is None else list(titles)
    if len(titles) != len(meshes):
        raise ValueError(f"titles must have one entry per mesh ({len(meshes)}), got {len(titles)}")
    axis = 0 if view == "front" else 2
    half_w = max(float(np.abs(m.vertices[:, axis]).max()) for m in meshes) * 1.05
    top = max(float(m.vertices[:, 1].max()) for m in meshes) * 1.04
    columns = max(1, min(columns, len(meshes)))
    rows = -(-len(meshes) // columns)
    cell_w, cell_h = 2 * half_w * inch_per_metre, top * inch_per_metre + 0.3
    fig = Figure(figsize=(cell_w * columns, cell_h * rows), layout="constrained")
    for k, (m, title) in enumerate(zip(meshes, titles, strict=True)):
        ax = fig.add_subplot(rows, columns, k + 1)
        draw_mesh(ax, m, view=view, color=color, title=title)
        ax.set_xlim(-half_w, half_w)
        ax.set_ylim(-0.02, top)
    return fig


__all__ = ["draw_joints", "draw_mesh", "draw_metaballs", "population_figure"]
