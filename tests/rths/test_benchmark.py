"""The RTHS benchmark loop (ffgen.rths, ffgen rths): published figures, the ideal floor, the
exact RK4 map against a literal RK4, C against Python, executors, bad input."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

import ffgen
from ffgen import rths
from ffgen.cli import main
from ffgen.config.rths_files import read_external
from ffgen.errors import FFGenError, RTHSError
from ffgen.rths.model import DT, loop_model, reference_response

# Benchmark Table 3 (Silva et al. 2020): sample controller, El Centro x 0.4, J1..J9.
PUBLISHED = {
    1: [4.6, 10.4, 11.5, 36.1, 19.0, 32.3, 32.4, 14.8, 14.8],
    2: [4.6, 9.8, 11.1, 33.1, 17.1, 30.5, 30.5, 15.3, 15.2],
    3: [4.6, 9.1, 10.2, 49.9, 36.7, 49.8, 49.8, 35.5, 35.6],
    4: [4.6, 10.5, 11.3, 72.6, 35.2, 68.5, 68.7, 33.4, 33.3],
}


@pytest.fixture(scope="module")
def short_motion():
    """The first 12 s of El Centro (5 s at rest, then the strong motion): fast runs."""
    full = rths.load_motion("elcentro")
    keep = full.t <= 12.0
    return rths.GroundMotion(full.t[keep], full.ag[keep], name="elcentro-12s")


def _nominal(result, label):
    return next(c for c in result.controllers if c["controller"] == label)["nominal"]


# -- the published table and the floor ----------------------------------------------------------


@pytest.mark.parametrize("case", [1, 2, 3, 4])
def test_sample_controller_reproduces_table3(case, tool):
    tool("gcc")
    result = rths.evaluate(["sample"], case=case, motion="elcentro", intensity=0.4)
    J = result.controllers[0]["nominal"]["J"]
    assert result.controllers[0]["code"] == "c"
    assert np.max(np.abs(np.array(J) - PUBLISHED[case])) < 0.6, J


def test_ideal_floor_is_the_displacement_noise(tool):
    tool("gcc")
    result = rths.evaluate(["ideal"], case=1)
    rec = result.controllers[0]["nominal"]
    trace = result.traces["ideal"]
    # the sensor's noise RMS from its power (band-limited white noise), not from the samples
    noise_rms = math.sqrt(6.25e-14 / DT)
    expected = 100.0 * noise_rms / np.std(trace["y"][:, 0], ddof=1)
    assert rec["J"][1] == pytest.approx(expected, rel=0.01)
    assert rec["J2_ratio"] == 1.0 and rec["J4_ratio"] == 1.0
    assert rec["J"][1] == pytest.approx(2.53, abs=0.05)
    assert rec["J"][3] == pytest.approx(3.13, abs=0.1)


def test_control_plant_is_the_benchmark_loop():
    plant = rths.control_plant()
    assert (plant.n_poles, plant.n_zeros) == (5, 0)
    g, a1b0, a3, b2, k = 1.0261, 2.1283e13, 3.3, 9.9976e4, 1.19e6
    assert plant.dc_gain() == pytest.approx(g * a1b0 / (a1b0 + k * a3 * b2), rel=1e-12)


# -- the exact one-step map --------------------------------------------------------------------


def _literal_derivative(frame, p, x, u, f, ag):
    """The README's equations, written out: numerical substructure and control plant."""
    m_e, zeta = 29.13, 0.0097
    c_e = 2 * zeta * math.sqrt(p.k_e * m_e)
    MN, KN, CN = frame.M.copy(), frame.K.copy(), frame.C.copy()
    MN[0, 0] -= m_e
    KN[0, 0] -= p.k_e
    CN[0, 0] -= c_e
    y, v = x[:3], x[3:6]
    q, qd, F, xe, xed = x[6:]
    acc = np.linalg.solve(MN, -frame.M @ np.ones(3) * ag - np.array([f, 0, 0]) - CN @ v - KN @ y)
    qdd = 2.1283e13 * (1.0261 * u - xe) - p.beta1 * qd - p.beta2 * q
    Fd = q - 4.2297e6 * xed - p.a3 * F
    xedd = (F - c_e * xed - p.k_e * xe) / m_e
    return np.concatenate([v, acc, [qd, qdd, Fd, xed, xedd]])


def test_precomputed_map_is_one_literal_rk4_step():
    frame = rths.load_case(2)
    p = rths.Parameters(a3=2.9, beta1=421.0, beta2=1.02e5, k_e=1.2e6)
    model = loop_model(frame, p)
    rng = np.random.default_rng(7)
    scale = np.array([1e-3] * 3 + [1e-2] * 3 + [1e4, 1e6, 1e3, 1e-3, 1e-2])
    h = DT
    for _ in range(5):
        x = rng.standard_normal(11) * scale
        u, f, ag0, ag1 = rng.standard_normal(4) * [1e-3, 1e3, 1.0, 1.0]
        k1 = _literal_derivative(frame, p, x, u, f, ag0)
        k2 = _literal_derivative(frame, p, x + h / 2 * k1, u, f, (ag0 + ag1) / 2)
        k3 = _literal_derivative(frame, p, x + h / 2 * k2, u, f, (ag0 + ag1) / 2)
        k4 = _literal_derivative(frame, p, x + h * k3, u, f, ag1)
        literal = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        mapped = model.Ad @ x + model.Bd @ [u, f, ag0, ag1]
        assert np.all(np.abs(mapped - literal) <= 1e-9 * scale + 1e-12 * np.abs(literal))


