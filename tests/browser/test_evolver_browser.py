"""The quickstart notebook in JupyterLab in headless Chromium: the tour a newcomer takes.

Draw, click (select: an outline keeps the shading), rotate, spin, edit, save from the editor,
breed, go back and forward, orbit; the browser console stays free of errors throughout.
The tests run in file order on one page, each continuing from the one before.
"""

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
CONSOLE: list[tuple[str, str]] = []  # (type, text) of every console message of the tour


@pytest.fixture(scope="module")
def session(tmp_path_factory):
    """JupyterLab + Chromium with the quickstart run; both stopped in the finalizer."""
    if not Path(L.CHROMIUM).exists():
        pytest.skip(f"no chromium at {L.CHROMIUM} (make test installs Debian's chromium)")
    sync_api = pytest.importorskip("playwright.sync_api")
    root = tmp_path_factory.mktemp("lab")
    # the repository's layout, so the notebook's picture (../docs/images) is found
    (root / "notebooks").mkdir()
    shutil.copy(L.REPO / "notebooks" / "01-evolve.ipynb", root / "notebooks")
    picture = L.REPO / "docs" / "images" / "evolver.png"
    if picture.exists():
        (root / "docs" / "images").mkdir(parents=True)
        shutil.copy(picture, root / "docs" / "images")
    SCREENSHOTS.mkdir(parents=True, exist_ok=True)
    lab = L.Lab(root, log_path=root / "lab.log")
    playwright = browser = None
    try:
        playwright = sync_api.sync_playwright().start()
        browser = L.launch_browser(playwright)
        page = L.new_page(browser)
        page.on("console", lambda m: CONSOLE.append((m.type, m.text)))
        page.on("pageerror", lambda e: CONSOLE.append(("pageerror", str(e))))
        L.open_notebook(page, lab, "notebooks/01-evolve.ipynb")
        page.evaluate("window.jupyterapp.commands.execute('application:toggle-left-area')")
        L.run_all(page)
        page.wait_for_selector(".jupyter-threejs canvas", timeout=60_000)
        page.root = root / "notebooks"  # the kernel's working folder
        yield page
    finally:
        if browser is not None:
            browser.close()
        if playwright is not None:
            playwright.stop()
        lab.stop()


def _py(page, code):
    return L.kernel_exec(page, code).strip()


def _until(page, code, expected, what, timeout=30.0):
    deadline = time.monotonic() + timeout
    while (got := _py(page, code)) != expected:
        assert time.monotonic() < deadline, f"{what}: {code} gave {got!r}, not {expected!r}"
        time.sleep(0.2)


def _wait_image(page, predicate, timeout=30.0):
    deadline = time.monotonic() + timeout
    while True:
        image = L.snapshot(page)
        if predicate(image) or time.monotonic() > deadline:
            return image
        time.sleep(0.2)


def _layout(page):
    from humevo.widgets._three import GridLayout

    return eval(_py(page, "print(evo.view.layout)"), {"GridLayout": GridLayout})


def _screen(page, index, height=1.25):
    """Canvas box and canvas-relative pixel of a point ``height`` m above figure's feet."""
    box = L.canvas_box(page)
    layout = _layout(page)
    x, y = L.project(layout, L.figure_point(layout, index, height), box["width"], box["height"])
    return box, x, y


def _rgb(page, box, x, y):
    # the canvas may be drawn scaled to the cell: read it at drawing-buffer coordinates
    scale = page.evaluate("window.__humevo.canvas().width") / box["width"]
    return np.array(page.evaluate("([x, y]) => window.__humevo.pixel(x, y)",
                                  [x * scale, y * scale])[:3])


def _cell_pixels(page, index):
    """The canvas pixels (h, w, 3) in the cell of figure ``index`` (feet to head, arms)."""
    box, x0, y0 = _screen(page, index, -0.5)
    _, x1, y1 = _screen(page, index, 2.0)
    _, xr, _ = _screen(page, index + 1, 1.0)
    half = abs(xr - x0) / 2
    shot = page.locator(".jupyter-threejs canvas").first.screenshot()
    from io import BytesIO

    from PIL import Image

    image = np.asarray(Image.open(BytesIO(shot)).convert("RGB"))
    sy = image.shape[0] / box["height"]
    sx = image.shape[1] / box["width"]
    return image[int(y1 * sy):int(y0 * sy), int((x0 - half) * sx):int((x0 + half) * sx)]


