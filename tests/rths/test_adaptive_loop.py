"""The adaptive feedforward in the loops: ffgen track --adaptive and ffgen rths adaptive."""

import json

import numpy as np
import pytest

from ffgen import rths
from ffgen.analysis.metrics import convergence_time
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.cli import main
from ffgen.derive.design import design
from ffgen.designers.adaptive import design_adaptive
from ffgen.errors import RTHSError
from ffgen.rths import native
from ffgen.rths.frames import load_motion
from ffgen.rths.model import NOMINAL

FS = 2000.0
SHORT = ["--blwn", "0-5,0.000254,4,0"]
ADAPTIVE_KEYS = {
    "law",
    "theta0",
    "theta_end",
    "theta_ratio",
    "updates",
    "clipped",
    "convergence_s",
    "convergence_window_s",
    "final_level_percent",
}


def run_cli(capsys, *argv):
    code = main([*argv, "--format", "json"])
    out, err = capsys.readouterr()
    return code, (json.loads(out) if code == 0 else out), err


def test_track_adaptive_json(capsys, tmp_path):
    save = tmp_path / "run.csv"
    code, data, err = run_cli(
        capsys, "track", "avgA", "--adaptive", "--plant", "2.5A", *SHORT, "--save", str(save)
    )
    assert code == 0 and err == ""
    assert ADAPTIVE_KEYS <= set(data["adaptive"])
    adapt = data["adaptive"]
    assert len(adapt["theta0"]) == len(adapt["theta_end"]) == 4
    assert adapt["updates"] > 0 and adapt["clipped"] == 0
    assert data["frequency"] is None  # no fixed frequency response
    head = save.read_text().splitlines()[0].split(",")
    assert head[4:] == ["theta_0", "theta_1", "theta_2", "theta_3"]
    rows = np.loadtxt(save, delimiter=",", skiprows=1)
    assert rows.shape == (8000, 8)
    np.testing.assert_allclose(rows[-1, 4:], adapt["theta_end"], rtol=1e-15)


def test_track_adaptive_plot(capsys, tmp_path):
    plot = tmp_path / "theta.png"
    code = main(["track", "avgA", "--adaptive", *SHORT, "--plot", str(plot)])
    capsys.readouterr()
    assert code == 0 and plot.read_bytes()[:4] == b"\x89PNG"


@pytest.mark.parametrize(
    "bad, words",
    [
        (["--gain", "-1"], "gradient gain"),
        (["--law", "rls", "--forgetting", "0"], "forgetting factor"),
        (["--law", "rls", "--forgetting", "1.5"], "forgetting factor"),
        (["--bounds", "2,5"], "exclude the design coefficient"),
        (["--bounds", "0.2,0.9"], "exclude the design coefficient"),
    ],
)
def test_track_bad_tuning_exit_2_nothing_written(capsys, tmp_path, bad, words):
    save = tmp_path / "run.csv"
    code = main(["track", "avgA", "--adaptive", *bad, *SHORT, "--save", str(save)])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and words in err
    assert not save.exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--adaptive", "--lqg"], "without feedback"),
        (["--adaptive", "--feedback", "lqg"], "without feedback"),
        (["--adaptive", "--no-feedforward"], "--no-feedforward"),
        (["--gain", "0.3"], "need --adaptive"),
        (["--given", "2"], "--given"),
    ],
)
def test_track_refusals(capsys, argv, words):
    code = main(["track", "avgA", *argv, *SHORT])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and words in err


def _error_after(run, settle=4.0):
    keep = run.t >= settle
    return 100 * np.sqrt(np.sum(run.error[keep] ** 2) / np.sum(run.desired[keep] ** 2))


def test_adaptive_beats_fixed_on_a_constant_mismatched_plant():
    """avgA designs driving the 2.5A model: the adaptive one reaches the matched design's
    error (the 2.5A design on 2.5A, an independent simulation), the fixed one does not."""
    x = blwn((0.0, 5.0), 0.000254, 10.0, 0, FS)
    fixed = _error_after(simulate_tracking(design("avgA", fs=FS, accuracy=2), "2.5A", x, FS))
    matched = _error_after(simulate_tracking(design("2.5A", fs=FS, accuracy=2), "2.5A", x, FS))
    adf = design_adaptive("avgA", FS, gain=0.5, filter_hz=600.0)
    adaptive = _error_after(simulate_tracking(adf, "2.5A", x, FS))
    assert adaptive <= 1.1 * matched
    assert adaptive < 0.5 * fixed


