"""Benchmark of the preference model (issue 6): fit time, and guided versus plain GA.

Prints one JSON object:

- ``fit_ms``: median time of `humevo.preference.fit` on 50 generations of 12 figures
  (3 selected, 2 rejected each: 2,050 pairs, 96 genes; budget well under 100 ms);
- ``tell_guided_ms``: one guided `Evolution.tell` after 50 generations (fit, breed 8x, pick);
- ``comparison``: for each noise level, the median number of generations a simulated user
  (`humevo.simulated`) needs before a shown figure comes within ``within`` metres of a
  hidden target body, plain GA versus guided, over several targets and seeds. Both arms
  show the same number of figures per generation (12); runs that never arrive count as
  ``max_generations + 1``. Per row also the ratio guided/plain of each target's median
  over seeds (its median and worst over targets), the worst single-run ratio and the
  number of runs where guided took longer.

Run: ``OMP_NUM_THREADS=1 .venv/bin/python benchmarks/bench_preference.py [--targets 6
--seeds 4 --jobs 2]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import statistics
import time

import numpy as np

from humevo import preference
from humevo.evolution import Evolution, Settings
from humevo.simulated import SimulatedUser, generations_to_target, random_target


def bench_fit(repeat: int) -> tuple[float, float]:
    rng = np.random.default_rng(0)
    run = Evolution(Settings(population=12, guidance=0.5), seed=0)
    choices = []
    for _ in range(50):
        pop = run.ask()
        order = rng.permutation(12)
        sel, rej = order[:3].tolist(), order[-2:].tolist()
        choices.append((pop, sel, rej))
        run.tell(sel, rej)
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        preference.fit(choices)
        times.append(time.perf_counter() - start)
    tells = []
    for _ in range(repeat):
        start = time.perf_counter()
        run.tell([0, 1, 2], [10, 11])
        tells.append(time.perf_counter() - start)
        run.back()
    return 1e3 * statistics.median(times), 1e3 * statistics.median(tells)


def _run(job) -> list[float]:
    t, seed, noise, guidance, within, max_generations, population = job
    target = random_target(rng=np.random.default_rng(1000 + t))
    user = SimulatedUser(target, select=3, reject=2, noise=noise)
    _, best = generations_to_target(
        user, Settings(population=population, guidance=guidance), within=within,
        max_generations=max_generations, seed=[t, seed, int(1000 * noise)],
    )
    return best.tolist()


def _generations(best, within: float, max_generations: int) -> int:
    """First generation whose nearest figure is within reach, else the cap + 1."""
    hit = np.flatnonzero(np.asarray(best) <= within)
    return int(hit[0]) if hit.size else max_generations + 1


def compare(*, targets: int, seeds: int, noises, guidances, within, max_generations: int,
            population: int, jobs: int = 1) -> list[dict]:
    """One row per (distance, noise): medians, reached counts and per-target ratios.

    Every run goes on until the nearest ``within`` is reached, so the counts for the
    looser distances come from the same runs.
    """
    within = sorted(within)
    arms = {"plain": 0.0} | {f"guided_{g:g}": g for g in guidances}
    work = [(t, s, noise, g, within[0], max_generations, population)
            for noise in noises for t in range(targets) for s in range(seeds)
            for g in arms.values()]
    if jobs > 1:
        with multiprocessing.Pool(jobs) as pool:
            curves = pool.map(_run, work, chunksize=1)
    else:
        curves = [_run(job) for job in work]
    curve = dict(zip(work, curves, strict=True))
    rows = []
    for w in within:
        for noise in noises:
            def table(g, noise=noise, w=w):
                return np.array([[_generations(
                    curve[(t, s, noise, g, within[0], max_generations, population)], w,
                    max_generations) for s in range(seeds)] for t in range(targets)])

            plain = table(0.0)
            row = {"within_m": w, "noise": noise, "runs": plain.size,
                   "median_plain": float(np.median(plain)),
                   "reached_plain": int((plain <= max_generations).sum())}
            for name, g in arms.items():
                if name == "plain":
                    continue
                guided = table(g)
                # "never much worse": guided/plain of each target's median over seeds
                per_target = np.median(guided, axis=1) / np.maximum(np.median(plain, axis=1), 1)
                row |= {
                    f"median_{name}": float(np.median(guided)),
                    f"reached_{name}": int((guided <= max_generations).sum()),
                    f"fewer_{name}": round(
                        1 - float(np.median(guided)) / max(float(np.median(plain)), 1), 3),
                    f"median_target_ratio_{name}": round(float(np.median(per_target)), 3),
                    f"worst_target_ratio_{name}": round(float(per_target.max()), 3),
                    f"worst_run_ratio_{name}": round(
                        float((guided / np.maximum(plain, 1)).max()), 3),
                    f"worse_runs_{name}": int((guided > plain).sum()),
                }
            rows.append(row)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=15)
    parser.add_argument("--targets", type=int, default=6)
    parser.add_argument("--seeds", type=int, default=4)
    parser.add_argument("--noise", default="0,0.5,1")
    parser.add_argument("--guidance", default="0.5,1")
    parser.add_argument("--within", default="0.01,0.012")
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--max-generations", type=int, default=60)
    args = parser.parse_args()
    fit_ms, tell_ms = bench_fit(args.repeat)
    start = time.perf_counter()
    table = compare(
        targets=args.targets, seeds=args.seeds,
        noises=[float(x) for x in args.noise.split(",")],
        guidances=[float(x) for x in args.guidance.split(",")],
        within=[float(x) for x in args.within.split(",")],
        max_generations=args.max_generations, population=12, jobs=args.jobs,
    )
    print(json.dumps({
        "fit_ms": round(fit_ms, 2),
        "fit_pairs": 50 * (3 * 7 + 3 * 2 + 7 * 2),
        "tell_guided_ms": round(tell_ms, 2),
        "max_generations": args.max_generations,
        "figures_per_generation": 12,
        "comparison": table,
        "comparison_s": round(time.perf_counter() - start, 1),
    }, indent=1))


if __name__ == "__main__":
    main()