def _orange(pixels):
    p = pixels.astype(int)
    return int(((p[..., 0] > 200) & (p[..., 1] > 70) & (p[..., 1] < 170)
                & (p[..., 2] < 60)).sum())


def _blue(pixels):
    p = pixels.astype(int)
    return int(((p[..., 2] > 150) & (p[..., 0] < 80) & (p[..., 2] - p[..., 1] > 60)).sum())


def _canvas_shot(page, name):
    path = SCREENSHOTS / name
    page.locator(".jupyter-threejs canvas").first.screenshot(path=str(path))
    return path


def _widget_shot(page, name):
    page.set_viewport_size({"width": L.VIEWPORT["width"], "height": 2000})
    try:
        widget = page.locator(".humevo-evolver").first
        widget.scroll_into_view_if_needed()
        time.sleep(0.5)
        widget.screenshot(path=str(SCREENSHOTS / name))
    finally:
        page.set_viewport_size(L.VIEWPORT)


def test_canvas_shows_shaded_figures(session):
    page = session
    image = _wait_image(page, lambda im: L.figure_fraction(im) > 0.04)
    _canvas_shot(page, "01-population.png")
    page.screenshot(path=str(SCREENSHOTS / "01-page.png"))
    assert L.figure_fraction(image) > 0.04, "no figures drawn on the canvas"
    figure = np.abs(image.astype(int) - L.background_rgb()).sum(-1) > 30
    luminance = image[figure].mean(-1)
    assert luminance.std() > 8, "figures are flat, not shaded"
    # the quickstart starts untouched: the tour cells drive a run of their own
    assert _py(page, "print(evo.run.generation, len(evo.run.history))") == "0 1"


def test_click_selects_with_an_outline_that_keeps_the_shading(session):
    page = session
    box, x, y = _screen(page, 4)
    before = _rgb(page, box, x, y)
    assert np.abs(before - L.background_rgb()).sum() > 30, "no figure under the click point"
    orange_before = _orange(_cell_pixels(page, 4))
    page.mouse.click(box["x"] + x, box["y"] + y)
    _until(page, "print(evo.selected)", "[4]", "the click did not reach evo.selected")
    deadline = time.monotonic() + 30  # generous: CI may run on a loaded machine
    while _orange(_cell_pixels(page, 4)) < orange_before + 60:
        assert time.monotonic() < deadline, "no orange outline appeared around figure 4"
        time.sleep(0.2)
    _canvas_shot(page, "02-selected.png")
    after = _rgb(page, box, x, y)
    assert after[0] - after[2] < 120, f"the chest turned flat orange: {before} -> {after}"
    assert "4" in page.locator(".humevo-selected").first.inner_text()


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

    after = _wait_image(page, turned, timeout=30)
    _canvas_shot(page, "03-rotated.png")
    assert int(_py(page, "print(evo.frame.value)")) > 1
    assert turned(after), "moving the rotation slider did not change the picture"
    # once still, the browser stops redrawing every frame
    _until(page, "print(evo.view._playing, evo.view.action.paused)", "False True",
           "the render loop did not pause when idle", timeout=15)
    _py(page, "evo.frame.value = 1")
    time.sleep(1.0)


