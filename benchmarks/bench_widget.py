"""Browser benchmark of the evolution widget: click latency, breeding, bytes, spin frame rate.

Runs the Evolver in JupyterLab in headless Chromium (the browser-test harness) for each
size asked for, at preview resolution, and prints one JSON object. Medians of several runs.

A new generation counts as drawn when the browser has uploaded to WebGL every geometry
buffer the kernel sent for it and issued the draw calls of that frame: the kernel is asked
(after its generation number has moved on) which cells got new arrays and their byte
sizes, and the page logs every ``bufferData`` upload with its size and frame. Nothing is
inferred from the picture standing still, so a slow kernel cannot make a run look fast.
The arrays include the lighter index small figures spin with where it is drawn (only
while spinning: still, the spin meshes hold no geometry); the geometry bytes per figure
always include it. First figures visible is timed in the page, from the cell's start to the
first frame in which figures cover 2% of the canvas. An editor slider move is timed from
its first pointer move with the button down (the pointer's arrival on the handle, a
Playwright round trip earlier, is reported beside it). The spin frame rate counts the frames
requestAnimationFrame saw drawn between two reads of the canvas (nothing read back in
between); the distinct frames per second read the canvas back every frame.

    python benchmarks/bench_widget.py [--sizes 16 48 96] [--clicks 15] [--generations 3]
                                      [--drop-debug-log]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections import Counter
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "browser"))
import lab as L  # noqa: E402
from _bench_widget_code import (  # noqa: E402 - beside this script
    ARM_EDIT_JS,
    ARM_JS,
    ARRAYS_PY,
    CLICK_JS,
    COUNT_DEBUG_JS,
    DISTINCT_JS,
    DRAWN_JS,
    DROP_DEBUG_JS,
    EDIT_DRAWN_JS,
    FIRST_VISIBLE_HOOK,
    FPS_JS,
    GEOMETRY_BYTES_PY,
    KERNEL_PY,
    ORANGE_JS,
    SENT_PY,
    UPLOAD_HOOK,
)


def _is_comm_msg(payload) -> bool:
    """A widget message from the page to the kernel (not the benchmark's own requests)."""
    head = payload[:800] if isinstance(payload, str) else bytes(payload[:800]).decode("latin1")
    return '"msg_type":"comm_msg"' in head.replace(" ", "")


def _median(values):
    good = [v for v in values if v is not None and v >= 0]
    return round(statistics.median(good), 1) if good else None


def _generation(page, size: int, timeout: float = 60.0) -> tuple[float, float, int]:
    """Click "Make next generation"; ms until its last (and first) new geometry was drawn,
    and the page's console.debug lines in between."""
    start = int(L.kernel_exec(page, "print(evo.run.generation)").strip())
    L.kernel_exec(page, ARRAYS_PY)
    page.evaluate(ARM_JS)
    lines = page.evaluate("window.__debugLines || 0")
    page.get_by_role("button", name="Make next generation").click()
    deadline = time.monotonic() + timeout
    while True:  # the kernel answers once the click's callback has finished
        generation, sent = L.kernel_exec(page, SENT_PY).strip().split(" ", 1)
        if int(generation) == start + 1:
            break
        if time.monotonic() > deadline:
            raise TimeoutError(f"no new generation after {timeout} s ({size} figures)")
        time.sleep(0.1)
    want = sorted(Counter(json.loads(sent)).items())
    result = page.evaluate(DRAWN_JS, [want, timeout * 1000])
    if result["drawn"] < 0:
        raise TimeoutError(f"{result['missing']} buffers were sent but never drawn")
    return result["drawn"], result["first"], page.evaluate("window.__debugLines || 0") - lines


def _layout(page, size: int, box: dict):
    """The view's grid layout, from the kernel (or computed, for older versions)."""
    from humevo.widgets._three import GridLayout  # noqa: TID251 - benchmarks the widget

    text = L.kernel_exec(page, "print(evo.view.layout)").strip()
    try:
        return eval(text, {"GridLayout": GridLayout})
    except Exception:  # noqa: BLE001 - an older view: the layout is a function of the size
        return L.grid_layout(size, box["width"], box["height"])


def _cell_rect(layout, index: int, box: dict, scale: float) -> list[int]:
    """Drawing-buffer rectangle [x, y, w, h] around figure ``index`` (feet to head, arms)."""
    x0, y0 = L.project(layout, L.figure_point(layout, index, -0.3), box["width"], box["height"])
    x1, y1 = L.project(layout, L.figure_point(layout, index, 2.1), box["width"], box["height"])
    xc, _ = L.project(layout, L.figure_point(layout, index, 1.0), box["width"], box["height"])
    half = abs(y0 - y1) * 0.55
    left, top = max(0.0, xc - half), max(0.0, y1)
    return [int(left * scale), int(top * scale), max(1, int(2 * half * scale)),
            max(1, int((y0 - y1) * scale))]


def _live_edit(page, moves: int) -> list[list[float]]:
    """Open figure 0 in the editor and drag its "height" slider ``moves`` times; for each,
    ms from the slider's first move, and from the pointer's arrival, to the figure drawn."""
    L.kernel_exec(page, "evo.edit(0)")
    time.sleep(2.5)  # the camera glides to the figure; it is refined to the finest level
    sliders = page.locator(".humevo-editor .widget-slider")
    if sliders.count() == 0:
        sliders = page.locator(".widget-slider").filter(has_text="height")
    if sliders.count() == 0:
        return []
    handle = sliders.first.locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    # the smallest buffer a re-meshed figure sends (its normals) at the finest level
    text = L.kernel_exec(page, "print(evo.view.figure_buffers(0).normal.nbytes)").strip()
    if not text.isdigit():
        return []  # a version without figure_buffers
    min_bytes = int(0.5 * int(text))
    out = []
    for k in range(moves):
        page.evaluate(ARM_EDIT_JS)
        box = handle.bounding_box()
        x, y = box["x"] + box["width"] / 2, box["y"] + box["height"] / 2
        page.mouse.move(x, y)
        page.mouse.down()
        page.mouse.move(x + (12 if k % 2 == 0 else -12), y, steps=2)
        page.mouse.up()
        out.append(page.evaluate(EDIT_DRAWN_JS, [min_bytes, 20000]))
        time.sleep(1.0)
    L.kernel_exec(page, "evo.close_editor()")
    return out


#: What a run measures (``--parts``); all by default.
PARTS = ("click", "generation", "edit", "spin", "kernel")


def bench(size: int, clicks: int, generations: int, playwright, shots: Path,
          drop_debug: bool = False, parts=PARTS) -> dict:
    root = Path(tempfile.mkdtemp(prefix=f"humevo-bench-{size}-"))
    L.write_notebook(root / "bench.ipynb", [
        f"from humevo.widgets import Evolver\nevo = Evolver(population={size}, seed=1)\nevo"])
    received, sent = [0], [0]
    errors: list[str] = []
    with L.Lab(root) as lab:
        browser = L.launch_browser(playwright)
        try:
            page = L.new_page(browser)
            page.add_init_script(UPLOAD_HOOK)
            if drop_debug:
                page.add_init_script(DROP_DEBUG_JS)
            page.add_init_script(COUNT_DEBUG_JS)
            page.add_init_script(FIRST_VISIBLE_HOOK.replace(
                "BG", json.dumps([int(v) for v in L.background_rgb()])))
            page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
            page.on("websocket", lambda ws: (
                ws.on("framereceived", lambda payload: received.__setitem__(
                    0, received[0] + len(payload))),
                ws.on("framesent", lambda payload: sent.__setitem__(
                    0, sent[0] + _is_comm_msg(payload)))))
            L.open_notebook(page, lab, "bench.ipynb")
            page.evaluate("window.jupyterapp.commands.execute('application:toggle-left-area')")
            # a warm kernel: the cell's imports are loaded before the clock starts
            L.kernel_exec(page, "from humevo.widgets import Evolver")
            # First figures visible: from the cell's start to the first frame showing
            # them, both in the page's clock (polling from here added seconds of
            # round trips under load).
            page.evaluate("window.__runAt = performance.now()")
            L.run_all(page)
            page.wait_for_selector(".jupyter-threejs canvas")
            page.wait_for_function("window.__firstVisible !== undefined", timeout=90_000,
                                   polling=100)
            first_visible_s = page.evaluate("(window.__firstVisible - window.__runAt) / 1000")
            box = L.canvas_box(page)
            layout = _layout(page, size, box)
            scale = page.evaluate("window.__humevo.canvas().width") / box["width"]
            python_bytes = float(L.kernel_exec(page, GEOMETRY_BYTES_PY))

            click_ms = []
            rng = np.random.default_rng(0)
            if "click" not in parts:
                clicks = 0
            for index in rng.choice(size, size=min(clicks, size), replace=False):
                index = int(index)
                x, y = L.project(layout, L.figure_point(layout, index), box["width"],
                                 box["height"])
                rgb = page.evaluate("([x, y]) => window.__humevo.pixel(x, y)",
                                    [x * scale, y * scale])
                if abs(np.array(rgb[:3]) - L.background_rgb()).sum() < 30:
                    continue  # the chest point missed this figure
                rect = _cell_rect(layout, index, box, scale)
                base = page.evaluate(ORANGE_JS, rect)
                gain = max(8, rect[2] * rect[3] // 400)
                for want in (True, False):  # select (timed), then deselect
                    page.evaluate(CLICK_JS, [rect, base, gain, want])
                    page.mouse.click(box["x"] + x, box["y"] + y)
                    ms = page.evaluate("window.__res")
                    if want:
                        click_ms.append(ms)
            page.locator(".jupyter-threejs canvas").first.screenshot(
                path=str(shots / f"bench-{size}-population.png"))

            generation_ms, first_ms, ws_bytes, debug_lines, up = [], [], [], [], []
            for _ in range(generations if "generation" in parts else 0):
                L.kernel_exec(page, "evo.selected = [0]")
                time.sleep(1.0)
                received[0] = 0
                sent[0] = 0
                drawn, first, lines = _generation(page, size)
                generation_ms.append(drawn)
                first_ms.append(first)
                ws_bytes.append(received[0] / size)
                debug_lines.append(lines)
                up.append(sent[0])
            page.locator(".jupyter-threejs canvas").first.screenshot(
                path=str(shots / f"bench-{size}-next.png"))
            edits = _live_edit(page, 5) if "edit" in parts else []
            fps, kernel = {"render_fps": None, "distinct_fps": None}, dict.fromkeys(
                ("widget_ms", "mesh_preview_ms", "mesh_display_ms", "ratio_preview",
                 "ratio_display", "pool_workers"))
            if "spin" in parts:
                fps = _spin(page, size, shots)
            if "kernel" in parts:
                kernel = json.loads(L.kernel_exec(page, KERNEL_PY, timeout=300))
        finally:
            browser.close()
    return _result(size, first_visible_s=first_visible_s, python_bytes=python_bytes,
                   click_ms=click_ms, generation_ms=generation_ms, first_ms=first_ms,
                   ws_bytes=ws_bytes, debug_lines=debug_lines, up=up, edits=edits,
                   kernel=kernel, fps=fps, errors=errors)


def _spin(page, size: int, shots: Path) -> dict:
    """Spin the population; frames drawn, and distinct frames, per second."""
    time.sleep(2.0)

    timer = page.locator(".widget-play button")  # older versions: a Play timer
    if timer.count():
        timer.first.click()
    else:
        page.get_by_role("button", name="Spin").click()
    # steady spin: at 96 figures starting it is 96 messages (the spin meshes
    # take their geometry) and the lighter indices' first upload
    time.sleep(3.0)
    fps = {"render_fps": page.evaluate(FPS_JS, 4),
           "distinct_fps": page.evaluate(DISTINCT_JS, 4)}
    page.locator(".jupyter-threejs canvas").first.screenshot(
        path=str(shots / f"bench-{size}-spinning.png"))
    L.kernel_exec(page, "evo.play.playing = False" if timer.count()
                  else "evo.play.value = False")
    return fps


def _result(size: int, *, first_visible_s: float, python_bytes: float, click_ms: list,
            generation_ms: list, first_ms: list, ws_bytes: list, debug_lines: list, up: list,
            edits: list, kernel: dict, fps: dict, errors: list) -> dict:
    """The JSON of one size from what ``bench`` measured: per run, ms (clicks, next
    generations and their first figure drawn, editor moves as [from the slider's move,
    from the pointer's arrival]), websocket bytes per figure, console.debug lines and
    page-to-kernel messages; the kernel's and the spin's dicts; the console's errors."""
    edit_ms, edit_hover_ms = [e[0] for e in edits], [e[1] for e in edits]
    return {
        "figures": size,
        "click_to_highlight_ms": _median(click_ms),
        "click_to_highlight_runs_ms": [round(x, 1) for x in click_ms],
        "next_generation_to_drawn_ms": _median(generation_ms),
        "next_generation_runs_ms": [round(x, 1) for x in generation_ms],
        "next_generation_first_drawn_ms": _median(first_ms),
        "kernel_next_generation_ms": kernel["widget_ms"],
        "kernel_humevo_mesh_preview_ms": kernel["mesh_preview_ms"],
        "kernel_humevo_mesh_display_ms": kernel["mesh_display_ms"],
        "kernel_ratio_to_mesh_preview": kernel["ratio_preview"],
        "kernel_ratio_to_mesh_display": kernel["ratio_display"],
        "kernel_pool_workers": kernel["pool_workers"],
        "bytes_per_figure_geometry": round(python_bytes),
        "bytes_per_figure_websocket": _median(ws_bytes),
        "console_debug_lines_per_generation": _median(debug_lines),
        "page_to_kernel_messages_per_generation": _median(up),
        "editor_slider_to_drawn_ms": _median(edit_ms),
        "editor_slider_runs_ms": [round(x, 1) for x in edit_ms],
        "editor_pointer_on_handle_to_drawn_ms": _median(edit_hover_ms),
        "spin_render_fps": None if fps["render_fps"] is None else round(fps["render_fps"], 1),
        "spin_distinct_frames_per_s": None if fps["distinct_fps"] is None
        else round(fps["distinct_fps"], 1),
        "first_figures_visible_s": round(first_visible_s, 2),
        "console_errors": sorted(set(errors)),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 48, 96])
    parser.add_argument("--clicks", type=int, default=15)
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--screenshots", type=Path, default=L.REPO / "artifacts" / "browser")
    parser.add_argument("--parts", nargs="+", choices=PARTS, default=list(PARTS),
                        help="what to measure (all by default); the rest is reported null")
    parser.add_argument("--drop-debug-log", action="store_true",
                        help="make the page's console.debug a no-op "
                             "(see _bench_widget_code.DROP_DEBUG_JS)")
    args = parser.parse_args(argv)
    if any(n < 1 or n > 96 for n in args.sizes):
        parser.error(f"--sizes must be between 1 and 96, got {args.sizes}")
    args.screenshots.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    results = []
    with sync_playwright() as playwright:
        for n in args.sizes:
            results.append(bench(n, args.clicks, args.generations, playwright,
                                 args.screenshots, args.drop_debug_log, args.parts))
            print(json.dumps(results[-1]), file=sys.stderr, flush=True)
    print(json.dumps({
        "renderer": "headless Chromium, SwiftShader software WebGL (no GPU)",
        "console_debug": "dropped" if args.drop_debug_log else "kept",
        "resolution": "preview",
        "results": results,
    }, indent=2))


if __name__ == "__main__":
    main()
