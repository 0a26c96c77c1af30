"""Mesher benchmark: prints one JSON object of medians over repeated runs.

Run with ``make bench`` or ``python benchmarks/bench_mesh.py``.
"""

from __future__ import annotations

import json
import os
import platform
import statistics
import time

import numpy as np
from skimage.measure import marching_cubes

import humevo
from humevo.body import place
from humevo.field import grid_for, sample, sample_dense
from humevo.mesher import mesh_bodies


def median_ms(fn, repeat):
    fn()  # warm caches and imports
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return round(1000 * statistics.median(times), 3)


def median_cpu_ms(fn, repeat):
    """Median process CPU time: steadier than wall time while other work loads the machine."""
    fn()
    times = []
    for _ in range(repeat):
        start = time.process_time()
        fn()
        times.append(time.process_time() - start)
    return round(1000 * statistics.median(times), 3)


def main():
    default = humevo.default_genome()
    population = humevo.random_genomes(16, rng=2024)
    bodies = place(default, prototype="paper")
    grid = grid_for(bodies, 0, humevo.RESOLUTIONS["preview"])

    def naive():
        field = sample_dense(bodies, 0, grid)
        return marching_cubes(field, level=bodies.iso_level)

    ours_field = median_ms(lambda: sample(bodies, 0, grid), 30)
    naive_field = median_ms(lambda: sample_dense(bodies, 0, grid), 3)
    ours_total = median_ms(lambda: mesh_bodies(bodies, "preview"), 30)
    naive_total = median_ms(naive, 3)
    result = {
        "machine": f"{platform.machine()}, {os.cpu_count()} cpus, "
                   f"python {platform.python_version()}",
        "preview_voxel_m": humevo.RESOLUTIONS["preview"],
        "export_voxel_m": humevo.RESOLUTIONS["export"],
        "one_preview_ms": median_ms(lambda: humevo.mesh(default), 30),
        "one_preview_random_ms": median_ms(lambda: humevo.mesh(population[0]), 30),
        "population16_preview_ms": median_ms(lambda: humevo.mesh(population), 9),
        "one_export_ms": median_ms(lambda: humevo.mesh(default, resolution="export"), 7),
        "preview_faces": int(len(humevo.mesh(default).faces)),
        "export_faces": int(len(humevo.mesh(default, resolution="export").faces)),
        "grid_samples_preview": int(np.prod(grid.shape)),
        "field_ms": ours_field,
        "naive_dense_field_ms": naive_field,
        "field_speedup": round(naive_field / ours_field, 1),
        "mesh_ms": ours_total,
        "naive_dense_mesh_ms": naive_total,
        "mesh_speedup": round(naive_total / ours_total, 1),
        "targets_ms": {"one_preview": 8, "population16_preview": 100, "one_export": 150,
                       "speedup_at_least": 100},
        "prototypes": prototypes(population, default),
        "detailed_topology": topology_check(),
        "detailed_population16_preview_stages": preview_stages(population),
    }
    print(json.dumps(result, indent=1))


def prototypes(population, default) -> dict:
    """Both shipped prototypes in the same run (16 at preview and 1 at export, each in
    the rest pose and in relaxed), their ratio, and the blend graph's cost on the paper
    body."""
    from humevo.model import Model, load_designer_data, load_prototype_data

    out = {}
    for name in humevo.PROTOTYPES:
        try:
            model = humevo.load_model(name)
        except ValueError as exc:
            out[name] = {"missing": str(exc)}
            continue
        out[name] = {
            "balls": model.n_balls,
            "blend_cliques": len(model.blend_cliques),
            "population16_preview_ms": median_ms(
                lambda m=model: humevo.mesh(population, model=m), 9),
            "population16_preview_relaxed_ms": median_ms(
                lambda m=model: humevo.mesh(population, model=m, pose="relaxed"), 9),
            "one_export_ms": median_ms(
                lambda m=model: humevo.mesh(default, model=m, resolution="export"), 7),
            "one_export_relaxed_ms": median_ms(
                lambda m=model: humevo.mesh(default, model=m, resolution="export",
                                            pose="relaxed"), 7),
            "export_faces": int(len(humevo.mesh(default, model=model, resolution="export").faces)),
            # process CPU time: steadier than the wall times above on a loaded machine
            "population16_preview_cpu_ms": median_cpu_ms(
                lambda m=model: humevo.mesh(population, model=m), 9),
            "one_export_cpu_ms": median_cpu_ms(
                lambda m=model: humevo.mesh(default, model=m, resolution="export"), 7),
        }
    if "balls" in out.get("detailed", {}):
        for key in ("population16_preview_ms", "one_export_ms", "population16_preview_cpu_ms",
                    "one_export_cpu_ms"):
            out[f"detailed_over_paper_{key[:-3]}"] = round(
                out["detailed"][key] / out["paper"][key], 2)
    proto = load_prototype_data("paper")
    del proto["blend"]
    plain = Model.from_data(proto, load_designer_data("paper"))
    paper = humevo.load_model("paper")
    plain_cpu = median_cpu_ms(lambda: humevo.mesh(population, model=plain), 15)
    graph_cpu = median_cpu_ms(lambda: humevo.mesh(population, model=paper), 15)
    out["paper_population16_preview_cpu_ms"] = {"blend_graph": graph_cpu,
                                                "everything_blends": plain_cpu}
    out["paper_blend_graph_overhead_cpu"] = round(graph_cpu / plain_cpu - 1.0, 3)
    return out