def test_spin_turns_the_figures_in_the_browser_alone(session):
    page = session
    page.get_by_role("button", name="Spin").click()
    _until(page, "print(evo.view.spinning_on_clock)", "True", "Spin did not start")
    # The spin draws lighter meshes that the browser makes when Spin is pressed; on a
    # loaded machine that takes a while, so wait for figures on the canvas first.
    first = _wait_image(page, lambda im: L.figure_fraction(im) > 0.04, timeout=30)
    assert L.figure_fraction(first) > 0.04, "no figures drawn once Spin was pressed"
    frames = page.evaluate("""async () => { const h = window.__humevo, c = h.counts.clears;
      for (let i = 0; i < 10; i++) await h.frame(); return h.counts.clears - c; }""")

    def moved(image):
        return np.abs(image.astype(int) - first.astype(int)).sum(-1).__gt__(40).mean()

    later = _wait_image(page, lambda im: L.figure_fraction(im) > 0.04 and moved(im) > 0.005,
                        timeout=30)
    _canvas_shot(page, "03-spinning.png")
    assert frames >= 5 and moved(later) > 0.005, (
        f"{frames} frames, {moved(later):.4f} of pixels moved")
    # the browser's clock turns them: the frame slider (and with it the kernel) never moves
    assert _py(page, "print(evo.frame.value)") == "1"
    page.get_by_role("button", name="Spin").click()
    _until(page, "print(evo.view._playing, evo.view.action.paused)", "False True",
           "the render loop did not pause after Spin was stopped", timeout=15)
    # The kernel has paused; the browser may still be drawing the swap back from the
    # lighter spin meshes (one last change). Still means two snapshots 0.5 s apart agree
    # within 30 s; figures that keep turning never give two equal snapshots.
    deadline = time.monotonic() + 30.0
    still = L.snapshot(page)
    while True:
        time.sleep(0.5)
        now = L.snapshot(page)
        if np.array_equal(now, still):
            break
        assert time.monotonic() < deadline, "the figures kept turning after Spin"
        still = now
    _py(page, "evo.frame.value = 2; evo.frame.value = 1")  # back to the slider's frame
    time.sleep(1.0)


def test_edit_then_save_from_the_editor_shows_the_full_path(session):
    page = session
    page.get_by_role("button", name="Click edits").click()
    box, x, y = _screen(page, 4)
    page.mouse.click(box["x"] + x, box["y"] + y)
    _until(page, "print(evo.editing)", "4", "the click did not open figure 4 in the editor")
    title = page.locator(".humevo-editor-title").first
    title.wait_for()
    assert "Editing figure 4" in title.inner_text()
    # move the Height slider in the editor by dragging its handle
    row = page.locator(".humevo-editor .widget-hbox").filter(has_text="Height").first
    handle = row.locator(".noUi-handle").first
    handle.scroll_into_view_if_needed()
    hb = handle.bounding_box()
    page.mouse.move(hb["x"] + hb["width"] / 2, hb["y"] + hb["height"] / 2)
    page.mouse.down()
    page.mouse.move(hb["x"] + 60, hb["y"] + hb["height"] / 2, steps=5)
    page.mouse.up()
    _until(page, "print(evo.editor.dirty)", "True", "dragging Height changed no gene")
    # only Height: the other sliders, put on their step by the browser, change no gene
    changed = _py(page, "import numpy as np; e = evo.editor; "
                        "print([int(i) for i in np.flatnonzero(e.genome != e.original)])")
    assert changed == "[92]", f"genes changed by the drag: {changed}"
    page.get_by_role("button", name="Save this figure").click()
    saved = page.locator(".humevo-saved").first
    saved.wait_for(timeout=60_000)
    text = saved.inner_text()
    path = Path(page.root) / "humevo-g0-figure4-edited.glb"
    assert str(path) in text and "GLB" in text, text
    assert path.exists() and path.stat().st_size > 10_000
    _widget_shot(page, "05-editor-saved.png")


def test_selection_stays_visible_on_an_edited_figure(session):
    page = session
    page.get_by_role("button", name="Apply to population").click()
    _until(page, "print(evo.run.current.kind, evo.editing)", "edit None", "no edit applied")
    page.get_by_role("button", name="Reset view").click()
    deadline = time.monotonic() + 30
    while True:
        cell = _cell_pixels(page, 4)
        if (_orange(cell) > 60 and _blue(cell) > 30) or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    _canvas_shot(page, "06-edited-and-selected.png")
    assert _orange(cell) > 60, "the selection outline is gone on the edited figure"
    assert _blue(cell) > 30, "the edited figure has no blue disc"
    assert "edit 1" in page.locator(".humevo-status").first.inner_text()
    _widget_shot(page, "06-widget.png")


