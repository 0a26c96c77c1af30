"""JupyterLab + headless Chromium harness for the browser tests and the widget benchmark.

Starts JupyterLab on 127.0.0.1 with a random token in a scratch folder, drives it with
PyPI playwright on Debian's chromium (never ``playwright install``), and reads pixels of
the pythreejs canvas (which renders with ``preserveDrawingBuffer``) from inside the page.
"""

from __future__ import annotations

import json
import math
import os
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[2]
CHROMIUM = os.environ.get("HUMEVO_CHROMIUM", "/usr/bin/chromium")
CHROMIUM_ARGS = [
    "--headless=new", "--no-sandbox", "--disable-background-networking",
    "--disable-component-update", "--disable-sync", "--no-first-run", "--disable-quic",
    "--disable-dev-shm-usage", "--use-angle=swiftshader", "--enable-unsafe-swiftshader",
]
VIEWPORT = {"width": 1280, "height": 1000}

#: Page helpers: pixel snapshots of the WebGL canvas and a render counter.
INIT_SCRIPT = r"""
(() => {
  const counts = {clears: 0};
  for (const proto of [window.WebGL2RenderingContext, window.WebGLRenderingContext]) {
    if (!proto) continue;
    const clear = proto.prototype.clear;
    proto.prototype.clear = function (...args) {
      counts.clears += 1;
      return clear.apply(this, args);
    };
  }
  const scratch = document.createElement('canvas');
  window.__humevo = {
    counts,
    canvas() { return document.querySelector('.jupyter-threejs canvas'); },
    snapshot(w, h) {
      const c = this.canvas(); if (!c) return null;
      scratch.width = w; scratch.height = h;
      const g = scratch.getContext('2d', {willReadFrequently: true});
      g.drawImage(c, 0, 0, w, h);
      return Array.from(g.getImageData(0, 0, w, h).data);
    },
    pixel(x, y) {
      const c = this.canvas();
      scratch.width = 1; scratch.height = 1;
      const g = scratch.getContext('2d', {willReadFrequently: true});
      g.drawImage(c, x, y, 1, 1, 0, 0, 1, 1);
      return Array.from(g.getImageData(0, 0, 1, 1).data);
    },
    frame() { return new Promise(r => requestAnimationFrame(() => r(performance.now()))); },
  };
})();
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Lab:
    """A JupyterLab server on a free loopback port, serving ``root_dir``.

    Use as a context manager; `stop` terminates the server's process group.
    """

    def __init__(self, root_dir: Path, *, log_path: Path | None = None, timeout: float = 90):
        self.root_dir = Path(root_dir)
        self.token = secrets.token_hex(24)
        self.port = free_port()
        self._scratch = Path(tempfile.mkdtemp(prefix="humevo-lab-"))
        settings = self._scratch / "settings" / "@jupyterlab" / "apputils-extension"
        settings.mkdir(parents=True)
        (settings / "notification.jupyterlab-settings").write_text(
            json.dumps({"fetchNews": "false", "checkForUpdates": False}))
        env = dict(os.environ)
        env.update(JUPYTER_CONFIG_DIR=str(self._scratch / "config"),
                   JUPYTER_RUNTIME_DIR=str(self._scratch / "runtime"),
                   IPYTHONDIR=str(self._scratch / "ipython"),
                   JUPYTER_PLATFORM_DIRS="1")
        cmd = [
            sys.executable, "-m", "jupyterlab", "--no-browser",
            f"--port={self.port}", "--ServerApp.port_retries=0",
            "--ServerApp.ip=127.0.0.1", f"--ServerApp.token={self.token}",
            f"--ServerApp.root_dir={self.root_dir}", "--LabApp.expose_app_in_browser=True",
            f"--LabApp.user_settings_dir={self._scratch / 'settings'}",
            f"--LabApp.workspaces_dir={self._scratch / 'workspaces'}",
        ]
        if hasattr(os, "getuid") and os.getuid() == 0:
            cmd.append("--allow-root")
        self.log_path = log_path or self._scratch / "lab.log"
        self._log = open(self.log_path, "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(cmd, stdout=self._log, stderr=subprocess.STDOUT,
                                     env=env, start_new_session=True, cwd=self.root_dir)
        try:
            self._wait(timeout)
        except BaseException:
            self.stop()
            raise

    def _wait(self, timeout: float) -> None:
        deadline = time.monotonic() + timeout
        url = f"http://127.0.0.1:{self.port}/api/status?token={self.token}"
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                raise RuntimeError(f"jupyter lab exited; see {self.log_path}")
            try:
                with urllib.request.urlopen(url, timeout=2) as response:
                    if response.status == 200:
                        return
            except OSError:
                time.sleep(0.3)
        raise TimeoutError(f"jupyter lab did not start in {timeout} s; see {self.log_path}")

    def url(self, notebook: str) -> str:
        return f"http://127.0.0.1:{self.port}/lab/tree/{notebook}?token={self.token}"

    def stop(self) -> None:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, signal.SIGTERM)
                self.proc.wait(timeout=15)
            except (ProcessLookupError, subprocess.TimeoutExpired):
                with _suppress():
                    os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(timeout=5)
        self._log.close()
        shutil.rmtree(self._scratch, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()


class _suppress:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return True


def launch_browser(playwright):
    """Headless Chromium from Debian, driven by PyPI playwright."""
    return playwright.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS,
                                      timeout=60_000)


def new_page(browser):
    context = browser.new_context(viewport=VIEWPORT, device_scale_factor=1)
    context.set_default_timeout(60_000)
    page = context.new_page()
    page.add_init_script(INIT_SCRIPT)
    return page


_NOTEBOOK = "window.jupyterapp && window.jupyterapp.shell.currentWidget"
_KERNEL = ("(() => { const w = window.jupyterapp && window.jupyterapp.shell.currentWidget;"
           " const k = w && w.sessionContext && w.sessionContext.session &&"
           " w.sessionContext.session.kernel; return k && k.status === 'idle'"
           " && k.connectionStatus === 'connected'; })()")


def open_notebook(page, lab: Lab, name: str, timeout: float = 90) -> None:
    page.goto(lab.url(name), timeout=timeout * 1000)
    page.wait_for_function(_KERNEL, timeout=timeout * 1000, polling=250)


def run_all(page, timeout: float = 120) -> None:
    """Run every cell and wait until each code cell has an execution count."""
    page.evaluate("window.jupyterapp.commands.execute('notebook:run-all-cells')")
    page.wait_for_function(
        """() => {
          const prompts = [...document.querySelectorAll('.jp-CodeCell .jp-InputPrompt')];
          return prompts.length > 0 && prompts.every(p => /\\[\\d+\\]/.test(p.textContent));
        }""", timeout=timeout * 1000, polling=250)


def kernel_exec(page, code: str, timeout: float = 60) -> str:
    """Run ``code`` in the notebook's kernel (not shown in the notebook); return its text."""
    return page.evaluate(
        """async ([code, timeout]) => {
          const kernel = window.jupyterapp.shell.currentWidget.sessionContext.session.kernel;
          const future = kernel.requestExecute({code, store_history: false});
          let out = '';
          future.onIOPub = (msg) => {
            const c = msg.content, t = msg.header.msg_type;
            if (t === 'stream') out += c.text;
            else if (t === 'execute_result') out += c.data['text/plain'] + '\\n';
            else if (t === 'error') out += 'ERROR ' + c.ename + ': ' + c.evalue + '\\n';
          };
          await Promise.race([future.done,
                              new Promise((_, no) => setTimeout(() => no('timeout'), timeout))]);
          return out;
        }""", [code, timeout * 1000])