def preview_stages(population, repeat: int = 5) -> dict:
    """Where the time of ``population`` (detailed, preview, rest pose) goes, stage by
    stage as `humevo.mesher.mesh_figure` runs them: process CPU ms summed over the
    figures, the smallest of ``repeat`` runs each. ``mend`` is the mender's second pass
    (after a first mesh that is not one genus-0 piece: the groups set apart, meshed
    again, specks dropped, handles cut); the time it is not spent for, the figure's
    mirror half is joined (``mirror``). ``mended`` names the figures
    that take it and the unpaired blend groups that touch in them (their neighbouring
    inside samples are what `humevo.topology.separate` sets apart)."""
    from humevo.body import _place
    from humevo.field import grid_for as grid
    from humevo.mesher import _cut_handles, _join_mirror, _march, _one_sphere, mesh_field
    from humevo.topology import clear_specks, drop_specks, merged, separated_field, thin_boxes

    model = humevo.load_model("detailed")
    h = humevo.RESOLUTIONS["preview"]
    best: dict[str, float] = {}
    mended: dict[int, list[str]] = {}
    for _ in range(repeat):
        run = dict.fromkeys(("place", "sample", "specks", "march", "one_sphere", "mirror",
                             "mend"), 0.0)
        t = time.process_time()
        bodies = _place(np.asarray(population), model)
        run["place"] += time.process_time() - t
        for i in range(len(population)):
            t = time.process_time()
            g = grid(bodies, i, h, half=bodies.symmetric)
            parts: dict = {}
            field = sample(bodies, i, g, parts)
            t1 = time.process_time()
            thin = thin_boxes(bodies, i, g)
            clear_specks(field, merged(thin), bodies.iso_level)
            t2 = time.process_time()
            v, f, n = _march(field, g, bodies.iso_level, bodies.symmetric)
            t3 = time.process_time()
            ok = _one_sphere(v, f, bodies.symmetric)
            t4 = time.process_time()
            if ok:
                _join_mirror(v, f, n)
            else:  # mesh_figure's second pass
                again = separated_field(bodies, field, parts)
                m = mesh_field(again, g, bodies.iso_level, mirror=bodies.symmetric)
                v, f, n = drop_specks(m.vertices, m.faces, m.normals)
                handles = (2 - (len(v) - len(f) // 2)) // 2
                if handles > 0:
                    _cut_handles(bodies, again, thin, parts, g, (v, f, n), handles)
                if i not in mended:
                    mended[i] = _touching(bodies, model, field, parts)
            t5 = time.process_time()
            for key, dt in (("sample", t1 - t), ("specks", t2 - t1), ("march", t3 - t2),
                            ("one_sphere", t4 - t3)):
                run[key] += dt
            run["mirror" if ok else "mend"] += t5 - t4
        for key, dt in run.items():
            best[key] = min(best.get(key, np.inf), dt)
    out = {f"{key}_cpu_ms": round(1000 * dt, 2) for key, dt in best.items()}
    out["mended"] = {str(i): pairs for i, pairs in sorted(mended.items())}
    return out


def _touching(bodies, model, field, parts) -> list[str]:
    """The pairs of unpaired blend groups whose inside samples touch in a figure's
    ``field`` (the samples the mender sets apart, and their neighbours' groups)."""
    from humevo.field import _far_matrix
    from humevo.topology import dominant_groups, separated_field

    far = _far_matrix(bodies.cliques)
    label = dominant_groups(parts, field.shape)
    apart = np.argwhere(separated_field(bodies, field, parts) < field - 1e-4)
    inside = field > bodies.iso_level
    names = model.group_names
    pairs = set()
    for x, y, z in apart.tolist():
        box = (slice(x - 1, x + 2), slice(y - 1, y + 2), slice(z - 1, z + 2))
        for g in np.unique(label[box][inside[box]]).tolist():
            if g >= 0 and far[label[x, y, z], g]:
                pairs.add(" / ".join(sorted((names[label[x, y, z]], names[g]))))
    return sorted(pairs)


def topology_check(n: int = 25, seed: int = 0) -> dict:
    """``n`` random detailed figures a pose at preview, one at a time: how many are not one
    closed genus-0 piece, and the median and largest time of one figure (the largest is a
    figure the mesher had to mend: re-meshed with groups apart, handles cut)."""
    model = humevo.load_model("detailed")
    genomes = humevo.random_genomes(n, rng=seed)
    humevo.mesh(genomes[0], model=model)  # warm caches and imports
    out = {}
    for pose in humevo.POSES:
        times, bad = [], 0
        for g in genomes:
            start = time.perf_counter()
            m = humevo.mesh(g, model=model, pose=pose)
            times.append(time.perf_counter() - start)
            tm = m.to_trimesh()
            bad += not (tm.is_watertight and tm.euler_number == 2
                        and len(tm.split(only_watertight=False)) == 1)
        out[pose] = {"figures": n, "not_one_genus0_piece": bad,
                     "median_ms": round(1000 * statistics.median(times), 2),
                     "max_ms": round(1000 * max(times), 2)}
    return out


if __name__ == "__main__":
    main()