def test_next_generation_then_back_then_forward(session):
    page = session
    page.get_by_role("button", name="Click selects").click()
    before = L.snapshot(page)
    page.get_by_role("button", name="Make next generation").click()
    _until(page, "print(evo.generation_name, evo.view.labels()[0])", "generation 1 0*",
           "no new generation with the kept parent marked")

    def changed(image):
        return np.abs(image.astype(int) - before.astype(int)).sum(-1).__gt__(40).mean() > 0.01

    assert changed(_wait_image(page, changed, timeout=60))
    time.sleep(1.0)
    _canvas_shot(page, "07-next-generation.png")
    page.get_by_role("button", name="Back").click()
    _until(page, "print(evo.generation_name)", "generation 0, edit 1", "Back went nowhere")
    # the choice made there is shown again (the kernel may still be drawing: wait for it)
    _until(page, "print(evo.selected)", "[4]", "Back did not show the selection made there")
    page.get_by_role("button", name="Forward").click()
    _until(page, "print(evo.generation_name)", "generation 1", "Forward after Back failed")
    strip = page.locator(".humevo-history").first.inner_text()
    assert "0 edit 1" in strip and "1" in strip
    _widget_shot(page, "08-widget.png")
    assert _py(page, "print(evo.last_error)") == "None"


def test_orbit_drag_ending_on_a_figure_does_not_select_it(session):
    page = session
    _py(page, "evo.selected = []; evo.rejected = []")
    box, x, y = _screen(page, 7)
    camera = "print(tuple(round(v, 4) for v in evo.view.camera.position))"
    before = _py(page, camera)
    page.mouse.move(box["x"] + x - 90, box["y"] + y)
    page.mouse.down()
    page.mouse.move(box["x"] + x, box["y"] + y, steps=8)
    page.mouse.up()
    deadline = time.monotonic() + 30
    while (moved := _py(page, camera) != before) is False and time.monotonic() < deadline:
        time.sleep(0.2)
    assert moved, "the drag did not orbit the camera"
    # No wait for a pick that should not come: the page sends a pick as it handles the
    # click, before this request, on the same connection, and the kernel handles both
    # in that order, so a pick sent by the drag has been handled by now.
    assert _py(page, "print(evo.selected)") == "[]"
    # The kernel takes a pick within DRAG_WINDOW_S of the camera's last move as the end of
    # a drag: wait until the drag is that far behind before the plain click.
    _until(page, "import time; from humevo.widgets._layout import DRAG_WINDOW_S; "
           "print(time.monotonic() - evo.view._camera_moved_at > DRAG_WINDOW_S)", "True",
           "the camera kept moving after the drag")
    page.mouse.click(box["x"] + x, box["y"] + y)  # a plain click after the drag selects
    _until(page, "print(evo.selected)", "[7]", "a click after the drag did not select")
    _py(page, "evo.selected = []; evo.view.reset_camera()")


def test_no_console_errors_during_the_tour(session):
    errors = [text for kind, text in CONSOLE if kind in ("error", "pageerror")]
    warnings = [text for kind, text in CONSOLE if kind == "warning"
                and ("THREE" in text or "power of two" in text)]
    # which models the 'child changed' lines name, for whoever reads the log
    names = _py(session, "import ipywidgets; print({k: type(w).__name__ + ' ' + "
                         "str(getattr(w, 'name', '')) for k, w in "
                         "ipywidgets.widgets.widget._instances.items()})")
    debug = sum(kind == "debug" and "child changed" in text for kind, text in CONSOLE)
    (SCREENSHOTS / "console.txt").write_text(
        "\n".join(f"{kind}: {text}" for kind, text in CONSOLE)
        + f"\n\n{debug} 'child changed' debug lines\nmodels: " + names)
    assert not errors, errors[:5]
    assert not warnings, warnings[:5]
    # pythreejs itself logs every change of a child model at debug level (hidden by
    # default in the browser's console); those lines are counted in console.txt, not here.