def test_convergence_time_of_a_step_change():
    """An error of 10 % for 3 s, then 1 %: t_c is the end of the last 0.25 s window whose
    error exceeds 1.1 x the final level (1 %), found here window by window."""
    fs, w = 1000.0, 250
    t = np.arange(6000) / fs
    x = np.sin(2 * np.pi * 7 * t)
    e = np.where(t < 3.0, 0.1, 0.01) * x
    t_c, final = convergence_time(e, x, fs, 0.25)
    assert final == pytest.approx(1.0, rel=1e-9)
    ends = [
        j
        for j in range(w, t.size + 1)
        if 100 * np.sqrt(np.sum(e[j - w : j] ** 2) / np.sum(x[j - w : j] ** 2)) > 1.1
    ]
    assert 3.0 < t_c < 3.25
    assert t_c == pytest.approx(ends[-1] / fs, abs=1e-12)


@pytest.fixture(scope="module")
def short_motion(tmp_path_factory):
    motion = load_motion("elcentro")
    keep = motion.t <= 6.0  # the record is still until 5 s: one second of motion
    path = tmp_path_factory.mktemp("motion") / "short.npy"
    np.save(path, np.vstack([motion.t[keep], motion.ag[keep]]))
    return path


def test_rths_adaptive_runs_and_is_recorded(capsys, tmp_path, short_motion):
    out = tmp_path / "figs"
    code, data, err = run_cli(
        capsys,
        "rths",
        "--controller",
        "adaptive",
        "--motion",
        str(short_motion),
        "--out",
        str(out),
    )
    assert code == 0
    assert data["controller"] == "adaptive" and data["structure"] == "adapt"
    assert data["code"] in ("c", "python")
    assert data["adaptive"]["u_max"] == 3.8 and data["adaptive"]["given"] == 2
    record = data["nominal"]["adaptive"]
    assert record["clipped"] == 0 and len(record["theta_end"]) == 6
    assert data["nominal"]["J2_ratio"] < 1.3
    assert (out / "adaptive_theta.png").is_file()


@pytest.mark.skipif(not native.available(), reason="needs a C compiler and cffi")
def test_rths_adaptive_c_and_python_agree(short_motion):
    """The generated C (through cffi) and the generated Python of the adaptive controller give
    the same run to rounding (the loops sum the plant's step in other orders): the same J,
    updates and clipped counts, and theta after every sample."""
    runs = [
        rths.evaluate(["adaptive"], motion=str(short_motion), code=code) for code in ("c", "python")
    ]
    c, py = (r.controllers[0] for r in runs)
    assert (c["code"], py["code"]) == ("c", "python")
    jc, jp = ([v for v in r["nominal"]["J"] if v is not None] for r in (c, py))
    np.testing.assert_allclose(jc, jp, rtol=1e-9)
    for key in ("updates", "clipped"):
        assert c["nominal"]["adaptive"][key] == py["nominal"]["adaptive"][key]
    assert c["nominal"]["adaptive"]["updates"] > 0
    np.testing.assert_allclose(
        runs[0].traces["adaptive"]["theta"], runs[1].traces["adaptive"]["theta"], rtol=1e-9
    )


def test_named_plants_run_as_perturbed_runs(short_motion):
    """``plants=`` runs the given parameter sets: the control plant of k_e x 0.5 is the one
    built from those parameters."""
    soft = NOMINAL.scaled(k_e=0.5)
    assert soft.k_e == NOMINAL.k_e / 2 and soft.a3 == NOMINAL.a3
    result = rths.evaluate(["ideal"], motion=str(short_motion), plants=[soft])
    assert [r["params"]["k_e"] for r in result.controllers[0]["perturbed"]] == [soft.k_e]
    with pytest.raises(RTHSError, match="unknown plant parameter"):
        NOMINAL.scaled(m_e=2.0)


@pytest.mark.parametrize(
    "argv, words",
    [
        (["--controller", "adaptive", "--gain", "-1"], "gradient gain"),
        (["--controller", "adaptive", "--law", "rls", "--forgetting", "1.5"], "forgetting"),
        (["--controller", "adaptive+pi"], "no feedback"),
        (["--controller", "sample", "--gain", "0.2"], "adaptive"),
    ],
)
def test_rths_refusals(capsys, argv, words):
    code = main(["rths", *argv])
    out, err = capsys.readouterr()
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and words in err
