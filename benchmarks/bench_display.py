"""Kernel-side benchmark of the evolution widget: what the kernel does before the browser draws.

Starts a real Jupyter kernel (jupyter_client + ipykernel, no browser), warms it with
``import humevo.widgets``, then for each size asked for, in a fresh kernel:

* runs the cell ``evo = Evolver(population=N, seed=1); evo`` and times, from the request,
  the widget's display message and the first and last figure geometry messages on the
  kernel's output channel (what a browser would receive; the browser's own drawing
  is ``bench_widget.py``'s job);
* times ``next_generation()`` inside the kernel against bare ``humevo.mesh`` of the same
  genomes at ``preview`` (alternating runs, medians), the ratio the widget is judged by,
  with the CPU time of each: the kernel process's own and the pool's workers' (steadier
  than wall time on a loaded machine);
* with ``--profile``, prints the hottest functions of one more ``next_generation()``.

Prints one JSON object.

    python benchmarks/bench_display.py [--sizes 16 48 96] [--runs 5] [--profile]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

from jupyter_client.manager import start_new_kernel

TIMING_PY = """
import json as _json, os as _os, statistics as _st, time as _time
import humevo as _humevo
from humevo.widgets._display import shared_pool as _sp

def _worker_cpu():
    # CPU seconds the pool's workers have used (Linux: utime + stime in /proc)
    _ex, _s = _sp()._executor, 0.0
    for _pid in ([] if _ex is None else list(_ex._processes)):
        try:
            with open(f"/proc/{{_pid}}/stat") as _f:
                _fields = _f.read().rsplit(")", 1)[1].split()
            _s += (int(_fields[11]) + int(_fields[12])) / _os.sysconf("SC_CLK_TCK")
        except (OSError, IndexError, ValueError):
            pass
    return _s

_w, _p, _bytes, _kc, _wc, _pc = [], [], [], [], [], []
for _ in range({runs}):
    evo.selected = [0]
    _c, _x = _time.process_time(), _worker_cpu()
    _t = _time.perf_counter(); evo.next_generation(); _w.append(_time.perf_counter() - _t)
    _kc.append(_time.process_time() - _c); _wc.append(_worker_cpu() - _x)
    _bytes.append(evo.bytes_sent)
    _g = evo.population
    _c = _time.process_time()
    _t = _time.perf_counter(); _humevo.mesh(_g, resolution="preview", prototype=evo.run.prototype,
                                             pose=evo.pose_picker.value)
    _p.append(_time.perf_counter() - _t); _pc.append(_time.process_time() - _c)
_ex = _sp()._executor
_ms = lambda vs: [round(1000 * v, 1) for v in vs]
print(_json.dumps({{"widget_ms": _ms(_w), "mesh_preview_ms": _ms(_p),
                   "kernel_cpu_ms": _ms(_kc), "workers_cpu_ms": _ms(_wc),
                   "mesh_preview_cpu_ms": _ms(_pc),
                   "bytes_per_figure": _st.median(_bytes) / len(_g),
                   "pool_workers": 0 if _ex is None else len(_ex._processes)}}))