def test_reference_is_the_exact_first_order_hold():
    from scipy.linalg import expm

    frame = rths.load_case(3)
    ag = np.sin(np.arange(3000) * 2 * np.pi * 3 * DT) * np.linspace(0, 1, 3000)
    A = np.zeros((6, 6))
    A[:3, 3:] = np.eye(3)
    A[3:, :3] = -np.linalg.solve(frame.M, frame.K)
    A[3:, 3:] = -np.linalg.solve(frame.M, frame.C)
    big = np.zeros((8, 8))
    big[:6, :6], big[:6, 6], big[6, 7] = A * DT, np.r_[np.zeros(3), -np.ones(3)] * DT, 1.0
    phi = expm(big)
    x, want = np.zeros(6), np.zeros((ag.size, 3))
    for k in range(ag.size):
        want[k] = x[:3]
        if k + 1 < ag.size:
            x = phi[:6, :6] @ x + (phi[:6, 6] - phi[:6, 7]) * ag[k] + phi[:6, 7] * ag[k + 1]
    got = reference_response(frame, ag)
    assert np.max(np.abs(got - want)) <= 1e-11 * np.max(np.abs(want))


# -- controllers and code paths ----------------------------------------------------------------


@pytest.mark.parametrize("controllers", [["sample"], ["bdm2+lqg", "avgA+pi"]])
def test_c_and_python_paths_agree(controllers, short_motion, tool):
    tool("gcc")
    runs = {
        code: rths.evaluate(controllers, motion=short_motion, code=code) for code in ("c", "python")
    }
    for c_result, py_result in zip(runs["c"].controllers, runs["python"].controllers):
        assert (c_result["code"], py_result["code"]) == ("c", "python")
        assert np.allclose(c_result["nominal"]["J"], py_result["nominal"]["J"], rtol=1e-9)
        assert c_result["nominal"]["saturation"] == py_result["nominal"]["saturation"]


def test_external_controller_equals_the_design_it_copies(tmp_path, short_motion, tool):
    tool("gcc")
    ff = rths.design_controller(method="bdm", accuracy=1)
    path = tmp_path / "copy.toml"
    path.write_text(f"b = {list(ff.b)!r}\na = {list(ff.a)!r}\nfs = 4096.0\n")
    ext = read_external(path)
    result = rths.evaluate([ff, ext], motion=short_motion)
    first, second = (c["nominal"]["J"] for c in result.controllers)
    assert first == second


def test_controller_at_another_rate_is_refused(tmp_path):
    with pytest.raises(RTHSError, match="2000 Hz"):
        rths.evaluate([ffgen.design("avgA", fs=2000.0)])
    path = tmp_path / "slow.toml"
    path.write_text("fs = 2000.0\nb = [1.0]\n")
    with pytest.raises(RTHSError, match="4096"):
        read_external(path)


def test_capacity_is_a_result_and_exit_status_3(tmp_path, short_motion, capsys, tool):
    tool("gcc")
    result = rths.evaluate(["ideal"], motion=short_motion, intensity=2.0)
    rec = result.controllers[0]["nominal"]
    assert rec["failed"] and rec["J"] is not None and rec["peak_force_N"] >= 8900
    assert 5.0 < rec["failure"]["time_s"] < 12.0
    motion = tmp_path / "m.npy"
    np.save(motion, np.vstack([short_motion.t, short_motion.ag]))
    status = main(
        [
            "rths",
            "--controller",
            "ideal",
            "--motion",
            str(motion),
            "--intensity",
            "2",
            "--format",
            "json",
        ]
    )
    data = json.loads(capsys.readouterr().out)
    assert status == 3 and data["nominal"]["failed"] is True


# -- Monte Carlo and executors -----------------------------------------------------------------


def test_perturbed_runs_are_seeded_and_summarized(short_motion, tool):
    tool("gcc")
    a = rths.evaluate(["sample"], motion=short_motion, perturbed=3, seed=5).to_dict()
    b = rths.evaluate(["sample"], motion=short_motion, perturbed=3, seed=6).to_dict()
    params = [run["params"] for run in a["perturbed"]]
    assert len(params) == 3 and params != [run["params"] for run in b["perturbed"]]
    assert all(p != rths.NOMINAL.to_dict() for p in params)
    assert a["summary"]["runs"] == 4
    js = np.array([a["nominal"]["J"]] + [run["J"] for run in a["perturbed"]])
    assert np.allclose(a["summary"]["J"]["mean"], js.mean(axis=0))
    assert np.allclose(a["summary"]["J"]["worst"], js.max(axis=0))


