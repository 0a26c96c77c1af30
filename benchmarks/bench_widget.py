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

#: Logs every WebGL buffer upload: (time, byte length, time the frame's draw calls ended).
UPLOAD_HOOK = r"""
(() => {
  const log = [];
  window.__uploads = log;
  for (const proto of [window.WebGL2RenderingContext, window.WebGLRenderingContext]) {
    if (!proto) continue;
    const bufferData = proto.prototype.bufferData;
    proto.prototype.bufferData = function (target, data, ...rest) {
      const entry = {t: performance.now(), bytes: data && data.byteLength, end: null};
      log.push(entry);
      // three.js uploads inside its render call; the microtask runs once that call has
      // returned, i.e. once every draw call of this frame has been issued.
      Promise.resolve().then(() => { entry.end = performance.now(); });
      return bufferData.call(this, target, data, ...rest);
    };
  }
})();
"""

#: Notes in the page's clock the first frame (checked every third) in which figures cover
#: at least 2% of the canvas, once ``window.__runAt`` (the cell's start) is set.
FIRST_VISIBLE_HOOK = r"""
(() => {
  let k = 0;
  const poll = () => {
    k += 1;
    const h = window.__humevo;
    if (window.__runAt !== undefined && window.__firstVisible === undefined && k % 3 === 0
        && h && h.canvas()) {
      const d = h.snapshot(48, 27); let n = 0;
      for (let i = 0; i < d.length; i += 4)
        if (Math.abs(d[i] - BG[0]) + Math.abs(d[i + 1] - BG[1]) + Math.abs(d[i + 2] - BG[2]) > 30)
          n += 1;
      if (n >= 0.02 * 48 * 27) window.__firstVisible = performance.now();
    }
    requestAnimationFrame(poll);
  };
  requestAnimationFrame(poll);
})();
"""

#: Resolves with ms from the click until the figure's cell (a drawing-buffer rectangle)
#: shows its selection: an orange mark (outline, or the whole body in older versions)
#: of at least ``gain`` more pixels than ``base``; or, with ``want`` false, until it is gone.
CLICK_JS = """([rect, base, gain, want]) => { window.__res = new Promise(resolve => {
  const c = window.__humevo.canvas(); let t0 = null;
  const scratch = document.createElement('canvas');
  scratch.width = rect[2]; scratch.height = rect[3];
  const g = scratch.getContext('2d', {willReadFrequently: true});
  const orange = () => {
    g.drawImage(c, rect[0], rect[1], rect[2], rect[3], 0, 0, rect[2], rect[3]);
    const d = g.getImageData(0, 0, rect[2], rect[3]).data; let n = 0;
    for (let i = 0; i < d.length; i += 4)
      if (d[i] > 200 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 60) n += 1;
    return n;
  };
  c.addEventListener('click', () => { t0 = performance.now(); }, {once: true, capture: true});
  const poll = () => {
    if (t0 !== null) {
      const n = orange(), hot = n >= base + gain;
      if (hot === want && (want || n <= base + gain / 4)) {
        resolve(performance.now() - t0); return; }
      if (performance.now() - t0 > 10000) { resolve(-1); return; }
    }
    requestAnimationFrame(poll);
  };
  poll();
}); }"""

#: Orange pixels in a drawing-buffer rectangle of the canvas.
ORANGE_JS = """(rect) => { const c = window.__humevo.canvas();
  const s = document.createElement('canvas'); s.width = rect[2]; s.height = rect[3];
  const g = s.getContext('2d', {willReadFrequently: true});
  g.drawImage(c, rect[0], rect[1], rect[2], rect[3], 0, 0, rect[2], rect[3]);
  const d = g.getImageData(0, 0, rect[2], rect[3]).data; let n = 0;
  for (let i = 0; i < d.length; i += 4)
    if (d[i] > 200 && d[i + 1] > 70 && d[i + 1] < 170 && d[i + 2] < 60) n += 1;
  return n; }"""

#: Marks the click on "Make next generation" in the page's clock.
ARM_JS = """() => { window.__t0 = null; window.__first = null;
  const button = [...document.querySelectorAll('button')]
      .find(b => b.textContent.includes('Make next generation'));
  button.addEventListener('click', () => { window.__t0 = performance.now();
                                           window.__mark = window.__uploads.length; },
                          {once: true, capture: true});
}"""

