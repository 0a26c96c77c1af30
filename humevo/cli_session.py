"""Headless session commands for the ``humevo`` CLI: new, next, back, show, export, sheet.

`register` adds the subcommands to the parser that `humevo.cli` builds. Handlers take the
parsed arguments and return an exit code; bad input raises `CLIError` (or ``ValueError`` /
``OSError``), which `humevo.cli` prints as one line and exits with code 2. Every command
validates all of its input before it writes anything, and writes atomically.

Only the standard library is imported here; numpy, the engine, the mesher and matplotlib
are imported inside the handlers that need them, so that ``humevo --help`` starts fast.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

__all__ = ["CLIError", "register"]


class CLIError(Exception):
    """A user error on the command line: printed as ``humevo: error: ...``, exit code 2."""


# --------------------------------------------------------------------------- parsing helpers


def _int(text, option: str, *, lo: int | None = None) -> int | None:
    if text is None:
        return None
    try:
        value = int(text)
    except ValueError:
        raise CLIError(f"{option} must be an integer, got {text!r}") from None
    if lo is not None and value < lo:
        raise CLIError(f"{option} must be >= {lo}, got {value}")
    return value


def _float(text, option: str) -> float | None:
    if text is None:
        return None
    try:
        return float(text)
    except ValueError:
        raise CLIError(f"{option} must be a number, got {text!r}") from None


def _index_list(text, option: str) -> list[int]:
    """Parse ``"0,3,5"`` (spaces allowed; empty means none)."""
    if text is None:
        return []
    items = [item.strip() for item in text.replace(" ", ",").split(",") if item.strip()]
    try:
        return [int(item) for item in items]
    except ValueError:
        raise CLIError(
            f"{option} must be comma-separated figure numbers like 0,3,5, got {text!r}"
        ) from None


def _layer_weights(text) -> dict | None:
    """Parse ``"segment=2,high_level=0.5"``."""
    if text is None:
        return None
    weights = {}
    for item in text.split(","):
        name, sep, value = item.partition("=")
        if not sep:
            raise CLIError(
                f"--layer-weights must look like segment=2,high_level=0.5, got {text!r}"
            )
        weights[name.strip()] = _float(value.strip(), f"--layer-weights {name.strip()}")
    return weights


def _overrides(args) -> dict:
    """Settings given on the command line, as `Settings` field names."""
    out = {
        "population": _int(getattr(args, "population", None), "--population", lo=1),
        "deviation": _float(getattr(args, "deviation", None), "--deviation"),
        "layer_weights": _layer_weights(getattr(args, "layer_weights", None)),
        "mutation_amount": _float(getattr(args, "mutation_amount", None), "--mutation-amount"),
        "mutation_rate": _float(getattr(args, "mutation_rate", None), "--mutation-rate"),
        "crossover_points": _int(getattr(args, "crossover_points", None), "--crossover-points"),
        "elitism": getattr(args, "elitism", None),
        "guidance": _float(getattr(args, "guided", None), "--guided"),
        "oversample": _int(getattr(args, "oversample", None), "--oversample", lo=1),
    }
    return {key: value for key, value in out.items() if value is not None}


# Settings whose command-line option is not simply the field name with dashes.
_OPTION_NAMES = {"guidance": "--guided"}


def _load(path):
    from humevo.evolution import Evolution

    if not Path(path).is_file():
        raise CLIError(f"no session file at {path} (create one with `humevo new --session {path}`)")
    # Commands save explicitly, once, after every check has passed.
    return Evolution.load(path, autosave=False)


def _settings(overrides: dict, base=None):
    """Validated Settings, with engine errors turned into CLI option names."""
    from humevo.evolution import Settings

    try:
        return (base or Settings()).replace(**overrides)
    except (ValueError, TypeError) as exc:
        message = str(exc)
        for name in overrides:  # speak in option names: "--mutation-rate must be ..."
            if message.startswith(name):
                option = _OPTION_NAMES.get(name, "--" + name.replace("_", "-"))
                message = option + message[len(name):]
        raise CLIError(message) from None


def _replace_atomically(out: Path, write) -> None:
    """Write ``out`` atomically through ``write(tmp)``; a missing directory is a CLIError."""
    from humevo.atomic import replace_atomically

    directory = out.parent if str(out.parent) else Path(".")
    if not directory.is_dir():
        raise CLIError(f"directory {directory} does not exist")
    replace_atomically(out, write)


# --------------------------------------------------------------------------- commands


def cmd_new(args) -> int:
    """``humevo new``: start a session with a random initial population."""
    from humevo.evolution import Evolution

    seed = _int(args.seed, "--seed", lo=0)
    settings = _settings(_overrides(args))
    path = Path(args.session)
    if path.exists() and not args.force:
        raise CLIError(f"{path} already exists; pass --force to replace it")
    if not (path.parent if str(path.parent) else Path(".")).is_dir():
        raise CLIError(f"directory {path.parent} does not exist")
    Evolution(settings=settings, seed=seed, path=path, overwrite=True)
    print(f"{path}: generation 0, {settings.population} figures")
    return 0


def cmd_next(args) -> int:
    """``humevo next``: breed the next generation from the selected figures."""
    run = _load(args.session)
    selected = _index_list(args.select, "--select")
    rejected = _index_list(args.reject, "--reject")
    overrides = _overrides(args)
    _settings(overrides, run.settings)
    try:
        run.tell(selected, rejected, **overrides)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc)) from None
    run.save()
    rec = run.current
    print(
        f"{args.session}: generation {run.generation}, {rec.genomes.shape[0]} figures bred "
        f"from generation {rec.parent_generation} (selected {_join(rec.selected)})"
    )
    if rec.settings.guidance > 0:
        print(f"guided {rec.settings.guidance:g}: you seem to want {run.explain()}")
    return 0


def cmd_back(args) -> int:
    """``humevo back``: make an earlier generation current; the next `next` branches there."""
    run = _load(args.session)
    generation = _int(args.generation, "--generation")
    try:
        run.back(generation)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc).replace("generation must", "--generation must", 1)) from None
    run.save()
    print(f"{args.session}: generation {run.generation} is current")
    return 0


def _join(indices) -> str:
    return ",".join(str(i) for i in indices) or "-"


def show_dict(run) -> dict:
    """The ``show --json`` object for ``run``: current generation and its lineage."""
    rec = run.current
    return {
        "generation": run.generation,
        "generations": len(run.history),
        "kind": rec.kind,
        "parent_generation": rec.parent_generation,
        "selected": list(rec.selected),
        "rejected": list(rec.rejected),
        "parents": [list(p) for p in rec.parents],
        "mutated": [[int(i) for i in row.nonzero()[0]] for row in rec.mutated],
        "branches": run.children_of(run.generation),
        "settings": run.settings.to_dict(),
        "population": rec.genomes.tolist(),
        "preference": [
            {"gene": st.gene, "direction": st.direction, "preferred": st.preferred,
             "gain": st.gain, "phrase": st.phrase}
            for st in (run.explain().steers if _guided(run) else ())
        ],
    }


def _guided(run) -> bool:
    """Whether guidance is on now or steered any generation so far."""
    return run.settings.guidance > 0 or any(r.settings.guidance > 0 for r in run.history)


def cmd_show(args) -> int:
    """``humevo show``: the current generation, its settings, selection and lineage."""
    run = _load(args.session)
    info = show_dict(run)
    if args.json:
        json.dump(info, sys.stdout)
        sys.stdout.write("\n")
        return 0
    rec = run.current
    lines = [
        f"session {args.session}",
        f"generation {info['generation']} of {info['generations']} ({rec.kind}"
        + ("" if rec.parent_generation is None else f" from generation {rec.parent_generation}")
        + ")",
    ]
    if rec.kind == "bred":
        lines.append(f"selected {_join(rec.selected)}; rejected {_join(rec.rejected)}")
    if info["branches"]:
        lines.append(f"branches made from here: generations {_join(info['branches'])}")
    settings = ", ".join(
        f"{k}={v}" for k, v in run.settings.to_dict().items() if k != "layer_weights"
    )
    lines.append(f"settings: {settings}")
    lines.append(
        "layer weights: "
        + ", ".join(f"{k}={v:g}" for k, v in run.settings.layer_weights)
    )
    if _guided(run):
        lines.append(f"learned preference: {run.explain()}")
    lines.append("figure  parents  mutated genes")
    for i, (parents, row) in enumerate(zip(rec.parents, rec.mutated, strict=True)):
        lines.append(f"{i:>6}  {_join(parents):>7}  {int(row.sum()):>13}")
    print("\n".join(lines))
    return 0


def mesh_out(text) -> Path:
    """Check ``--out`` for a mesh file (suffix and folder) before any meshing starts."""
    from humevo.export import mesh_format

    out = Path(text)
    try:
        mesh_format(out)
    except ValueError as exc:
        raise CLIError(str(exc).replace("path must", "--out must", 1)) from None
    return out


def resolution_arg(text):
    """Check ``--resolution`` before any meshing starts."""
    from humevo.mesher import voxel_size

    try:
        voxel_size(text)
    except (ValueError, TypeError) as exc:
        raise CLIError(str(exc).replace("resolution must", "--resolution must", 1)) from None
    return text


def _figure(run, text) -> int:
    n = run.current.genomes.shape[0]
    index = _int(text, "--figure")
    if not 0 <= index < n:
        raise CLIError(f"--figure {index} out of range for population of {n}")
    return index


def cmd_export(args) -> int:
    """``humevo export``: mesh one figure of the current generation and write it to a file."""
    run = _load(args.session)
    index = _figure(run, args.figure)
    out = mesh_out(args.out)
    from humevo.export import export_mesh
    from humevo.mesher import mesh

    resolution = resolution_arg(args.resolution)
    figure = mesh(run.current.genomes[index], resolution=resolution)
    _replace_atomically(out, lambda tmp: export_mesh(figure, tmp))
    print(f"{out}: figure {index} of generation {run.generation}, "
          f"{len(figure.vertices)} vertices, {len(figure.faces)} faces")
    return 0


def cmd_sheet(args) -> int:
    """``humevo sheet``: a PNG contact sheet of the current generation, numbered figures."""
    run = _load(args.session)
    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise CLIError(f"--out must end in .png, got {out.name!r}")
    columns = _int(args.columns, "--columns", lo=1)
    from humevo.mesher import mesh

    meshes = mesh(run.current.genomes, resolution=resolution_arg(args.resolution))
    if not isinstance(meshes, list):
        meshes = [meshes]
    title = f"generation {run.generation}"
    _replace_atomically(
        out,
        lambda tmp: render_sheet(
            meshes, tmp, title=title, side=args.side, columns=columns,
            selected=(), dpi=args.dpi,
        ),
    )
    print(f"{out}: {len(meshes)} figures of generation {run.generation}")
    return 0


# --------------------------------------------------------------------------- rendering


def _view(vertices, faces, view: str):
    """Projected, shaded, depth-sorted triangles of a mesh for one orthographic view.

    Returns ``(polygons (F', 3, 2), shade (F',))``: screen x/y in metres and Lambert
    shading in [0, 1], back faces culled and far faces first (painter's algorithm).
    """
    import numpy as np

    v = np.asarray(vertices, dtype=np.float64)
    f = np.asarray(faces, dtype=np.intp)
    if view == "front":  # camera on +Z looking at -Z: screen x = world x
        screen, depth = v[:, [0, 1]], v[:, 2]
        toward = np.array([0.0, 0.0, 1.0])
    else:  # camera on +X looking at -X: screen x = -world z, figure faces left
        screen, depth = np.stack([-v[:, 2], v[:, 1]], axis=1), v[:, 0]
        toward = np.array([1.0, 0.0, 0.0])
    tri = v[f]
    normal = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    length = np.linalg.norm(normal, axis=1)
    keep = length > 0
    normal[keep] /= length[keep, None]
    facing = normal @ toward
    keep &= facing > 0
    # Key light above-front-left of the camera, plus ambient so no face is pure black.
    light = toward + np.array([-0.4, 0.6, 0.0]) if view == "front" else toward + np.array(
        [0.0, 0.6, 0.4]
    )
    light /= np.linalg.norm(light)
    shade = 0.25 + 0.75 * np.clip(normal @ light, 0.0, 1.0)
    order = np.argsort(depth[f].mean(axis=1)[keep], kind="stable")
    idx = np.flatnonzero(keep)[order]
    return screen[f[idx]], shade[idx]


def render_sheet(meshes, path, *, title="", side=True, columns=None, selected=(), dpi=100):
    """Render meshes to a PNG contact sheet with matplotlib (Agg), one numbered cell each.

    Parameters
    ----------
    meshes : sequence of Mesh
        Objects with ``vertices`` (V, 3) in metres (+Y up, facing +Z) and ``faces`` (F, 3).
    path : str or os.PathLike
        Output PNG file (written directly; callers wanting atomicity pass a temp name).
    title : str
        Sheet title.
    side : bool
        Draw a side view beside each front view.
    columns : int or None
        Figures per row (default up to 6).
    selected : sequence of int
        Figures to frame in colour.
    dpi : int
    """
    import matplotlib

    matplotlib.use("Agg")
    import numpy as np
    from matplotlib.collections import PolyCollection
    from matplotlib.figure import Figure

    n = len(meshes)
    columns = columns or min(max(n, 1), 6)
    rows = max(1, -(-n // columns))
    views = ("front", "side") if side else ("front",)
    # One scale for every cell (metres per inch), so sizes compare across figures.
    half_x = half_z = half_y = 0.1
    for m in meshes:
        v = np.asarray(m.vertices, dtype=np.float64)
        if len(v):
            half_x = max(half_x, float(np.abs(v[:, 0]).max()))
            half_z = max(half_z, float(np.abs(v[:, 2]).max()))
            half_y = max(half_y, float(np.ptp(v[:, 1])) / 2)
    half_x, half_y, half_z = 1.05 * half_x, 1.05 * half_y, 1.1 * half_z
    halves = {"front": half_x, "side": half_z}
    inch_per_metre = 1.8
    cell_w = sum(2 * halves[view] for view in views) * inch_per_metre
    cell_h = 2 * half_y * inch_per_metre + 0.3
    fig = Figure(figsize=(cell_w * columns, cell_h * rows + 0.4), dpi=dpi)
    grid = fig.add_gridspec(
        rows, columns * len(views), width_ratios=[halves[view] for view in views] * columns,
        left=0.01, right=0.99, bottom=0.01, top=1 - 0.4 / (cell_h * rows + 0.4),
        wspace=0.05, hspace=0.15,
    )
    if title:
        fig.suptitle(title, y=1 - 0.1 / (cell_h * rows + 0.4), va="top")
    for i, m in enumerate(meshes):
        r, c = divmod(i, columns)
        v = np.asarray(m.vertices, dtype=np.float64)
        y_mid = float((v[:, 1].max() + v[:, 1].min()) / 2) if len(v) else 0.0
        for j, view in enumerate(views):
            ax = fig.add_subplot(grid[r, c * len(views) + j])
            ax.set_aspect("equal")
            ax.set_xlim(-halves[view], halves[view])
            ax.set_ylim(y_mid - half_y, y_mid + half_y)
            ax.set_xticks([])
            ax.set_yticks([])
            for spine in ax.spines.values():
                spine.set_visible(i in selected)
                spine.set_color("tab:orange")
            if len(v):
                polys, shade = _view(v, m.faces, view)
                colours = np.empty((len(shade), 4))
                colours[:, :3] = shade[:, None] * np.array([0.85, 0.78, 0.72])
                colours[:, 3] = 1.0
                ax.add_collection(PolyCollection(
                    polys, facecolors=colours, edgecolors="none", antialiased=False
                ))
            if j == 0:
                ax.set_title(f"#{i}", loc="left", fontsize=12, fontweight="bold", pad=2)
    fig.savefig(path, format="png")


# --------------------------------------------------------------------------- registration


def _add_settings(p, *, initial: bool) -> None:
    p.add_argument("--population", metavar="N", help="figures per generation (>= 1)")
    if initial:
        p.add_argument("--deviation", metavar="D",
                       help="initial spread around the default genome, in [0, 1]")
        p.add_argument("--layer-weights", metavar="W",
                       help="per-layer deviation weights, e.g. segment=2,high_level=0.5")
    p.add_argument("--mutation-amount", metavar="A", help="Gaussian sigma of mutation")
    p.add_argument("--mutation-rate", metavar="R", help="per-gene mutation probability")
    p.add_argument("--crossover-points", metavar="K", help="parent switches (0-95)")
    p.add_argument("--elitism", action=argparse.BooleanOptionalAction, default=None,
                   help="carry selected figures over unchanged")
    p.add_argument("--guided", metavar="B",
                   help="let the learned preference model steer breeding, in [0, 1] "
                   "(0: plain GA; 1: show the figures it predicts you like best)")
    p.add_argument("--oversample", metavar="X",
                   help="with --guided, candidates bred per figure shown (default 8)")


def register(subparsers) -> None:
    """Add ``new``, ``next``, ``back``, ``show``, ``export`` and ``sheet`` to ``subparsers``.

    Parameters
    ----------
    subparsers : argparse._SubParsersAction
        From ``parser.add_subparsers()``; each command sets ``func`` to its handler.
    """
    session_help = "session file (JSON)"

    p = subparsers.add_parser("new", help="start an evolution session",
                              description="Start a session with a random initial population.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--seed", metavar="N", help="random seed (default: fresh entropy)")
    _add_settings(p, initial=True)
    p.add_argument("--force", action="store_true", help="replace an existing session file")
    p.set_defaults(func=cmd_new)

    p = subparsers.add_parser("next", help="breed the next generation",
                              description="Breed the next generation from selected figures.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--select", required=True, metavar="I,J,...",
                   help="figure numbers to breed from, e.g. 0,3,5")
    p.add_argument("--reject", metavar="I,J,...", help="figure numbers that must not mate")
    _add_settings(p, initial=False)
    p.set_defaults(func=cmd_next)

    p = subparsers.add_parser("back", help="go back to an earlier generation",
                              description="Make an earlier generation current; the next "
                              "`next` branches from it.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--generation", metavar="G",
                   help="generation index (default: parent of the current one)")
    p.set_defaults(func=cmd_back)

    p = subparsers.add_parser("show", help="show the current generation",
                              description="Show generation, settings, selection and lineage.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_show)

    p = subparsers.add_parser("export", help="export one figure as a mesh file",
                              description="Mesh one figure of the current generation.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--figure", required=True, metavar="K", help="figure number")
    p.add_argument("--out", required=True, metavar="FILE",
                   help="output file: .glb, .obj, .stl or .ply")
    p.add_argument("--resolution", default="export",
                   help="'preview', 'export' or a voxel size in metres (default: export)")
    p.set_defaults(func=cmd_export)

    p = subparsers.add_parser("sheet", help="render a contact sheet PNG",
                              description="Render the current generation, numbered, to a PNG.")
    p.add_argument("--session", required=True, metavar="S.json", help=session_help)
    p.add_argument("--out", required=True, metavar="GEN.png", help="output PNG")
    p.add_argument("--resolution", default="preview",
                   help="'preview', 'export' or a voxel size in metres (default: preview)")
    p.add_argument("--side", action=argparse.BooleanOptionalAction, default=True,
                   help="also draw each figure from the side (default: on)")
    p.add_argument("--columns", metavar="C", help="figures per row (default: up to 6)")
    p.add_argument("--dpi", type=int, default=100, help=argparse.SUPPRESS)
    p.set_defaults(func=cmd_sheet)
