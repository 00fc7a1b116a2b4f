"""CLI of the core: stencil, table, design; bad input gets one line and exit status 2."""

import json
import subprocess
import sys
from fractions import Fraction

import pytest

import ffgen


def ffgen_cli(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "ffgen", *args], capture_output=True, text=True, cwd=cwd, timeout=120
    )


def test_stencil_json():
    out = ffgen_cli("stencil", "--derivative", "1", "--accuracy", "2", "--format", "json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["derivative"] == 1 and data["accuracy"] == 2
    assert data["offsets"] == [0, -1, -2]
    assert [Fraction(w) for w in data["weights"]] == [Fraction(3, 2), Fraction(-2), Fraction(1, 2)]


def test_table_errata_and_latex():
    out = ffgen_cli("table", "--errata", "--format", "json")
    assert out.returncode == 0
    cells = {(e["derivative"], e["accuracy"]) for e in json.loads(out.stdout)["errata"]}
    assert cells == {(2, 3), (3, 1)}
    tex = ffgen_cli("table", "--derivatives", "1-2", "--accuracy", "1-2", "--format", "latex")
    assert tex.returncode == 0 and r"\toprule" in tex.stdout


def test_design_json_full_precision():
    out = ffgen_cli(
        "design", "avgA", "--fs", "2000", "--method", "bdm", "--accuracy", "2", "--format", "json"
    )
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["fs"] == 2000.0 and data["method"] == "bdm" and data["a"] == [1.0]
    assert data["b"] == list(ffgen.design("avgA", fs=2000).b)  # repr round-trips
    assert len(data["closed_forms"]["b"]) == 5


def test_design_text_shows_band_errors():
    out = ffgen_cli("design", "fig5", "--fs", "2000", "--band", "40")
    assert out.returncode == 0
    assert "over 0-40 Hz" in out.stdout and "largest phase error" in out.stdout


def test_design_file(tmp_path):
    (tmp_path / "plant.toml").write_text(
        "[plant]\nnum = [1.6e7]\nden = [1, 402.1, 144085.68, 16095370]\n"
    )
    (tmp_path / "d.toml").write_text(
        'name = "mine"\nfs = 1000\nmethod = "cdm"\n[plant]\nfile = "plant.toml"\n'
    )
    out = ffgen_cli("design", str(tmp_path / "d.toml"), "--format", "json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)
    assert data["name"] == "mine" and data["fs"] == 1000.0 and len(data["b"]) == 4
    ref = ffgen.design("avgA", fs=1000, method="cdm")
    assert data["b"] == pytest.approx(list(ref.b), rel=1e-13)


BAD = [
    (["design", "__import__('os').system('touch PWNED')"], "unknown token"),
    (["design", "nosuchmodel"], "built-in models are"),
    (["design", "(s+1"], "expected"),
    (["design", "0/(s+1)"], "numerator"),
    (["design", "avgA", "--fs", "0"], "--fs"),
    (["design", "avgA", "--fs", "abc"], "--fs"),
    (["design", "avgA", "--accuracy", "0"], "accuracy"),
    (["design", "1/((s+1)*(s+2)*(s+3)*(s+4))", "--method", "cdm"], "third"),
    (["design", "10*(s-3)/((s+1)*(s+2))"], "right-half-plane zeros at s = 3"),
    (["design", "s^999"], "too large"),
    (["design", "missing.toml"], "not found"),
    (["stencil", "--derivative", "4", "--method", "cdm"], "no derivative of order 4"),
    (["stencil", "--derivative", "2", "--accuracy", "0"], "accuracy"),
    (["table", "--derivatives", "x"], "--derivatives"),
]


@pytest.mark.parametrize("args,needle", BAD)
def test_bad_input_one_line_exit_2(args, needle, tmp_path):
    out = ffgen_cli(*args, cwd=tmp_path)
    assert out.returncode == 2
    assert out.stdout == ""
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("ffgen: error:"), out.stderr
    assert needle in lines[0]
    assert "Traceback" not in out.stderr
    assert not list(tmp_path.iterdir())  # nothing written, nothing executed


def test_bad_toml(tmp_path):
    (tmp_path / "d.toml").write_text("fs = [\n")
    out = ffgen_cli("design", str(tmp_path / "d.toml"))
    assert out.returncode == 2 and "not valid TOML" in out.stderr
    (tmp_path / "e.toml").write_text('fs = 2000\n[plant]\nmodel = "avgA"\nnum = [1]\n')
    out = ffgen_cli("design", str(tmp_path / "e.toml"))
    assert out.returncode == 2 and "exactly one of" in out.stderr


def test_unstable_pole_warns_but_succeeds():
    out = ffgen_cli("design", "100/((s-3)*(s+20)*(s+30))", "--format", "json")
    assert out.returncode == 0
    assert out.stderr.strip().startswith("ffgen: warning:") and "unstable" in out.stderr
