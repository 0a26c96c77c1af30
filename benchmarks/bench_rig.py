"""Rigging benchmark: skin weights and the skinned GLB against meshing, as one JSON object.

Run with ``make bench`` or ``python benchmarks/bench_rig.py``. Every time is a median
over repeated runs on the default genome, for each shipped prototype; ratios compare numbers
from the same run.
"""

from __future__ import annotations

import json
import os
import platform

from bench_mesh import median_ms  # the benchmarks' one timer (run as a script from benchmarks/)

import humevo
from humevo.body import place
from humevo.export import mesh_bytes
from humevo.gltf_skin import skinned_glb
from humevo.mesher import mesh_bodies
from humevo.skinning import rig
from humevo.walk import walk


def main():
    genome = humevo.default_genome()
    result = {"machine": f"{platform.machine()}, {os.cpu_count()} cpus, "
                         f"python {platform.python_version()}"}
    for name in humevo.PROTOTYPES:
        result[name] = one_prototype(genome, humevo.load_model(name))
    print(json.dumps(result, indent=1))


def one_prototype(genome, model) -> dict:
    """The rig's costs for ``genome`` of ``model``, meshed as ``humevo.mesh`` meshes it for
    a user (with the model: the detailed head at its finer voxels at export)."""
    bodies = place(genome, model=model)
    out = {}
    for res, repeat in (("preview", 30), ("export", 7)):
        plain = mesh_bodies(bodies, res, model)[0]
        rigged = humevo.mesh(genome, resolution=res, model=model, rig=True)
        clip = walk(rigged.skeleton)
        mesh_ms = median_ms(lambda r=res: mesh_bodies(bodies, r, model), repeat)
        weights_ms = median_ms(lambda p=plain: rig(bodies, 0, p.vertices, model), repeat)
        out[res] = {
            "vertices": int(len(plain.vertices)),
            "mesh_ms": mesh_ms,
            "skin_weights_ms": weights_ms,
            "skin_weights_over_mesh": round(weights_ms / mesh_ms, 3),
            "mesh_rig_true_ms": median_ms(
                lambda r=res: humevo.mesh(genome, resolution=r, model=model, rig=True), repeat),
            "walk_clip_ms": median_ms(lambda m=rigged: walk(m.skeleton), repeat),
            "static_glb_ms": median_ms(lambda p=plain: mesh_bytes(p, "glb"), repeat),
            "skinned_glb_ms": median_ms(lambda m=rigged, c=clip: skinned_glb(m, [c]), repeat),
            "static_glb_bytes": len(mesh_bytes(plain, "glb")),
            "skinned_glb_bytes": len(skinned_glb(rigged, [clip])),
        }
    return out


if __name__ == "__main__":
    main()
