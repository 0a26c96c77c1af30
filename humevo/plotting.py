"""Every matplotlib drawing of humevo: shaded meshes, metaballs, the joint tree, sheets.

`shaded_triangles` is the one orthographic projection with Lambert shading that all mesh
drawings use; `population_figure` lays out a generation at one scale (the CLI's contact
sheet is one). Every function draws onto an ``Axes`` the caller owns, or returns a new
``matplotlib.figure.Figure`` (no pyplot, so it works headless).
"""

from __future__ import annotations

import numpy as np
from matplotlib.collections import PolyCollection
from matplotlib.figure import Figure
from matplotlib.patches import Ellipse

from .body import Bodies
from .model import Model, default_model
from .validation import check_array, check_choice, check_indices, check_int

#: Skin colour of every drawn body (RGB in [0, 1]).
SKIN = np.array([0.85, 0.78, 0.72])
VIEWS = ("front", "side")
#: Colour of the frame around a selected figure.
SELECTED = "tab:orange"


def shaded_triangles(vertices, faces, *, view: str = "front",
                     normals=None) -> tuple[np.ndarray, np.ndarray]:
    """Projected, shaded, depth-sorted triangles of a mesh for one orthographic view.

    Parameters
    ----------
    vertices : ndarray of shape (V, 3)
        Metres, +Y up, the figure facing +Z.
    faces : ndarray of shape (F, 3)
    view : {"front", "side"}
        ``"front"``: camera on +Z (screen x = world x); ``"side"``: camera on +X
        (screen x = -world z, the figure faces left).
    normals : ndarray of shape (V, 3), optional
        Unit vertex normals (a :class:`~humevo.mesher.Mesh`'s, from the field's gradient).
        Given, each triangle is shaded by the mean of its corners' normals, so the picture
        is smooth as in the browser, without the voxel terraces that the triangles' own
        normals show; culling still uses the triangles' own normals.

    Returns
    -------
    polygons : ndarray of shape (F', 3, 2)
        Screen x/y of the front-facing triangles in metres, far ones first (painter's
        algorithm).
    shade : ndarray of shape (F',)
        Lambert shading in [0.25, 1] (a key light above the camera, plus ambient).
    """
    view = _check_view(view)
    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.intp)
    screen, depth = _screen(v, view), (v[:, 2] if view == "front" else v[:, 0])
    toward = np.array([0.0, 0.0, 1.0]) if view == "front" else np.array([1.0, 0.0, 0.0])
    tri = v[f]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    keep = length > 0
    normal[keep] /= length[keep, None]
    keep &= normal @ toward > 0  # back faces culled
    # Key light above-front-left of the camera, plus ambient so no face is pure black.
    light = toward + (np.array([-0.4, 0.6, 0.0]) if view == "front" else np.array([0.0, 0.6, 0.4]))
    light /= np.linalg.norm(light)
    if normals is not None:
        smooth = check_array(normals, "normals", v.shape)[f].sum(axis=1)
        norm = np.linalg.norm(smooth, axis=1)
        ok = norm > 0
        normal[ok] = smooth[ok] / norm[ok, None]
    shade = 0.25 + 0.75 * np.clip(normal @ light, 0.0, 1.0)
    order = np.argsort(depth[f].mean(axis=1)[keep], kind="stable")
    idx = np.flatnonzero(keep)[order]
    return screen[f[idx]], shade[idx]


def _check_view(view: str) -> str:
    return check_choice(view, "view", VIEWS)


def _screen(points: np.ndarray, view: str) -> np.ndarray:
    """World points (..., 3) to screen (..., 2) as `shaded_triangles` projects them."""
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
    polys, shade = shaded_triangles(mesh.vertices, mesh.faces, view=view,
                                    normals=getattr(mesh, "normals", None))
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


