"""Benchmark of the preference model (issue 6): fit time, and guided versus plain GA.

Prints one JSON object:

- ``fit_ms``: median time of `humevo.preference.fit` on 50 generations of 12 figures
  (3 selected, 2 rejected each: 2,050 pairs, 96 genes; budget well under 100 ms);
- ``tell_guided_ms``: one guided `Evolution.tell` after 50 generations (fit, breed 4x, pick);
- ``comparison``: for each noise level, the median number of generations a simulated user
  (`humevo.simulated`) needs before a shown figure comes within ``within`` metres of a
  hidden target body, plain GA versus guided, over several targets and seeds. Both arms
  show the same number of figures per generation (12); runs that never arrive count as
  ``max_generations + 1``.

Run: ``.venv/bin/python benchmarks/bench_preference.py [--targets 6 --seeds 4]``.
"""

from __future__ import annotations

import argparse
import json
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


def compare(*, targets: int, seeds: int, noises, guidances, within: float,
            max_generations: int, population: int) -> list[dict]:
    rows = []
    target_genomes = [random_target(rng=np.random.default_rng(1000 + t)) for t in range(targets)]
    for noise in noises:
        arms = {"plain": 0.0} | {f"guided_{g:g}": g for g in guidances}
        result = {name: [] for name in arms}
        for t, target in enumerate(target_genomes):
            user = SimulatedUser(target, select=3, reject=2, noise=noise)
            for seed in range(seeds):
                for name, guidance in arms.items():
                    n, _ = generations_to_target(
                        user, Settings(population=population, guidance=guidance),
                        within=within, max_generations=max_generations,
                        seed=[t, seed, int(1000 * noise)],
                    )
                    result[name].append(n)
        plain = np.array(result["plain"])
        row = {"noise": noise, "runs": len(plain),
               "median_plain": float(np.median(plain)),
               "reached_plain": int((plain <= max_generations).sum())}
        for name in arms:
            if name == "plain":
                continue
            guided = np.array(result[name])
            ratio = guided / np.maximum(plain, 1)
            row |= {
                f"median_{name}": float(np.median(guided)),
                f"reached_{name}": int((guided <= max_generations).sum()),
                f"fewer_{name}": round(1 - float(np.median(guided)) / float(np.median(plain)), 3),
                # "never much worse": the worst per-run ratio and how often guided lost
                f"worst_ratio_{name}": round(float(ratio.max()), 3),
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
    parser.add_argument("--within", type=float, default=0.01)
    parser.add_argument("--max-generations", type=int, default=60)
    args = parser.parse_args()
    fit_ms, tell_ms = bench_fit(args.repeat)
    start = time.perf_counter()
    table = compare(
        targets=args.targets, seeds=args.seeds,
        noises=[float(x) for x in args.noise.split(",")],
        guidances=[float(x) for x in args.guidance.split(",")],
        within=args.within, max_generations=args.max_generations, population=12,
    )
    print(json.dumps({
        "fit_ms": round(fit_ms, 2),
        "fit_pairs": 50 * (3 * 7 + 3 * 2 + 7 * 2),
        "tell_guided_ms": round(tell_ms, 2),
        "within_m": args.within,
        "max_generations": args.max_generations,
        "figures_per_generation": 12,
        "comparison": table,
        "comparison_s": round(time.perf_counter() - start, 1),
    }, indent=1))


if __name__ == "__main__":
    main()
