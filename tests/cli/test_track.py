"""ffgen track: JSON output, options, design files and bad input (one line, exit 2)."""

import json

import numpy as np
import pytest

from ffgen.analysis.signals import blwn
from ffgen.cli import main

REQUIRED = (
    "rms_error_percent",
    "peak_error_percent",
    "J1_ms",
    "J2_percent",
    "J3_percent",
    "fei_amplitude",
    "fei_delay_ms",
)
SHORT = ["--blwn", "0-5,0.000254,4,0"]


def track(capsys, *argv):
    code = main(["track", *argv, "--format", "json"])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else out), err


def test_json_has_the_required_metrics(capsys):
    code, data, err = track(capsys, "avgA", "--plant", "avgA", *SHORT)
    assert code == 0 and err == ""
    for key in REQUIRED:
        assert isinstance(data[key], float)
    assert data["design"] == "ff_avgA_bdm2" and data["hold"] == "zoh"
    assert data["reference"]["samples"] == 8000
    assert data["rms_error_percent"] < 1.0
    assert data["fei_delay_ms"] == pytest.approx(0.25, abs=0.02)  # the ZOH's half sample


def test_table3_ordering(capsys):
    """None >> feedforward on mismatch > feedforward with LQG; matched plant is best."""
    pulse = ["--plant", "0.0A", "--pulse", "2.5A,0.5,0.5", *SHORT]
    none = track(capsys, "avgA", "--no-feedforward", *pulse)[1]["rms_error_percent"]
    bdm = track(capsys, "avgA", *pulse)[1]["rms_error_percent"]
    cdm = track(capsys, "avgA", "--method", "cdm", *pulse)[1]
    assert cdm["method"] == "cdm"
    matched = track(capsys, "0.0A", "--plant", "0.0A", *SHORT)[1]["rms_error_percent"]
    assert none > 10 > bdm > matched
    assert cdm["rms_error_percent"] < 10
    code, lqg, _ = track(capsys, "avgA", "--lqg", *pulse)
    assert code == 0 and lqg["feedback"] == "lqg"
    assert lqg["rms_error_percent"] < 0.7 * bdm


def test_no_hold_tracks_better_than_zoh(capsys):
    zoh = track(capsys, "avgA", *SHORT)[1]
    none = track(capsys, "avgA", "--hold", "none", *SHORT)[1]
    assert none["rms_error_percent"] < zoh["rms_error_percent"]
    assert abs(none["fei_delay_ms"]) < 0.02


def test_reference_file_and_save(capsys, tmp_path):
    x = blwn((0, 5), 1e-3, 3.0, seed=2, fs=2000.0)
    ref = tmp_path / "ref.csv"
    ref.write_text("\n".join(repr(float(v)) for v in x))
    npy = tmp_path / "ref.npy"
    np.save(npy, x)
    saved = tmp_path / "run.csv"
    code, a, _ = track(capsys, "avgA", "--reference", str(ref), "--save", str(saved))
    assert code == 0 and a["reference"]["file"] == str(ref)
    table = np.loadtxt(saved, delimiter=",", skiprows=1)
    assert table.shape == (x.size, 4) and np.allclose(table[:, 1], x)
    b = track(capsys, "avgA", "--reference", str(npy))[1]
    assert a["rms_error_percent"] == b["rms_error_percent"]


def test_noise_needs_feedback_to_matter(capsys):
    quiet = track(capsys, "avgA", *SHORT)[1]
    noisy = track(capsys, "avgA", "--noise", "1e-5", *SHORT)[1]
    assert quiet["rms_error_percent"] == noisy["rms_error_percent"]
    assert noisy["noise_std"] == 1e-5


def test_design_file_track_section(capsys, tmp_path):
    x = blwn((0, 5), 1e-3, 3.0, seed=1, fs=2000.0)
    np.save(tmp_path / "ref.npy", x)
    design = tmp_path / "design.toml"
    design.write_text(
        'fs = 2000.0\nmethod = "bdm"\n[plant]\nmodel = "avgA"\n'
        '[track]\nplant = "2.5A"\nreference = "ref.npy"\nhold = "none"\n'
        'pulse = { plant = "0.0A", hz = 0.5, duty = 0.5 }\n'
    )
    code, data, _ = track(capsys, str(design))
    assert code == 0
    assert data["plant"] == "2.5A" and data["hold"] == "none"
    assert data["pulse"] == {"plant": "0.0A", "freq_hz": 0.5, "duty": 0.5}
    assert data["reference"]["samples"] == x.size
    design.write_text('[plant]\nmodel = "avgA"\n[track]\nplnt = "2.5A"\n')
    code, out, err = track(capsys, str(design))
    assert code == 2 and "plnt" in err


def test_reference_not_at_rest(capsys, tmp_path):
    t = np.arange(4000) / 2000.0
    ref = tmp_path / "moving.npy"
    np.save(ref, 1e-3 * np.sin(2 * np.pi * t))
    code, out, err = track(capsys, "avgA", "--reference", str(ref))
    assert code == 2 and out == "" and "--taper" in err and "--init steady" in err
    assert err.count("\n") == 1
    code, tapered, _ = track(capsys, "avgA", "--reference", str(ref), "--taper", "0.5")
    assert code == 0 and tapered["reference"]["taper_s"] == 0.5
    code, as_is, err = track(capsys, "avgA", "--reference", str(ref), "--start-as-is")
    assert code == 0 and "warning" in err
    assert as_is["peak_error_percent"] > tapered["peak_error_percent"]  # the start spike
    offset = tmp_path / "offset.npy"
    np.save(offset, 1e-3 + 1e-4 * np.sin(2 * np.pi * t) ** 2)
    code, steady, _ = track(capsys, "avgA", "--reference", str(offset), "--init", "steady")
    assert code == 0 and steady["rms_error_percent"] < 0.5


@pytest.mark.parametrize("content", ["", "abc\n" * 30, "nan\n" * 30, "1,2\n" * 30])
def test_bad_reference_files(capsys, tmp_path, content):
    ref = tmp_path / "bad.csv"
    ref.write_text(content)
    saved = tmp_path / "run.csv"
    code, out, err = track(capsys, "avgA", "--reference", str(ref), "--save", str(saved))
    assert code == 2 and out == "" and err.startswith("ffgen: error:")
    assert err.count("\n") == 1 and not saved.exists()


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--pulse", "2.5A,1000,0.5"], "Nyquist"),
        (["--pulse", "2.5A,5000,0.5"], "Nyquist"),
        (["--pulse", "2.5A,0.5,2"], "duty"),
        (["--pulse", "2.5A,0.5"], "PLANT2,HZ,DUTY"),
        (["--pulse", "100/(s+100),0.5,0.5"], "different orders"),
        (["--blwn", "0-1500,0.001,2,0"], "Nyquist"),
        (["--blwn", "x-5"], "not a number"),
        (["--blwn", "0-5,0.001,2,zero"], "integer"),
        (["--noise", "-1"], "noise"),
        (["--reference", "/nonexistent/ref.csv"], "not found"),
        (["--plant", "s+1)"], "unbalanced"),
        (["--save", "run.txt"], ".csv or .npz"),
    ],
)
def test_bad_options(capsys, argv, message):
    code, out, err = track(capsys, "avgA", *argv)
    assert code == 2 and out == ""
    assert message in err and err.count("\n") == 1


def test_text_output(capsys):
    assert main(["track", "avgA", *SHORT]) == 0
    out = capsys.readouterr().out
    assert "RMS error (Eq. 41)" in out and "J1 delay" in out and "FEI delay" in out