#: Resolves with {drawn, first} (ms after the click) once every size in ``want`` (a
#: multiset of byte lengths) has been uploaded after the click and its frame has ended.
DRAWN_JS = """([want, timeout]) => new Promise(resolve => {
  const t0 = window.__t0;
  const poll = () => {
    const need = new Map(want.map(([b, n]) => [b, n]));
    let last = null, first = null, missing = 0;
    const log = window.__uploads.slice(window.__mark);
    for (const e of log) {
      const n = need.get(e.bytes);
      if (n > 0 && e.end !== null) {
        need.set(e.bytes, n - 1);
        last = last === null ? e.end : Math.max(last, e.end);
        first = first === null ? e.end : Math.min(first, e.end);
      }
    }
    for (const n of need.values()) missing += n;
    if (missing === 0) { resolve({drawn: (last ?? t0) - t0, first: (first ?? t0) - t0}); return; }
    if (performance.now() - t0 > timeout) { resolve({drawn: -1, first: -1, missing}); return; }
    setTimeout(poll, 20);
  };
  poll();
})"""

#: Arms the page for one editor slider move: its pointer events and the uploads after it.
#: The move starts with the first pointer move with the button down (the handle moves);
#: the pointer's first move onto the handle (before the press) is noted too.
ARM_EDIT_JS = """() => { window.__t0 = null; window.__h0 = null;
  window.__mark = window.__uploads.length;
  document.addEventListener('pointermove', e => {
    if (window.__h0 === null) {
      window.__h0 = performance.now(); window.__mark = window.__uploads.length; }
    if (window.__t0 === null && (e.buttons & 1)) window.__t0 = performance.now();
  }, {capture: true});
}"""

#: [ms from the slider's first move, ms from the pointer's arrival on the handle] to the
#: end of the frame that uploaded the first re-meshed figure (its index buffer: the
#: largest of its three, > ``min_bytes``).
EDIT_DRAWN_JS = """([minBytes, timeout]) => new Promise(resolve => {
  const start = performance.now();
  const poll = () => {
    const t0 = window.__t0;
    if (t0 !== null) {
      for (const e of window.__uploads.slice(window.__mark)) {
        if (e.bytes >= minBytes && e.end !== null) {
          resolve([e.end - t0, e.end - window.__h0]); return; }
      }
    }
    if (performance.now() - start > timeout) { resolve([-1, -1]); return; }
    setTimeout(poll, 10);
  };
  poll();
})"""

#: Kernel side: the arrays each cell shows, to tell afterwards which ones were replaced.
ARRAYS_PY = """
def _bench_arrays(view):
    out = []
    for cell in view._cells:
        g = cell.geometry
        spin = getattr(cell, 'spin_geometry', None)  # the spin's lighter index, if any
        out.append((g.attributes['position'].array, g.attributes['normal'].array,
                    g.index.array, None if spin is None else spin.index.array))
    return out
_bench_before = _bench_arrays(evo.view)
"""

#: Kernel side: byte sizes of the buffers sent since ``_bench_before`` (new array objects).
SENT_PY = """
_bench_after = _bench_arrays(evo.view)
_bench_sent = []
for _i, _now in enumerate(_bench_after):
    _was = _bench_before[_i] if _i < len(_bench_before) else (None,) * 4
    _bench_sent += [int(a.nbytes) for a, b in zip(_now, _was) if a is not b and a is not None
                    and (a is not _now[3] or getattr(evo.view._cells[_i].spin, 'geometry', 0)
                         is evo.view._cells[_i].spin_geometry)]
print(evo.run.generation, _bench_sent)
"""

#: Kernel side, in the notebook's kernel: the widget's whole next generation (breeding,
#: meshing, quantizing, sending) against bare ``humevo.mesh`` of the same genomes and body
#: (the widget's prototype and pose), at preview resolution and, one process, at the voxel
#: sizes the view used. Alternating runs, medians of five.
KERNEL_PY = """
import json, statistics, time
import humevo
# the body the widget shows (prototype, pose), as the widget meshes it
_o = dict(getattr(getattr(evo, "display", None), "mesh_options", {}))
_w, _p, _d = [], [], []
for _ in range(5):
    evo.selected = [0]
    _t = time.perf_counter(); evo.next_generation(); _w.append(time.perf_counter() - _t)
    _g = evo.population
    _t = time.perf_counter(); humevo.mesh(_g, resolution="preview", **_o)
    _p.append(time.perf_counter() - _t)
    _levels = getattr(evo.view, "shown_levels", lambda: None)()
    if _levels is not None:
        from humevo.widgets._display import LEVELS
        _t = time.perf_counter()
        for _k in sorted(set(_levels)):
            humevo.mesh(_g[[i for i, k in enumerate(_levels) if k == _k]], resolution=LEVELS[_k],
                    **_o)
        _d.append(time.perf_counter() - _t)
_m = lambda v: round(1000 * statistics.median(v), 1) if v else None
try:
    from humevo.widgets._display import shared_pool
    _pool = shared_pool()._executor
    _workers = 0 if _pool is None else len(_pool._processes)
except ImportError:  # a version without the pool
    _workers = 0
print(json.dumps({"pool_workers": _workers, "widget_ms": _m(_w), "mesh_preview_ms": _m(_p),
                  "mesh_display_ms": _m(_d),
                  "ratio_preview": round(statistics.median(_w) / statistics.median(_p), 2),
                  "ratio_display": round(statistics.median(_w) / statistics.median(_d), 2)
                  if _d else None}))
"""

