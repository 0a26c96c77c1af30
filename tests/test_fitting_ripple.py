"""The ripple measure of docs/fitting/ripple.py and the bound the detailed thighs keep."""

import copy
import importlib.util
from pathlib import Path

import numpy as np
import pytest

import humevo
from humevo.model import load_designer_data, load_prototype_data

SCRIPT = Path(__file__).resolve().parents[1] / "docs" / "fitting" / "ripple.py"
#: RMS slope of the thigh's undulation (degrees) that the heavy end stays under. The
#: detailed thighs as fitted ball by ball gave 1.62 there (bands a judge saw), the smooth
#: evenly spaced stack 1.06.
THIGH_SLOPE_DEG = 1.3


@pytest.fixture(scope="module")
def ripple():
    spec = importlib.util.spec_from_file_location("ripple", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def _cylinder(radius, wave, y0=0.0, y1=1.0, n=64):
    """A vertical tube at x = 0.09 whose radius swells by ``wave(y)``: vertices, faces."""
    ys = np.arange(y0, y1, 0.002)
    t = np.linspace(0, 2 * np.pi, n, endpoint=False)
    r = radius + wave(ys)
    v = np.stack([0.09 + r[:, None] * np.cos(t), np.repeat(ys[:, None], n, 1),
                  r[:, None] * np.sin(t)], -1).reshape(-1, 3)
    i = np.arange(len(ys) - 1)[:, None] * n
    j = np.arange(n)[None, :]
    a, b = i + j, i + (j + 1) % n
    faces = np.concatenate([np.stack([a, b, a + n], -1), np.stack([b, b + n, a + n], -1)])
    return v, faces.reshape(-1, 3)


def test_a_smooth_tube_has_no_ripple_and_a_banded_one_has_its_amplitude(ripple):
    smooth_v, faces = _cylinder(0.06, lambda y: 0.02 * y)  # a taper stays in the trend
    banded_v, _ = _cylinder(0.06, lambda y: 0.02 * y + 0.002 * np.sin(2 * np.pi * y / 0.06))
    smooth = ripple.ripple(smooth_v, faces)["thigh"]
    banded = ripple.ripple(banded_v, faces)["thigh"]
    assert smooth["rms_mm"] < 0.05
    # bands 6 cm apart, 2 mm high: RMS 2 / sqrt(2) mm, as good as untouched by the trend
    assert banded["rms_mm"] == pytest.approx(2 / np.sqrt(2), rel=0.1)
    assert banded["max_mm"] == pytest.approx(2.0, rel=0.1)


def test_thighs_made_of_short_balls_show_bands(ripple):
    doc = copy.deepcopy(load_prototype_data("detailed"))
    for ball in doc["metaballs"]:
        if ball["name"].startswith("thigh_"):
            ball["radii"][1] *= 0.45  # the same stack with gaps between its balls
    model = humevo.Model.from_data(prototype=doc, designer=load_designer_data("detailed"))
    banded = ripple.figure_ripple({"weight": 1.0}, model=model)["thigh"]
    assert banded["slope_deg"] > 2 * THIGH_SLOPE_DEG


@pytest.mark.parametrize("end", ["heavy", "female", "strong"])
def test_detailed_thighs_are_not_banded_at_the_girth_ends(ripple, end):
    thigh = ripple.figure_ripple(ripple.parse_genes([end]))["thigh"]
    assert thigh["slope_deg"] < THIGH_SLOPE_DEG, thigh


def test_the_command_line_names_a_bad_gene_in_one_line(ripple, capsys):
    assert ripple.main(["ripple.py", "hevy"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "'hevy'" in err
    assert ripple.main(["ripple.py", "wieght=1"]) == 2
    assert "unknown gene name 'wieght'" in capsys.readouterr().err
    assert ripple.main(["ripple.py", "weight=2"]) == 2
    assert capsys.readouterr().err.count("\n") == 1
