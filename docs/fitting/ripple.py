"""Measure the ripple (horizontal banding) of a body's surface along the trunk and legs.

Run::

    python docs/fitting/ripple.py [heavy | weight=1.0 ...] [--pose a-pose] [--resolution export]
    python docs/fitting/ripple.py --base PATH/TO/base.obj

A stack of metaballs along a limb or the trunk sums to a surface that swells over each ball
and dips between neighbours; shaded, those undulations read as horizontal bands. For each
region (the trunk, the left thigh, the left calf: a fixed band of stature) the surface is
cut by horizontal planes every 4 mm. On each cut the loop nearest the region's axis gives
its support function h(theta) = max over the loop of (x cos theta + z sin theta) in 12
directions. Along the height y, h minus its Gaussian-smoothed trend (sigma 30 mm, so the
body's own taper stays in the trend) is the undulation. Per region it prints the RMS of the
undulation (mm, mean over the directions), the direction with the largest RMS, the largest
undulation (mm) and the RMS slope of the undulation (degrees; what shading shows).

Words such as ``heavy`` or ``female`` set that high-level gene to its end; ``gene=value``
sets any gene (``humevo genes`` lists them). ``--base`` measures MakeHuman's CC0 base mesh
(makehumancommunity/makehuman, makehuman/data/3dobjs/base.obj; Data Collection AB,
J. Palmius and J. Hauquier), scaled to 1.75 m; its flat facets add ripple of their own, so
it is a comparison, not a target.
"""

from __future__ import annotations

import json
import sys

import numpy as np

import humevo

#: Region name -> ((lowest, highest) fraction of stature, x of the region's axis in metres).
REGIONS = {"trunk": ((0.53, 0.72), 0.0), "thigh": ((0.30, 0.45), 0.09),
           "calf": ((0.08, 0.26), 0.09)}
STEP = 0.004  # metres between cuts
SIGMA = 0.030  # metres, the trend's Gaussian
EDGE = 8  # cuts left out at each end, where the trend is one-sided
ANGLES = np.radians(np.arange(0.0, 360.0, 30.0))
#: Words for the high-level genes' ends.
ENDS = {"female": ("gender", 0.0), "male": ("gender", 1.0), "thin": ("weight", 0.0),
        "heavy": ("weight", 1.0), "young": ("age", 0.0), "old": ("age", 1.0),
        "weak": ("muscle", 0.0), "strong": ("muscle", 1.0), "short": ("height", 0.0),
        "tall": ("height", 1.0)}