@pytest.mark.slow
def test_executors_give_the_same_bytes(short_motion, tool):
    tool("gcc")
    LocalCluster = pytest.importorskip("dask.distributed").LocalCluster
    kwargs = dict(motion=short_motion, perturbed=3, seed=2)
    dump = lambda r: json.dumps(r.to_dict(), allow_nan=False)  # noqa: E731
    serial = dump(rths.evaluate(["sample", "bdm1"], **kwargs))
    assert dump(rths.evaluate(["sample", "bdm1"], jobs=2, **kwargs)) == serial
    with LocalCluster(
        n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
    ) as cluster:
        assert (
            dump(rths.evaluate(["sample", "bdm1"], executor="dask", scheduler=cluster, **kwargs))
            == serial
        )


# -- the command line ----------------------------------------------------------------------------


def test_cli_json_and_figures(tmp_path, capsys, short_motion, tool):
    tool("gcc")
    motion = tmp_path / "m.csv"
    motion.write_text(
        "\n".join(
            ",".join(repr(float(v)) for v in row) for row in (short_motion.t, short_motion.ag)
        )
    )
    out = tmp_path / "figs"
    status = main(
        [
            "rths",
            "--compare",
            "sample,ideal",
            "--motion",
            str(motion),
            "--out",
            str(out),
            "--format",
            "json",
        ]
    )
    data = json.loads(capsys.readouterr().out)
    assert status == 0
    assert data["case"] == 1 and data["motion"] == "m" and len(data["controllers"]) == 2
    for entry in data["controllers"]:
        assert {"controller", "code", "nominal", "perturbed", "summary"} <= set(entry)
        assert {"J", "peak_force_N", "failed"} <= set(entry["nominal"])
        assert len(entry["nominal"]["J"]) == 9
    names = sorted(p.name for p in out.iterdir())
    assert names == [
        "J_compare.png",
        "ideal_error.png",
        "ideal_tracking.png",
        "sample_error.png",
        "sample_tracking.png",
    ]


def _write(path: Path, text: str) -> str:
    path.write_text(text)
    return str(path)


def _bad_inputs(tmp):
    np.save(tmp / "three.npy", np.zeros((3, 10)))
    K = np.diag([1.0e6, 2.0e7, 2.0e7])  # floor 1 softer than the specimen's k_e
    return {
        "case": ["--case", "7"],
        "motion": ["--motion", "nowhere"],
        "layout": ["--motion", str(tmp / "three.npy")],
        "non-finite": ["--motion", _write(tmp / "nan.csv", "0,0.1,0.2\n0,nan,0\n")],
        "intensity": ["--intensity", "0"],
        "perturbed": ["--perturbed", "-1"],
        "frame": [
            "--frame",
            _write(
                tmp / "soft.toml",
                f"M = {(1e3 * np.eye(3)).tolist()!r}\n"
                f"K = {K.tolist()!r}\nC = {(1e4 * np.eye(3)).tolist()!r}\n",
            ),
        ],
        "fs": ["--controller", _write(tmp / "slow.toml", "fs = 2000.0\nb = [1.0]\n")],
        "design-fs": [
            "--controller",
            _write(tmp / "design.toml", 'fs = 2000.0\n[plant]\nmodel = "avgA"\n'),
        ],
        "scheduler": ["--executor", "dask", "--scheduler", "tcp://127.0.0.1:9"],
    }


def _status(argv) -> int:
    """main's exit status, also when argparse exits on a bad option value."""
    try:
        return main(argv)
    except SystemExit as exc:
        return exc.code


@pytest.mark.parametrize(
    "what",
    [
        "case",
        "motion",
        "layout",
        "non-finite",
        "intensity",
        "perturbed",
        "frame",
        "fs",
        "design-fs",
        "scheduler",
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(what, tmp_path, capsys):
    out = tmp_path / "out"
    assert _status(["rths", *_bad_inputs(tmp_path)[what], "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ffgen: error:") and err.count("\n") == 1, err
    assert not out.exists()


def test_api_errors_are_typed():
    for kwargs in (
        dict(case=5),
        dict(motion="mars"),
        dict(intensity=-1.0),
        dict(perturbed=-1),
        dict(seed=-3),
        dict(jobs=0),
        dict(code="fortran"),
    ):
        with pytest.raises(RTHSError):
            rths.evaluate(["sample"], **kwargs)
    assert issubclass(RTHSError, FFGenError) and issubclass(RTHSError, ValueError)


@pytest.mark.parametrize(
    "t, ag, match",
    [
        (np.arange(4000) / 1000.0, np.zeros(4000), "zero everywhere"),
        (np.array([0.0, 0.001]), np.array([0.1, 0.2]), "less than the 1 s"),
    ],
)
def test_motions_without_meaning_for_the_criteria_are_refused(t, ag, match, tmp_path, capsys):
    """An all-zero or two-sample motion gave J2 1633 % or 69 739 % with status ok."""
    with pytest.raises(RTHSError, match=match):
        rths.GroundMotion(t, ag, name="bad")
    path = tmp_path / "bad.npy"
    np.save(path, np.vstack([t, ag]))
    assert main(["rths", "--motion", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err