def population_figure(meshes, *, titles=None, view="front", columns: int = 6,
                      inch_per_metre: float = 1.6, color=SKIN, selected=(),
                      title: str | None = None) -> Figure:
    """A figure with shaded views of every mesh, all at one scale, on a shared ground line.

    Parameters
    ----------
    meshes : sequence of Mesh
    titles : sequence of str, optional
        One per mesh (default ``#0``, ``#1``, ...), over its first view.
    view : {"front", "side"} or sequence of them
        The views drawn side by side for each mesh (the contact sheet of ``humevo sheet``
        uses ``("front", "side")``).
    columns : int
        Meshes per row, >= 1.
    inch_per_metre : float
        Drawing scale, so figures of different calls compare.
    color : RGB triple
    selected : sequence of int
        Meshes framed in `SELECTED` colour.
    title : str, optional
        Title over the whole figure.

    Returns
    -------
    matplotlib.figure.Figure
    """
    views = (view,) if isinstance(view, str) else tuple(view)
    if not views:
        raise ValueError("view must name at least one of 'front', 'side'")
    views = tuple(_check_view(v) for v in views)
    meshes = list(meshes)
    if not meshes:
        raise ValueError("meshes must hold at least one mesh")
    titles = [f"#{k}" for k in range(len(meshes))] if titles is None else list(titles)
    if len(titles) != len(meshes):
        raise ValueError(f"titles must have one entry per mesh ({len(meshes)}), got {len(titles)}")
    selected = set(check_indices(selected, "selected", len(meshes)))
    columns = min(check_int(columns, "columns", lo=1), len(meshes))
    half = {
        v: max(float(np.abs(m.vertices[:, 0 if v == "front" else 2]).max()) for m in meshes)
        * 1.05
        for v in views
    }
    top = max(float(m.vertices[:, 1].max()) for m in meshes) * 1.04
    rows = -(-len(meshes) // columns)
    cell_w = sum(2 * half[v] for v in views) * inch_per_metre
    cell_h = top * inch_per_metre + 0.3
    fig = Figure(figsize=(cell_w * columns, cell_h * rows + (0.4 if title else 0.0)),
                 layout="constrained")
    grid = fig.add_gridspec(rows, columns * len(views),
                            width_ratios=[half[v] for v in views] * columns)
    for k, (m, name) in enumerate(zip(meshes, titles, strict=True)):
        r, c = divmod(k, columns)
        for j, v in enumerate(views):
            ax = fig.add_subplot(grid[r, c * len(views) + j])
            draw_mesh(ax, m, view=v, color=color, title=name if j == 0 else None)
            ax.set_xlim(-half[v], half[v])
            ax.set_ylim(-0.02, top)
            if k in selected:
                for spine in ax.spines.values():
                    spine.set_visible(True)
                    spine.set_color(SELECTED)
    if title:
        fig.suptitle(title)
    return fig


def draw_skeleton(ax, skeleton, world_from_joint=None, *, view: str = "front", color="k"):
    """Draw a rig's skeleton: a dot per joint, a bone from each to its parent.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    skeleton : humevo.skinning.Skeleton
        E.g. ``mesh(..., rig=True).skeleton``.
    world_from_joint : ndarray of shape (J, 4, 4), optional
        A pose of it (``skeleton.posed(...)``, a walk frame); the bind pose by default.
    view : {"front", "side"}
    color : matplotlib colour
    """
    world = skeleton.world_from_joint() if world_from_joint is None else world_from_joint
    pts = _screen(np.asarray(world)[:, :3, 3], _check_view(view))
    for j, p in enumerate(skeleton.parents.tolist()):
        if p >= 0:
            ax.plot(pts[[p, j], 0], pts[[p, j], 1], color=color, lw=1.5)
    ax.plot(pts[:, 0], pts[:, 1], "o", color=color, ms=3.5)


def draw_skin_weights(ax, mesh, joint: str, *, view: str = "front", cmap: str = "viridis",
                      size: float = 1.5, title: str | None = None):
    """Draw one joint's skin weight at every vertex of a rigged mesh facing the camera.

    Parameters
    ----------
    ax : matplotlib.axes.Axes
    mesh : Mesh
        Made with ``rig=True``.
    joint : str
        A joint name of ``mesh.skeleton``.
    view : {"front", "side"}
    cmap : str
        Colour map from weight 0 to weight 1.
    size : float
        Marker size in points squared.
    title : str, optional

    Returns
    -------
    PathCollection
        For a colour bar.
    """
    view = _check_view(view)
    if not getattr(mesh, "rigged", False):
        raise ValueError("mesh must be rigged (mesh(..., rig=True)) to draw its skin weights")
    j = mesh.skeleton.index(joint)
    weight = np.where(mesh.joints == j, mesh.weights, 0.0).sum(axis=1)
    axis = 2 if view == "front" else 0
    facing = mesh.normals[:, axis] > 0.0
    order = np.argsort(mesh.vertices[facing, axis], kind="stable")  # far ones first
    pts = _screen(np.asarray(mesh.vertices[facing][order], dtype=float), view)
    coll = ax.scatter(pts[:, 0], pts[:, 1], c=weight[facing][order], s=size, cmap=cmap,
                      vmin=0.0, vmax=1.0, linewidths=0)
    _frame(ax, title)
    return coll


__all__ = [
    "SKIN",
    "VIEWS",
    "draw_joints",
    "draw_mesh",
    "draw_metaballs",
    "draw_skeleton",
    "draw_skin_weights",
    "population_figure",
    "shaded_triangles",
]
