"""Browser benchmark of the evolution widget: click latency, breeding, bytes, spin frame rate.

Runs the Evolver in JupyterLab in headless Chromium (the browser-test harness) for 16 and
48 figures at preview resolution and prints one JSON object. Medians of several runs.

    python benchmarks/bench_widget.py [--sizes 16 48] [--clicks 5] [--generations 3]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "browser"))
import lab as L  # noqa: E402

CLICK_JS = """([x, y, want]) => { window.__res = new Promise(resolve => {
  const c = window.__humevo.canvas(); let t0 = null;
  c.addEventListener('click', () => { t0 = performance.now(); }, {once: true, capture: true});
  const poll = () => {
    if (t0 !== null) {
      const p = window.__humevo.pixel(x, y), hot = p[0] - p[2] > 120;
      if (hot === want) { resolve(performance.now() - t0); return; }
      if (performance.now() - t0 > 10000) { resolve(-1); return; }
    }
    requestAnimationFrame(poll);
  };
  poll();
}); }"""

GENERATION_JS = """() => { window.__res = new Promise(resolve => {
  const button = [...document.querySelectorAll('button')]
      .find(b => b.textContent.includes('Make next generation'));
  let t0 = null, last = null, prev = null;
  const sum = () => { const s = window.__humevo.snapshot(96, 54); let h = 0;
                      for (let i = 0; i < s.length; i++) h = (h * 31 + s[i]) % 1000000007;
                      return h; };
  button.addEventListener('click', () => { t0 = performance.now(); last = t0; },
                          {once: true, capture: true});
  const poll = () => {
    const now = performance.now(), h = sum();
    if (t0 !== null) {
      if (h !== prev) last = now;
      if (now - last > 2000) { resolve(last - t0); return; }
      if (now - t0 > 30000) { resolve(-1); return; }
    }
    prev = h;
    requestAnimationFrame(poll);
  };
  poll();
}); }"""

FPS_JS = """async (seconds) => {
  const start = performance.now(), clears = window.__humevo.counts.clears;
  let distinct = 0, prev = null;
  while (performance.now() - start < seconds * 1000) {
    await window.__humevo.frame();
    const s = window.__humevo.snapshot(48, 27); let h = 0;
    for (let i = 0; i < s.length; i++) h = (h * 31 + s[i]) % 1000000007;
    if (h !== prev) distinct += 1;
    prev = h;
  }
  const dt = (performance.now() - start) / 1000;
  return {render_fps: (window.__humevo.counts.clears - clears) / dt, distinct_fps: distinct / dt};
}"""


def _median(values):
    good = [v for v in values if v >= 0]
    return round(statistics.median(good), 1) if good else None


def bench(size: int, clicks: int, generations: int, playwright, shots: Path) -> dict:
    root = Path(tempfile.mkdtemp(prefix=f"humevo-bench-{size}-"))
    L.write_notebook(root / "bench.ipynb", [
        f"from humevo.widgets import Evolver\nevo = Evolver(population={size}, seed=1)\nevo"])
    received = [0]
    with L.Lab(root) as lab:
        browser = L.launch_browser(playwright)
        try:
            page = L.new_page(browser)
            page.on("websocket", lambda ws: ws.on(
                "framereceived", lambda payload: received.__setitem__(
                    0, received[0] + len(payload))))
            L.open_notebook(page, lab, "bench.ipynb")
            page.evaluate("window.jupyterapp.commands.execute('application:toggle-left-area')")
            L.run_all(page)
            page.wait_for_selector(".jupyter-threejs canvas")
            deadline = time.monotonic() + 60
            while L.figure_fraction(L.snapshot(page)) < 0.02 and time.monotonic() < deadline:
                time.sleep(0.25)
            box = L.canvas_box(page)
            layout = L.grid_layout(size, box["width"], box["height"])
            python_bytes = float(L.kernel_exec(page, f"print(evo.bytes_sent / {size})"))

            click_ms = []
            rng = np.random.default_rng(0)
            for index in rng.choice(size, size=min(clicks, size), replace=False):
                x, y = L.project(layout, L.figure_point(layout, int(index)), box["width"],
                                 box["height"])
                rgb = page.evaluate("([x, y]) => window.__humevo.pixel(x, y)", [x, y])
                if abs(np.array(rgb[:3]) - L.background_rgb()).sum() < 30:
                    continue  # the chest point missed this figure
                for want in (True, False):  # select (timed), then deselect
                    page.evaluate(CLICK_JS, [x, y, want])
                    page.mouse.click(box["x"] + x, box["y"] + y)
                    ms = page.evaluate("window.__res")
                    if want:
                        click_ms.append(ms)
            page.locator(".jupyter-threejs canvas").first.screenshot(
                path=str(shots / f"bench-{size}-population.png"))

            generation_ms, ws_bytes = [], []
            for _ in range(generations):
                L.kernel_exec(page, "evo.selected = [0]")
                time.sleep(1.0)
                page.evaluate(GENERATION_JS)
                received[0] = 0
                page.get_by_role("button", name="Make next generation").click()
                generation_ms.append(page.evaluate("window.__res"))
                ws_bytes.append(received[0] / size)
            page.locator(".jupyter-threejs canvas").first.screenshot(
                path=str(shots / f"bench-{size}-next.png"))

            page.locator(".widget-play button").first.click()
            time.sleep(1.5)
            fps = page.evaluate(FPS_JS, 5)
            page.locator(".jupyter-threejs canvas").first.screenshot(
                path=str(shots / f"bench-{size}-spinning.png"))
            L.kernel_exec(page, "evo.play.playing = False")
            kernel_ms = float(L.kernel_exec(page, (
                "import time\nt = time.perf_counter()\nevo.selected = [0]\n"
                "evo.next_generation()\nprint((time.perf_counter() - t) * 1000)")))
        finally:
            browser.close()
    return {
        "figures": size,
        "click_to_highlight_ms": _median(click_ms),
        "click_to_highlight_runs_ms": [round(v, 1) for v in click_ms],
        "next_generation_to_drawn_ms": _median(generation_ms),
        "next_generation_runs_ms": [round(v, 1) for v in generation_ms],
        "kernel_next_generation_ms": round(kernel_ms, 1),
        "bytes_per_figure_geometry": round(python_bytes),
        "bytes_per_figure_websocket": round(statistics.median(ws_bytes)),
        "spin_render_fps": round(fps["render_fps"], 1),
        "spin_distinct_frames_per_s": round(fps["distinct_fps"], 1),
    }


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=int, nargs="+", default=[16, 48])
    parser.add_argument("--clicks", type=int, default=15)
    parser.add_argument("--generations", type=int, default=3)
    parser.add_argument("--screenshots", type=Path, default=L.REPO / "artifacts" / "browser")
    args = parser.parse_args(argv)
    args.screenshots.mkdir(parents=True, exist_ok=True)
    from playwright.sync_api import sync_playwright

    with sync_playwright() as playwright:
        results = [bench(n, args.clicks, args.generations, playwright, args.screenshots)
                   for n in args.sizes]
    print(json.dumps({
        "renderer": "headless Chromium, SwiftShader software WebGL (no GPU)",
        "resolution": "preview",
        "results": results,
    }, indent=2))


if __name__ == "__main__":
    main()
