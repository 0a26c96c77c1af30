import json
import subprocess
import sys

import pytest


def test_genes_json(cli, capsys):
    assert cli("genes", "--json") == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 96 and rows[92] == {"index": 92, "name": "height",
                                            "layer": "high_level", "default": 0.5}


def test_genes_table(cli, capsys):
    assert cli("genes") == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 96 and "segment.pelvis.length" in lines[0]


@pytest.mark.parametrize("suffix", ["glb", "obj", "stl", "ply"])
def test_mesh_writes_file_and_summary(cli, tmp_path, capsys, suffix):
    out = tmp_path / f"body.{suffix}"
    assert cli("mesh", "--genome", "random", "--seed", "4", "--out", str(out)) == 0
    summary = json.loads(capsys.readouterr().out)
    assert out.stat().st_size > 10_000
    assert summary["watertight"] is True and summary["faces"] > 5000
    assert 1.2 < summary["height_m"] < 2.4 and summary["volume_m3"] > 0.02
    assert set(summary) >= {"vertices", "faces", "watertight", "height_m", "volume_m3", "seconds"}


def test_mesh_from_genome_file(cli, tmp_path, capsys):
    (tmp_path / "tall.json").write_text('{"height": 1.0}')
    (tmp_path / "short.json").write_text(json.dumps([0.5] * 92 + [0.0, 0.5, 0.5, 0.5]))
    heights = []
    for name in ("tall", "short"):
        assert cli("mesh", "--genome", str(tmp_path / f"{name}.json"), "--resolution", "0.02",
                     "--out", str(tmp_path / f"{name}.stl")) == 0
        heights.append(json.loads(capsys.readouterr().out)["height_m"])
    assert heights[0] > 1.85 > 1.6 > heights[1]


@pytest.mark.parametrize("args, words", [
    (["mesh", "--out", "body.fbx"], "argument --out: path must end in one of"),
    (["mesh", "--resolution", "huge", "--out", "b.glb"],
     "argument --resolution: resolution must be one of"),
    (["mesh", "--genome", "nofile.json", "--out", "b.glb"], "does not exist"),
    (["mesh", "--genome", "genome.txt", "--out", "b.glb"], "--genome must be"),
    (["mesh", "--out", "missing_dir/b.glb"], "folder missing_dir does not exist"),
    (["mesh"], "required: --out"),
    (["frobnicate"], "invalid choice"),
])
def test_bad_arguments_one_line_exit_2(cli, tmp_path, monkeypatch, capsys, args, words):
    monkeypatch.chdir(tmp_path)
    assert cli(*args) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert list(tmp_path.iterdir()) == []


def test_bad_genome_file_content(cli, tmp_path, capsys):
    (tmp_path / "g.json").write_text("[1, 2")
    assert cli("mesh", "--genome", str(tmp_path / "g.json"), "--out",
                 str(tmp_path / "b.glb")) == 2
    assert "not valid JSON" in capsys.readouterr().err
    assert not (tmp_path / "b.glb").exists()


def test_python_dash_m(tmp_path):
    out = tmp_path / "b.glb"
    proc = subprocess.run([sys.executable, "-m", "humevo", "mesh", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["watertight"] is True and out.exists()


def test_mesh_takes_a_prototype_and_a_pose(cli, tmp_path, capsys):
    out = tmp_path / "relaxed.stl"
    assert cli("mesh", "--prototype", "paper", "--pose", "relaxed", "--out", out) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["prototype"] == "paper" and summary["pose"] == "relaxed"
    assert summary["watertight"] is True
    import trimesh

    width = trimesh.load(out).extents[0]
    assert width < 0.9  # arms at the sides, not out (1.9 m)


@pytest.mark.parametrize(("args", "message"), [
    (["--pose", "cartwheel"], "argument --pose: pose must be one of rest, a-pose, relaxed, "
                              "got 'cartwheel'"),
    (["--prototype", "robot"], "argument --prototype: prototype must be one of"),
])
def test_unknown_prototype_or_pose_exits_2_with_one_line(cli, tmp_path, capsys, args, message):
    assert cli("mesh", "--out", tmp_path / "x.obj", *args) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "x.obj").exists()