def canvas_box(page) -> dict:
    canvas = page.locator(".jupyter-threejs canvas").first
    canvas.scroll_into_view_if_needed()
    return canvas.bounding_box()


def snapshot(page, width: int = 240, height: int = 135) -> np.ndarray:
    """The canvas, downscaled, as an (h, w, 3) uint8 array."""
    data = page.evaluate("([w, h]) => window.__humevo.snapshot(w, h)", [width, height])
    if data is None:
        raise RuntimeError("no pythreejs canvas on the page")
    return np.asarray(data, dtype=np.uint8).reshape(height, width, 4)[..., :3]


def background_rgb() -> np.ndarray:
    from humevo.widgets._three import BACKGROUND

    return np.array([int(BACKGROUND[i:i + 2], 16) for i in (1, 3, 5)])


def figure_fraction(image: np.ndarray) -> float:
    """Fraction of pixels that differ from the background."""
    return float((np.abs(image.astype(int) - background_rgb()).sum(-1) > 30).mean())


def project(layout, point, width: int, height: int) -> tuple[float, float]:
    """Pixel (x, y) in a ``width`` x ``height`` canvas of world ``point`` for ``layout``."""
    from humevo.widgets._three import look_at_quaternion

    x, y, z, w = look_at_quaternion(layout.camera_position, layout.target)
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])  # world_from_camera
    local = rot.T @ (np.asarray(point, float) - np.asarray(layout.camera_position, float))
    half = math.tan(math.radians(layout.fov) / 2)
    ndc_x = local[0] / -local[2] / (half * width / height)
    ndc_y = local[1] / -local[2] / half
    return ((ndc_x + 1) / 2 * width, (1 - ndc_y) / 2 * height)


def grid_layout(n: int, width: float, height: float):
    """The widget's grid layout for ``n`` figures in a ``width`` x ``height`` canvas."""
    from humevo.widgets._three import grid_layout as layout

    return layout(n, width / height)


def figure_point(page_layout, index: int, height: float = 1.25) -> tuple[float, float, float]:
    """World point on figure ``index``'s chest (``height`` metres above its feet)."""
    x, y, z = page_layout.positions[index]
    return (x, y + height, z)


def write_notebook(path: Path, cells: list[str]) -> None:
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_code_cell(c) for c in cells]
    nb.metadata["kernelspec"] = {"display_name": "Python 3 (ipykernel)", "language": "python",
                                 "name": "python3"}
    nbformat.write(nb, path)
