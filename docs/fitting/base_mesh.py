"""Read MakeHuman's base mesh and turn its arms into humevo's rest pose.

Run::

    python docs/fitting/base_mesh.py PATH/TO/base.obj posed.npz

``base.obj`` is MakeHuman's CC0 base mesh (makehuman/data/3dobjs/base.obj in the
makehumancommunity/makehuman repository; Data Collection AB, J. Palmius and J. Hauquier,
released CC0). Only its ``body`` group is kept; its ``joint-*`` helper groups give the
joint centres. The mesh is scaled to a stature of 1.75 m with the feet on y = 0, and its
arms are turned about the shoulder, elbow and wrist from the mesh's A-pose to the paper's
rest pose (arms along +-X, palms down), the upper arms and forearms lengthened by
``span_scale`` (1.09) and the hands kept at their own length: the arm span is then about
1.01 statures. (The fits made before ``hand_length.py`` lengthened the hands by 1.09 too,
an arm span of 1.03.) Writes ``P`` (posed vertices), ``F`` (quads), ``P0`` (the vertices
before posing) and ``J_<name>`` (posed joint centres) to an ``.npz``.
"""

from __future__ import annotations

import sys

import numpy as np

STATURE = 1.75


def load_obj(path):
    """Vertices (V, 3) and the face lists of each ``g`` group of a Wavefront OBJ."""
    verts, groups, group = [], {}, None
    with open(path, encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                verts.append([float(t) for t in line.split()[1:4]])
            elif line.startswith("g "):
                group = line.split()[1]
                groups.setdefault(group, [])
            elif line.startswith("f "):
                groups[group].append([int(t.split("/")[0]) - 1 for t in line.split()[1:]])
    return np.array(verts), groups


def body_and_joints(path):
    """The ``body`` group's vertices and quads in metres and the joint helper centres."""
    verts, groups = load_obj(path)
    faces = np.array(groups["body"])
    used = np.unique(faces)
    remap = -np.ones(len(verts), int)
    remap[used] = np.arange(len(used))
    joints = {name[6:]: verts[np.unique(np.array(f))].mean(axis=0)
              for name, f in groups.items() if name.startswith("joint-")}
    lo, hi = verts[used, 1].min(), verts[used, 1].max()
    scale = STATURE / (hi - lo)

    def to_m(p):
        return (p - np.array([0.0, lo, 0.0])) * scale

    return to_m(verts[used]), remap[faces], {k: to_m(v) for k, v in joints.items()}


def _unit(v):
    return v / np.linalg.norm(v)


def _frame(x_to, z_hint):
    """Rows: an orthonormal frame whose x is ``x_to`` and whose z is nearest ``z_hint``."""
    x = _unit(x_to)
    z = _unit(z_hint - x * (z_hint @ x))
    return np.stack([x, np.cross(z, x), z])


def _smooth(t):
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3 - 2 * t)


def _segment_distance(p, a, b):
    ab = b - a
    t = np.clip(((p - a) @ ab) / (ab @ ab), 0.0, 1.0)
    return np.linalg.norm(p - a - np.outer(t, ab), axis=1)


def rest_pose(verts, joints, span_scale=1.09, hand_scale=1.0):
    """Arms along +-X, palms down, upper arms and forearms lengthened by ``span_scale``
    and hands by ``hand_scale``; the rest stays.

    Returns
    -------
    verts : ndarray (V, 3)
    joints : dict of name -> (3,) with the arm, hand and finger joints moved
    """
    verts, out = verts.copy(), dict(joints)
    for side, sign in (("l", 1.0), ("r", -1.0)):
        sh, el, wr = joints[f"{side}-shoulder"], joints[f"{side}-elbow"], joints[f"{side}-hand"]
        mid, index, little = (joints[f"{side}-finger-{k}-1"] for k in (3, 2, 5))
        upper, fore, hand = el - sh, wr - el, mid - wr
        across = index - little  # little -> index finger: forward (+Z) in the rest pose
        target = np.stack([[sign, 0.0, 0.0], np.cross([0.0, 0.0, 1.0], [sign, 0.0, 0.0]),
                           [0.0, 0.0, 1.0]]).T

        r_upper = target @ _frame(upper, fore - upper * (fore @ upper) / (upper @ upper))
        r_fore, r_hand = target @ _frame(fore, across), target @ _frame(hand, across)
        el2 = sh + np.array([sign, 0, 0]) * np.linalg.norm(upper) * span_scale
        wr2 = el2 + np.array([sign, 0, 0]) * np.linalg.norm(fore) * span_scale
        arm_bones = np.minimum.reduce([
            _segment_distance(verts, sh, el), _segment_distance(verts, el, wr),
            _segment_distance(verts, wr, joints[f"{side}-finger-3-4"])])
        others = np.minimum.reduce([
            _segment_distance(verts, joints["pelvis"], joints["neck"]),
            _segment_distance(verts, joints["neck"], joints["head-2"]),
            _segment_distance(verts, joints[f"{side}-clavicle"], sh * np.array([0.75, 1, 1])),
            _segment_distance(verts, joints[f"{side}-upper-leg"], joints[f"{side}-knee"]),
            _segment_distance(verts, joints["pelvis"], joints[f"{side}-upper-leg"])])
        arm = (arm_bones < others) & (verts[:, 0] * sign > 0)
        w_arm = _smooth((((verts - sh) @ upper) / (upper @ upper) + 0.1) / 0.3) * arm
        w_fore = _smooth((((verts - el) @ fore) / (fore @ fore) + 0.08) / 0.16)
        w_hand = _smooth((((verts - wr) @ hand) / (hand @ hand) + 0.05) / 0.1)
        weights = (w_arm * (1 - w_fore), w_arm * w_fore * (1 - w_hand), w_arm * w_fore * w_hand)
        moved = (1 - w_arm)[:, None] * verts
        for w, (rot, at, to, k) in zip(weights, ((r_upper, sh, sh, span_scale),
                                                 (r_fore, el, el2, span_scale),
                                                 (r_hand, wr, wr2, hand_scale)), strict=True):
            local = (verts - at) @ rot.T
            local[:, 0] *= k
            moved += w[:, None] * (local + to)
        verts = np.where(arm[:, None], moved, verts)
        for name in joints:
            if name.startswith((f"{side}-finger", f"{side}-hand")):
                local = (joints[name] - wr) @ r_hand.T
                local[0] *= hand_scale
                out[name] = local + wr2
        out[f"{side}-elbow"], out[f"{side}-hand"] = el2, wr2
    return verts, out


def main(argv):
    if len(argv) != 3:
        print("usage: base_mesh.py BASE.obj OUT.npz", file=sys.stderr)
        return 2
    verts, faces, joints = body_and_joints(argv[1])
    posed, posed_joints = rest_pose(verts, joints)
    span = posed[:, 0].max() - posed[:, 0].min()
    print(f"stature {posed[:, 1].max():.3f} m, arm span / stature {span / posed[:, 1].max():.3f}")
    np.savez(argv[2], P=posed, F=faces, P0=verts,
             **{"J_" + k: v for k, v in posed_joints.items()})
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
