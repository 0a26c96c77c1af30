"""Regenerate the README picture: ``python docs/make_figures.py`` writes docs/bodies.png.

Top row: the detailed prototype's default body front and side in the a-pose, close-ups
of its head, hand (seen from above, rest pose) and foot, and the paper's 35-ball
prototype beside it. Bottom row: the detailed body with single high-level genes at an
extreme.
"""

from pathlib import Path
from types import SimpleNamespace

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import humevo  # noqa: E402
from humevo.plotting import draw_mesh  # noqa: E402

#: The bodies of the bottom row, left to right (genes not named stay at 0.5).
BODIES = {
    "female": {"gender": 0.0},
    "male": {"gender": 1.0},
    "heavy": {"weight": 1.0},
    "thin": {"weight": 0.0},
    "young": {"age": 0.0},
    "old": {"age": 1.0},
    "strong": {"muscle": 1.0},
    "weak": {"muscle": 0.0},
    "tall": {"height": 1.0},
    "short": {"height": 0.0},
}


def turned(mesh, rotation):
    """The mesh turned by a 3x3 rotation (for views draw_mesh does not offer), normals too."""
    r = np.asarray(rotation).T
    return SimpleNamespace(vertices=np.asarray(mesh.vertices) @ r, faces=mesh.faces,
                           normals=np.asarray(mesh.normals) @ r)


def zoom(ax, centre, half):
    ax.set_xlim(centre[0] - half, centre[0] + half)
    ax.set_ylim(centre[1] - half, centre[1] + half)


def main():
    detailed, paper = humevo.load_model("detailed"), humevo.load_model("paper")
    default = humevo.default_genome()
    body = humevo.mesh(default, model=detailed, resolution="export")
    posed = humevo.mesh(default, model=detailed, resolution="export", pose="a-pose")
    placed = humevo.place(default, model=detailed)
    joint = dict(zip(detailed.segment_names, placed.joints[0], strict=True))
    head, wrist, ankle = joint["head"], joint["l_hand"], joint["l_foot"]

    fig = plt.figure(figsize=(17, 8.4))
    top = fig.add_gridspec(1, 7, left=0.01, right=0.99, top=0.96, bottom=0.5,
                           width_ratios=[1.5, 0.6, 0.9, 0.9, 0.9, 1.5, 0.6])
    ax = fig.add_subplot(top[0])
    draw_mesh(ax, posed, title=f"detailed: {detailed.n_balls} balls")
    draw_mesh(fig.add_subplot(top[1]), posed, view="side", title="side")
    ax = fig.add_subplot(top[2])
    draw_mesh(ax, turned(body, [[0.8, 0, -0.6], [0, 1, 0], [0.6, 0, 0.8]]), title="head")
    c = np.array([[0.8, 0, -0.6], [0, 1, 0], [0.6, 0, 0.8]]) @ head
    zoom(ax, (c[0], c[1] + 0.05), 0.13)
    ax = fig.add_subplot(top[3])
    above = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]  # camera above, figure's front down the page
    draw_mesh(ax, turned(body, above), title="left hand from above")
    c = np.asarray(above) @ wrist
    zoom(ax, (c[0] + 0.1, c[1]), 0.13)
    ax = fig.add_subplot(top[4])
    draw_mesh(ax, body, view="side", title="left foot")
    zoom(ax, (-ankle[2] - 0.06, 0.06), 0.15)
    old = humevo.mesh(default, model=paper, resolution="export", pose="a-pose")
    draw_mesh(fig.add_subplot(top[5]), old, title=f"paper: {paper.n_balls} balls")
    draw_mesh(fig.add_subplot(top[6]), old, view="side", title="side")

    bottom = fig.add_gridspec(1, len(BODIES), left=0.01, right=0.99, top=0.46, bottom=0.01)
    genomes = [humevo.genome_from_mapping(genes) for genes in BODIES.values()]
    extremes = humevo.mesh(genomes, model=detailed, resolution=0.008, pose="a-pose")
    for k, (name, m) in enumerate(zip(BODIES, extremes, strict=True)):
        ax = fig.add_subplot(bottom[k])
        draw_mesh(ax, m, title=name)
    for ax in fig.axes[len(fig.axes) - len(BODIES):]:  # one scale for the extremes
        ax.set_xlim(-0.75, 0.75)
        ax.set_ylim(-0.05, 2.05)
    out = Path(__file__).with_name("bodies.png")
    save_supersampled(fig, out, dpi=80)
    print(out)


def save_supersampled(fig, path, *, dpi, factor=3):
    """Save ``fig`` drawn at ``factor`` times ``dpi`` and reduced (Lanczos) to ``dpi``.

    draw_mesh fills triangles without antialiasing; at the picture's scale the 3 mm head's
    triangles are about a pixel, and unsmoothed fills of them leave unpainted specks.
    """
    import io

    from PIL import Image

    buf = io.BytesIO()
    fig.savefig(buf, dpi=dpi * factor, format="png")
    buf.seek(0)
    big = Image.open(buf).convert("RGB")
    size = (round(big.width / factor), round(big.height / factor))
    big.resize(size, Image.LANCZOS).save(path)


if __name__ == "__main__":
    main()
