"""The quickstart notebook in JupyterLab in headless Chromium: draw, click, rotate, breed."""

import os
import shutil
import sys
import time
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import lab as L  # noqa: E402

pytestmark = pytest.mark.browser

SCREENSHOTS = Path(os.environ.get("HUMEVO_SCREENSHOTS", L.REPO / "artifacts" / "browser"))
POPULATION = 12  # the quickstart's Evolver(population=12)


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """JupyterLab + Chromium with the quickstart run; both stopped in the finalizer."""
    if not Path(L.CHROMIUM).exists():
        pytest.skip(f"no chromium at {L.CHROMIUM} (make test installs Debian's chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    root = tmp_path_factory.mktemp("lab")
    shutil.copy(L.REPO / "notebooks" / "01-evolve.ipynb", root)
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    lab = L.Lab(root, log_path=root / "lab.log")
    playwright = browser = None
    try:
        playwright = sync_api.sync_playwright().start()
        browser = L.launch_browser(playwright)
        page = L.new_page(browser)
        L.open_notebook(page, lab, "01-evolve.ipynb")
        page.evaluate("window.jupyterapp.commands.execute('application:toggle-left-area')")
        L.run_all(page)
        page.wait_for_selector(".jupyter-threejs canvas", timeout=60_000)
        yield page
    finally:
        if browser is not None:
            browser.close()
        if playwright is not None:
            playwright.stop()
        lab.stop()


def _wait_image(page, predicate, timeout=30.0):
    deadline = time.monotonic() + timeout
    while True:
        image = L.snapshot(page)
        if predicate(image) or time.monotonic() > deadline:
            return image
        time.sleep(0.2)


def _chest_pixel(page, index):
    from humevo.widgets._three import grid_layout

    box = L.canvas_box(page)
    layout = grid_layout(POPULATION, box["width"] / box["height"])
    x, y = L.project(layout, L.figure_point(layout, index), box["width"], box["height"])
    return box, x, y


def _rgb(page, x, y):
    return np.array(page.evaluate("([x, y]) => window.__humevo.pixel(x, y)", [x, y])[:3])


def _canvas_shot(page, name):
    path = SCREENSHOTS / name
    page.locator(".jupyter-threejs canvas").first.screenshot(path=str(path))
    return path


def test_canvas_shows_shaded_figures(session):
    page = session
    image = _wait_image(page, lambda im: L.figure_fraction(im) > 0.04)
    _canvas_shot(page, "01-population.png")
    page.screenshot(path=str(SCREENSHOTS / "01-page.png"))
    assert L.figure_fraction(image) > 0.04, "no figures drawn on the canvas"
    figure = np.abs(image.astype(int) - L.background_rgb()).sum(-1) > 30
    luminance = image[figure].mean(-1)
    assert luminance.std() > 8, "figures are flat, not shaded"


def test_click_selects_and_highlights(session):
    page = session
    box, x, y = _chest_pixel(page, 4)
    before = _rgb(page, x, y)
    assert np.abs(before - L.background_rgb()).sum() > 30, "no figure under the click point"
    page.mouse.click(box["x"] + x, box["y"] + y)
    deadline = time.monotonic() + 20
    while "[4]" not in L.kernel_exec(page, "print(evo.selected)"):
        assert time.monotonic() < deadline, "the click did not reach evo.selected"
        time.sleep(0.2)
    deadline = time.monotonic() + 10
    while True:
        after = _rgb(page, x, y)
        if after[0] - after[2] > 120 or time.monotonic() > deadline:
            break
        time.sleep(0.1)
    _canvas_shot(page, "02-selected.png")
    assert after[0] - after[2] > 120, f"figure 4 not highlighted: {before} -> {after}"
    label = page.locator(".humevo-selected").first.inner_text()
    assert "4" in label


def test_rotation_slider_changes_the_picture(session):
    page = session
    before = L.snapshot(page)
    slider = page.locator(".widget-slider").filter(has_text="Rotate").first
    handle = slider.locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    hb = handle.bounding_box()
    page.mouse.move(hb["x"] + hb["width"] / 2, hb["y"] + hb["height"] / 2)
    page.mouse.down()
    page.mouse.move(hb["x"] + 120, hb["y"] + hb["height"] / 2, steps=6)
    page.mouse.up()

    def turned(image):
        return np.abs(image.astype(int) - before.astype(int)).sum(-1).__gt__(40).mean() > 0.01

    after = _wait_image(page, turned, timeout=20)
    _canvas_shot(page, "03-rotated.png")
    frame = int(L.kernel_exec(page, "print(evo.frame.value)").strip())
    assert frame > 1
    assert turned(after), "moving the rotation slider did not change the picture"
    # once still, the browser stops redrawing every frame; moving the slider again turns
    # the figures again
    deadline = time.monotonic() + 15
    while L.kernel_exec(page, "print(evo.view._playing, evo.view.action.paused)").split() \
            != ["False", "True"]:
        assert time.monotonic() < deadline, "the render loop did not pause when idle"
        time.sleep(0.3)
    before = L.snapshot(page)
    hb = handle.bounding_box()
    page.mouse.move(hb["x"] + hb["width"] / 2, hb["y"] + hb["height"] / 2)
    page.mouse.down()
    page.mouse.move(hb["x"] + 100, hb["y"] + hb["height"] / 2, steps=6)
    page.mouse.up()
    assert turned(_wait_image(page, turned, timeout=20)), "no turn after the pause"


def test_next_generation_draws_new_population(session):
    page = session
    generation = int(L.kernel_exec(page, "print(evo.run.generation)").strip())
    before = L.snapshot(page)
    page.get_by_role("button", name="Make next generation").click()
    deadline = time.monotonic() + 30
    while int(L.kernel_exec(page, "print(evo.run.generation)").strip()) != generation + 1:
        assert time.monotonic() < deadline, "no new generation"
        time.sleep(0.2)

    def changed(image):
        return np.abs(image.astype(int) - before.astype(int)).sum(-1).__gt__(40).mean() > 0.01

    after = _wait_image(page, changed, timeout=20)
    time.sleep(1.0)
    _canvas_shot(page, "04-next-generation.png")
    assert changed(after)
    assert L.figure_fraction(after) > 0.04
    assert L.kernel_exec(page, "print(evo.last_error, evo.selected)").strip() == "None []"


def test_orbit_drag_ending_on_a_figure_does_not_select_it(session):
    page = session
    L.kernel_exec(page, "evo.selected = []; evo.rejected = []")
    box, x, y = _chest_pixel(page, 7)
    before = L.kernel_exec(page, "print(tuple(round(v, 4) for v in evo.view.camera.position))")
    # press beside figure 7, drag (orbits the camera), release on figure 7
    page.mouse.move(box["x"] + x - 90, box["y"] + y)
    page.mouse.down()
    page.mouse.move(box["x"] + x, box["y"] + y, steps=8)
    page.mouse.up()
    deadline = time.monotonic() + 10
    while True:
        moved = L.kernel_exec(
            page, "print(tuple(round(v, 4) for v in evo.view.camera.position))") != before
        if moved or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    time.sleep(1.5)  # a pick, if one was sent, has arrived by now
    assert moved, "the drag did not orbit the camera"
    assert L.kernel_exec(page, "print(evo.selected)").strip() == "[]"
    # a plain click after the drag still selects
    page.mouse.click(box["x"] + x, box["y"] + y)
    deadline = time.monotonic() + 20
    while "[7]" not in L.kernel_exec(page, "print(evo.selected)"):
        assert time.monotonic() < deadline, "a click after the drag did not select"
        time.sleep(0.2)
    L.kernel_exec(page, "evo.selected = []; evo.view.reset_camera()")