def cut_loops(vertices, faces, y):
    """Loops of the surface cut by the plane at height ``y``.

    Parameters
    ----------
    vertices : ndarray of shape (V, 3)
    faces : ndarray of shape (F, 3)
    y : float

    Returns
    -------
    list of ndarray of shape (M, 2)
        The (x, z) points of each connected piece of the cut (one point per cut edge).
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    above = vertices[:, 1] > y
    tri = faces[above[faces].sum(axis=1) % 3 != 0]  # triangles the plane crosses
    if len(tri) == 0:
        return []
    edges = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    crossed = above[edges[:, 0]] != above[edges[:, 1]]
    keys = np.sort(edges, axis=1)
    uniq, index = np.unique(keys[crossed], axis=0, return_inverse=True)
    # Each crossing triangle has two crossed edges; it joins them in the loop.
    per_tri = np.full((3 * len(tri),), -1)
    per_tri[np.flatnonzero(crossed)] = index.ravel()
    per_tri = per_tri.reshape(3, len(tri)).T
    pair = np.sort(per_tri, axis=1)[:, 1:]
    n = len(uniq)
    graph = coo_matrix((np.ones(len(pair)), (pair[:, 0], pair[:, 1])), shape=(n, n))
    count, label = connected_components(graph, directed=False)
    a, b = vertices[uniq[:, 0]], vertices[uniq[:, 1]]
    t = (y - a[:, 1]) / (b[:, 1] - a[:, 1])
    points = (a + t[:, None] * (b - a))[:, [0, 2]]
    return [points[label == k] for k in range(count)]


def _smooth(h, sigma):
    """Gaussian smoothing of a 1-D array, ends padded with their own value."""
    half = int(4 * sigma + 0.5)
    k = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    padded = np.concatenate([np.full(half, h[0]), h, np.full(half, h[-1])])
    return np.convolve(padded, k / k.sum(), mode="valid")


def support_profile(vertices, faces, y0, y1, x_axis):
    """Support function of the loop nearest ``x_axis`` on cuts from ``y0`` to ``y1``.

    Returns
    -------
    ys : ndarray of shape (C,)
    h : ndarray of shape (C, 12)
        Metres; NaN where a cut found no loop.
    """
    ys = np.arange(y0, y1, STEP)
    dirs = np.stack([np.cos(ANGLES), np.sin(ANGLES)], axis=1)
    h = np.full((len(ys), len(ANGLES)), np.nan)
    for row, y in enumerate(ys):
        loops = cut_loops(vertices, faces, y)
        if loops:
            loop = min(loops, key=lambda p: abs(p[:, 0].mean() - x_axis))
            h[row] = (loop @ dirs.T).max(axis=0)
    return ys, h


def ripple(vertices, faces):
    """Undulation of the trunk, left thigh and left calf of a standing body.

    Parameters
    ----------
    vertices : ndarray of shape (V, 3)
        Metres, +Y up, feet near y = 0, the figure's left at +X.
    faces : ndarray of shape (F, 3)

    Returns
    -------
    dict
        Region name -> ``rms_mm`` (mean over directions), ``worst_dir_deg``,
        ``worst_rms_mm``, ``max_mm`` and ``slope_deg``.
    """
    vertices = np.asarray(vertices, dtype=float)
    faces = np.asarray(faces, dtype=np.int64)
    if vertices.ndim != 2 or vertices.shape[1] != 3:
        raise ValueError(f"vertices must have shape (V, 3), got {vertices.shape}")
    if faces.ndim != 2 or faces.shape[1] != 3:
        raise ValueError(f"faces must have shape (F, 3), got {faces.shape}")
    bottom = vertices[:, 1].min()
    stature = vertices[:, 1].max() - bottom
    out = {}
    for name, ((f0, f1), x_axis) in REGIONS.items():
        ys, h = support_profile(vertices, faces, bottom + f0 * stature,
                                bottom + f1 * stature, x_axis)
        found = np.isfinite(h[:, 0])
        if found.sum() < 2 * EDGE + 2:
            raise ValueError(f"the surface has no {name} to cut between "
                             f"{f0:.2f} and {f1:.2f} of its height")
        rms, top, slope = [], [], []
        for k in range(len(ANGLES)):
            hk = np.interp(ys, ys[found], h[found, k])
            r = (hk - _smooth(hk, SIGMA / STEP))[EDGE:-EDGE]
            rms.append(np.sqrt(np.mean(r ** 2)) * 1e3)
            top.append(np.abs(r).max() * 1e3)
            slope.append(np.degrees(np.sqrt(np.mean(np.arctan(np.gradient(r, STEP)) ** 2))))
        worst = int(np.argmax(rms))
        out[name] = {"rms_mm": round(float(np.mean(rms)), 2),
                     "worst_dir_deg": int(round(np.degrees(ANGLES[worst]))),
                     "worst_rms_mm": round(float(rms[worst]), 2),
                     "max_mm": round(float(max(top)), 2),
                     "slope_deg": round(float(np.mean(slope)), 2)}
    return out


def figure_ripple(genes=None, *, model=None, pose="a-pose", resolution="export"):
    """:func:`ripple` of one figure of a model (default: the detailed prototype).

    Parameters
    ----------
    genes : mapping of gene name to allele, optional
        Genes not named stay at 0.5.
    model : humevo.Model, optional
    pose, resolution : str
        As for :func:`humevo.mesh`.
    """
    model = humevo.load_model("detailed") if model is None else model
    genome = humevo.genome_from_mapping(dict(genes or {}))
    m = humevo.mesh(genome, model=model, resolution=resolution, pose=pose)
    return ripple(m.vertices, m.faces)


def parse_genes(words):
    """Gene mapping from command-line words: an end word (``heavy``) or ``gene=value``."""
    genes = {}
    for word in words:
        if "=" in word:
            name, _, value = word.partition("=")
            try:
                genes[name] = float(value)
            except ValueError:
                raise ValueError(f"gene {name!r} needs a number in [0, 1], got {value!r}") \
                    from None
        elif word in ENDS:
            name, value = ENDS[word]
            genes[name] = value
        else:
            raise ValueError(f"expected gene=value or one of {', '.join(ENDS)}, got {word!r}")
    humevo.genome_from_mapping(genes)  # unknown names and alleles out of range fail here
    return genes


def main(argv):
    args = list(argv[1:])
    options = {"--pose": "a-pose", "--resolution": "export", "--base": None}
    words = []
    while args:
        word = args.pop(0)
        if word in options:
            if not args:
                print(f"ripple.py: {word} needs a value", file=sys.stderr)
                return 2
            options[word] = args.pop(0)
        else:
            words.append(word)
    try:
        if options["--base"] is not None:
            sys.path.insert(0, __file__.rsplit("/", 1)[0])
            from base_mesh import body_and_joints

            verts, quads, _ = body_and_joints(options["--base"])
            faces = np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
            print(json.dumps({"makehuman_base_mesh": ripple(verts, faces)}))
            return 0
        genes = parse_genes(words)
        result = figure_ripple(genes, pose=options["--pose"], resolution=options["--resolution"])
    except (ValueError, TypeError, OSError) as err:
        print(f"ripple.py: {err}", file=sys.stderr)
        return 2
    print(json.dumps({"genes": genes, **result}))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
