"""Controllers for the noisy, quantized benchmark loop: derivative sources in the loop, the
linear loop's stability, predictions against runs, and ``--controller auto``."""

import json
import math

import numpy as np
import pytest

from ffgen import rths
from ffgen.cli import main
from ffgen.derive.sources import design_sources
from ffgen.fit.regularized import fit_regularized
from ffgen.rths import auto
from ffgen.rths.benchmark import make_setup
from ffgen.rths.frames import load_case
from ffgen.rths.linear import closed_loop_matrix, loop_matrices, spectral_radius
from ffgen.rths.model import NOMINAL

FS = 4096.0
Q = 2.0**-18 / math.sqrt(12.0)


@pytest.fixture(scope="module")
def short_motion():
    """The first 12 s of El Centro (5 s at rest, then the strong motion)."""
    full = rths.load_motion("elcentro")
    keep = full.t <= 12.0
    return rths.GroundMotion(full.t[keep], full.ag[keep], name="elcentro-12s")


def _nominal(result, label):
    return next(c for c in result.controllers if c["controller"] == label)["nominal"]


def test_sources_run_alike_in_c_and_python(short_motion, tool):
    tool("gcc")
    src = design_sources(rths.control_plant(), FS, given=2, accuracy=2, lead="1/2", name="s2")
    ctrls = [rths.feedforward(src), rths.feedforward(src, "pi")]
    runs = {code: rths.evaluate(ctrls, motion=short_motion, code=code) for code in ("c", "python")}
    for c_res, py_res in zip(runs["c"].controllers, runs["python"].controllers):
        assert c_res["structure"] in ("src", "src+pi")
        assert np.allclose(c_res["nominal"]["J"], py_res["nominal"]["J"], rtol=1e-9)


def test_loop_feeds_the_integrators_velocity_and_acceleration(short_motion, tool):
    """The trace's v and a are the floor's: v is the derivative of y (a central difference
    of the recorded displacement), a the derivative of v."""
    tool("gcc")
    src = design_sources(rths.control_plant(), FS, given=2, name="s2")
    result = rths.evaluate([src], motion=short_motion)
    tr = result.traces["s2"]
    y, va = tr["y"][:, 0], tr["va"]
    v_fd = (y[2:] - y[:-2]) * FS / 2
    assert np.max(np.abs(v_fd - va[1:-1, 0])) < 1e-3 * np.max(np.abs(va[:, 0]))
    a_fd = (va[2:, 0] - va[:-2, 0]) * FS / 2
    assert np.sqrt(np.mean((a_fd - va[1:-1, 1]) ** 2)) < 0.05 * np.std(va[:, 1])


def test_unstable_loop_is_flagged_before_the_run(short_motion, tool):
    """A long FIR whose |G_FF G| is large at a few hundred Hz destabilizes the hybrid loop
    (the specimen force fed back): the linear loop says so, the run fails."""
    tool("gcc")
    long_fir = fit_regularized(
        rths.control_plant(),
        FS,
        taps=64,
        band=(0.0, 30.0),
        noise_rms=Q,
        noise_max=0.05,
        name="fir64",
    )
    short = fit_regularized(
        rths.control_plant(), FS, taps=6, band=(0.0, 8.0), noise_rms=Q, noise_max=0.3, name="fir6"
    )
    frame = load_case(1)
    assert spectral_radius(rths.feedforward(long_fir), frame, NOMINAL) > 1.0
    assert spectral_radius(rths.feedforward(short), frame, NOMINAL) < 1.0
    result = rths.evaluate([long_fir, short], motion=short_motion)
    assert _nominal(result, "fir64")["failed"] and not _nominal(result, "fir6")["failed"]


@pytest.mark.parametrize("which", ["sample", "src+pi", "fir+lqg"])
def test_closed_loop_matrix_is_the_loop(which, short_motion, tool):
    """Without noise and quantization the loop is linear: z_{k+1} = M z_k + E [ag_k, ag_k+1]
    reproduces the floor displacements the loop records."""
    tool("gcc")
    plant = rths.control_plant()
    if which == "sample":
        ctrl = rths.sample()
    elif which == "src+pi":
        ctrl = rths.feedforward(design_sources(plant, FS, given=2, lead="1/2", name="s2"), "pi")
    else:
        ctrl = rths.feedforward(
            fit_regularized(plant, FS, taps=6, band=(0.0, 8.0), noise_max=1e6, name="f6"), "lqg"
        )
    result = rths.evaluate([ctrl], motion=short_motion, noise=False, quantization=False)
    y_loop = result.traces[ctrl.label]["y"]
    frame = load_case(1)
    m, e = loop_matrices(ctrl, frame, NOMINAL)
    assert np.array_equal(m, closed_loop_matrix(ctrl, frame, NOMINAL))
    ag = short_motion.sampled(FS, 0.4)
    z = np.zeros(m.shape[0])
    y = np.zeros((y_loop.shape[0], 3))
    for k in range(y.shape[0]):
        y[k] = z[:3]
        z = m @ z + e @ ag[k : k + 2]
    assert np.max(np.abs(y - y_loop)) <= 1e-9 * np.max(np.abs(y_loop))


def test_predictions_follow_the_runs(tool):
    tool("gcc")
    plant = rths.control_plant()
    src = design_sources(plant, FS, given=2, accuracy=2, lead="1/2", name="s2")
    fir = fit_regularized(
        plant, FS, taps=6, band=(0.0, 8.0), noise_rms=Q, noise_max=0.3, name="fir6"
    )
    ctrls = [rths.sample(), rths.feedforward(src), rths.feedforward(fir, "pi")]
    result = rths.evaluate(["ideal"] + ctrls, case=1)
    ctx = auto.context(make_setup(case=1), check_plants=0)
    for ctrl in ctrls:
        measured = _nominal(result, ctrl.label)
        got = auto.predict(ctrl, ctx)
        assert got["J2_ratio"] == pytest.approx(measured["J2_ratio"], rel=0.05), ctrl.label
        assert got["J4_ratio"] == pytest.approx(measured["J4_ratio"], rel=0.05), ctrl.label


def test_cli_auto_chooses_and_meets_the_targets(tmp_path, capsys, short_motion, tool):
    tool("gcc")
    motion = tmp_path / "short.npy"
    np.save(motion, np.vstack([short_motion.t, short_motion.ag]))
    code = main(["rths", "--compare", "ideal,auto", "--motion", str(motion), "--format", "json"])
    assert code == 0
    data = json.loads(capsys.readouterr().out)
    choice = data["auto"][0]
    chosen = [c for c in choice["candidates"] if c["verdict"] == "chosen"]
    assert len(chosen) == 1 and choice["chosen"] == "auto:" + chosen[0]["label"]
    dropped = {c["label"] for c in choice["candidates"] if c["verdict"].startswith("dropped")}
    assert "bdm3" in dropped  # its command noise saturates the D/A
    run = next(c for c in data["controllers"] if c["controller"] == choice["chosen"])
    assert run["nominal"]["J2_ratio"] <= 1.2 and run["nominal"]["J4_ratio"] <= 1.3
    assert run["nominal"]["J"][0] <= 0.5