"""

PROFILE_PY = """
import cProfile as _cp, pstats as _ps, io as _io
evo.selected = [0]
_pr = _cp.Profile(); _pr.enable(); evo.next_generation(); _pr.disable()
_s = _io.StringIO(); _ps.Stats(_pr, stream=_s).sort_stats("cumulative").print_stats(35)
print(_s.getvalue())
"""


def _run(kc, code: str, timeout: float = 600.0, geometry: int = 0
         ) -> tuple[str, list[tuple[float, dict]]]:
    """Execute ``code``; its stdout and every output message with its arrival time.

    With ``geometry``, go on listening after the cell until that many figures' position
    arrays have come (the widget draws its first figures once the cell has ended).
    """
    start = time.perf_counter()
    msg_id = kc.execute(code, store_history=False)
    out, log, idle, seen = [], [], False, 0
    while True:
        msg = kc.get_iopub_msg(timeout=timeout)
        seen += _is_geometry(msg)
        if idle:
            log.append((time.perf_counter() - start, msg))
            if seen >= geometry:
                return "".join(out), log
            continue
        if msg["parent_header"].get("msg_id") != msg_id:
            continue
        t = time.perf_counter() - start
        kind = msg["header"]["msg_type"]
        log.append((t, msg))
        if kind == "stream":
            out.append(msg["content"]["text"])
        elif kind == "error":
            raise RuntimeError("\n".join(msg["content"]["traceback"]))
        elif kind == "status" and msg["content"]["execution_state"] == "idle":
            if seen >= geometry:
                return "".join(out), log
            idle = True


def _is_geometry(msg: dict) -> bool:
    """A comm message carrying a figure's buffers (an int16 position array): an update of
    an attribute, or a new attribute model."""
    if msg["header"]["msg_type"] not in ("comm_msg", "comm_open") or not msg.get("buffers"):
        return False
    state = msg["content"].get("data", {}).get("state", {})
    array = state.get("array")
    return isinstance(array, dict) and array.get("dtype") == "int16" and \
        len(msg["buffers"][0]) > 6


def bench(size: int, runs: int, profile: bool) -> dict:
    km, kc = start_new_kernel(kernel_name="python3", extra_arguments=[])
    try:
        t = time.perf_counter()
        _run(kc, "from humevo.widgets import Evolver")
        import_s = time.perf_counter() - t
        _, log = _run(kc, f"from humevo.widgets import Evolver\n"
                          f"evo = Evolver(population={size}, seed=1)\nevo", geometry=size)
        shown = [t for t, m in log if m["header"]["msg_type"] in ("execute_result",
                                                                    "display_data")]
        geometry = [t for t, m in log if _is_geometry(m)]
        after = [t for t in geometry if shown and t >= shown[0]]
        idle = [t for t, m in log if m["header"]["msg_type"] == "status"
                and m["content"]["execution_state"] == "idle"][0]
        cell = {"display_s": round(shown[0], 3) if shown else None,
                "first_geometry_s": round(min(geometry), 3) if geometry else None,
                "first_geometry_after_display_s": round(after[0], 3) if after else None,
                "last_geometry_s": round(max(geometry), 3) if geometry else None,
                        "cell_idle_s": round(idle, 3)}
        time.sleep(1.0)
        text, _ = _run(kc, TIMING_PY.format(runs=runs))
        timing = json.loads(text.strip().splitlines()[-1])
        if profile:
            text, _ = _run(kc, PROFILE_PY)
            print(text, file=sys.stderr)
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)
    w, p = statistics.median(timing["widget_ms"]), statistics.median(timing["mesh_preview_ms"])
    kc, wc, pc = (statistics.median(timing[k]) for k in ("kernel_cpu_ms", "workers_cpu_ms",
                                                           "mesh_preview_cpu_ms"))
    return {"figures": size, "import_widgets_s": round(import_s, 2), "first_cell": cell,
            "kernel_next_generation_ms": w, "mesh_preview_ms": p,
            "ratio_to_mesh_preview": round(w / p, 2),
            # CPU time, steadier than wall time on a loaded machine: the kernel process's
            # own (its threads too) and the pool's workers', against bare meshing's
            "kernel_cpu_ms": kc, "workers_cpu_ms": wc, "mesh_preview_cpu_ms": pc,
            "kernel_cpu_over_mesh_preview_cpu": round(kc / pc, 2),
            "runs": timing, "pool_workers": timing["pool_workers"]}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 48, 96])
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--profile", action="store_true")
    args = parser.parse_args(argv)
    if any(n < 1 or n > 96 for n in args.sizes):
        parser.error(f"--sizes must be between 1 and 96, got {args.sizes}")
    if args.runs < 1:
        parser.error(f"--runs must be >= 1, got {args.runs}")
    results = [bench(n, args.runs, args.profile) for n in args.sizes]
    print(json.dumps({"results": results}, indent=2))


if __name__ == "__main__":
    main()