#: Kernel side: geometry bytes per figure shown, the spin's lighter index included
#: (sent with the figure or, in later versions, when the population first spins).
GEOMETRY_BYTES_PY = """
_cells = [c for c in evo.view._cells[:evo.view.count] if c.buffers is not None]
def _light_bytes(c):
    if getattr(c.buffers, 'spin', None) is not None:
        return c.buffers.spin.nbytes
    spin, light = getattr(c, 'spin', None), getattr(c, 'spin_geometry', None)
    if spin is not None and light is not None and spin.geometry is light:
        return light.index.array.nbytes
    return 0
print(sum(c.buffers.nbytes + _light_bytes(c) for c in _cells) / len(_cells))
"""

#: Frames drawn per second while spinning, timed by requestAnimationFrame: the frames
#: counted (canvas clears) between two reads of the canvas, the last of which waits until
#: every one of them has been drawn; nothing is read back in between (a read back each
#: frame makes the browser finish each frame before it starts the next).
FPS_JS = """async (seconds) => {
  const h = window.__humevo;
  await h.frame(); h.snapshot(8, 8);
  const start = performance.now(), clears = h.counts.clears;
  while (performance.now() - start < seconds * 1000) await h.frame();
  const frames = h.counts.clears - clears;
  h.snapshot(8, 8);
  return frames / ((performance.now() - start) / 1000);
}"""

#: Frames per second that differ from the one before, read back every frame.
DISTINCT_JS = """async (seconds) => {
  const start = performance.now();
  let distinct = 0, prev = null;
  while (performance.now() - start < seconds * 1000) {
    await window.__humevo.frame();
    const s = window.__humevo.snapshot(48, 27); let h = 0;
    for (let i = 0; i < s.length; i++) h = (h * 31 + s[i]) % 1000000007;
    if (h !== prev) distinct += 1;
    prev = h;
  }
  return distinct / ((performance.now() - start) / 1000);
}"""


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


#: With --drop-debug-log: the page's console.debug does nothing. pythreejs writes one line
#: per change it relays up the scene graph (some 400 per generation of 16 figures, 2,600
#: of 96), and Playwright, like DevTools when open, is sent every line; a browser with
#: neither pays much less for them. Off by default: the default run measures what the
#: harness sees.
DROP_DEBUG_JS = "console.debug = () => {};"

#: Counts the page's console.debug calls (added after DROP_DEBUG_JS, so it counts either
#: way): the changes pythreejs relayed up the scene graph, one line each.
COUNT_DEBUG_JS = """(() => { window.__debugLines = 0; const debug = console.debug;
  console.debug = function (...args) { window.__debugLines += 1; return debug.apply(this, args); };
})();"""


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
            edit_ms, edit_hover_ms = [e[0] for e in edits], [e[1] for e in edits]
            fps, kernel = {"render_fps": None, "distinct_fps": None}, dict.fromkeys(
                ("widget_ms", "mesh_preview_ms", "mesh_display_ms", "ratio_preview",
                 "ratio_display", "pool_workers"))
            if "spin" in parts:
                fps = _spin(page, size, shots)
            if "kernel" in parts:
                kernel = json.loads(L.kernel_exec(page, KERNEL_PY, timeout=300))
        finally:
            browser.close()
    return _result(size, locals())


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


def _result(size: int, v: dict) -> dict:
    """The JSON of one size from the values ``bench`` measured."""
    click_ms, generation_ms, first_ms = v["click_ms"], v["generation_ms"], v["first_ms"]
    edit_ms, kernel, fps = v["edit_ms"], v["kernel"], v["fps"]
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
        "bytes_per_figure_geometry": round(v["python_bytes"]),
        "bytes_per_figure_websocket": _median(v["ws_bytes"]),
        "console_debug_lines_per_generation": _median(v["debug_lines"]),
        "page_to_kernel_messages_per_generation": _median(v["up"]),
        "editor_slider_to_drawn_ms": _median(edit_ms),
        "editor_slider_runs_ms": [round(x, 1) for x in edit_ms],
        "editor_pointer_on_handle_to_drawn_ms": _median(v["edit_hover_ms"]),
        "spin_render_fps": None if fps["render_fps"] is None else round(fps["render_fps"], 1),
        "spin_distinct_frames_per_s": None if fps["distinct_fps"] is None
        else round(fps["distinct_fps"], 1),
        "first_figures_visible_s": round(v["first_visible_s"], 2),
        "console_errors": sorted(set(v["errors"])),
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
                        help="make the page's console.debug a no-op (see DROP_DEBUG_JS)")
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
