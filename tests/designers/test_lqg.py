"""LQG feedback (ffgen.designers.lqg): gains, stability, tracking benefit, bad input.

Expected values come from independent computations: Riccati recursions iterated to
convergence (not scipy's DARE solver), closed-loop characteristic polynomials from transfer
functions (not the state-space eigenvalues the module computes), and a plain simulation loop
written here with scipy's own ZOH discretization.
"""

import json

import numpy as np
import pytest
from scipy import signal

import ffgen
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.derive.plant import Plant
from ffgen.designers.lqg import DEFAULT_WEIGHTS, LQGController, design_lqg
from ffgen.errors import EvaluationError

FS = 2000.0
G0 = 1.6e7 / (151.7 * 1.061e5)  # static gain of avgA (Eq. 40); the weights are rescaled by it


@pytest.fixture(scope="module")
def lqg():
    return design_lqg(Plant.builtin("avgA"), FS)


def track(ff, plant, desired, feedback=None, **kw):
    """Measured displacement of the virtual tracking test (ZOH, Fig. 3 loop)."""
    return simulate_tracking(ff, plant, desired, FS, feedback=feedback, **kw).measured


def rms_percent(r, y):
    return 100.0 * np.sqrt(np.sum((r - y) ** 2) / np.sum(r**2))


# -- gains ------------------------------------------------------------------------------------
def test_lqr_gain_matches_value_iteration(lqg):
    A, B, C = np.array(lqg.A), np.array(lqg.B)[:, None], np.array(lqg.C)[None, :]
    q, r = DEFAULT_WEIGHTS["q"], DEFAULT_WEIGHTS["r"] * G0**2
    Q = q * C.T @ C + 1e-9 * q * (C @ C.T).item() * np.eye(3)
    P = Q.copy()
    for _ in range(20000):  # Riccati difference equation backwards to steady state
        K = np.linalg.solve(r + B.T @ P @ B, B.T @ P @ A)
        P = Q + A.T @ P @ (A - B @ K)
    np.testing.assert_allclose(lqg.K, K.ravel(), rtol=1e-7)


def test_kalman_gain_matches_covariance_iteration(lqg):
    A, B, C = np.array(lqg.A), np.array(lqg.B)[:, None], np.array(lqg.C)[None, :]
    Aa = np.block([[A, B], [np.zeros((1, 3)), np.ones((1, 1))]])
    Ca = np.hstack([C, [[0.0]]])
    w = DEFAULT_WEIGHTS["process_noise"] / G0**2
    W = np.diag([1e-9 * w] * 3 + [w])
    V = DEFAULT_WEIGHTS["measurement_noise"]
    S = np.eye(4)
    for _ in range(200000):  # prior covariance of the Kalman filter, run to steady state
        L = S @ Ca.T / ((Ca @ S @ Ca.T).item() + V)
        S = Aa @ (S - L @ Ca @ S) @ Aa.T + W
    L = S @ Ca.T / ((Ca @ S @ Ca.T).item() + V)
    np.testing.assert_allclose(lqg.L, L.ravel(), rtol=1e-6)


def test_discrete_plant_matches_the_continuous_model(lqg):
    # The balanced discrete model must have the continuous plant's response times the ZOH.
    f = np.array([1.0, 10.0, 40.0, 200.0])
    z = np.exp(2j * np.pi * f / FS)
    A, B, C = np.array(lqg.A), np.array(lqg.B), np.array(lqg.C)
    got = np.array([C @ np.linalg.solve(zz * np.eye(3) - A, B) for zz in z])
    dplant = signal.cont2discrete(
        (Plant.builtin("avgA").num_float, Plant.builtin("avgA").den_float), 1 / FS, method="zoh"
    )
    want = np.polyval(dplant[0].ravel(), z) / np.polyval(dplant[1], z)
    np.testing.assert_allclose(got, want, rtol=1e-9)


# -- stability --------------------------------------------------------------------------------
def characteristic_roots(lqg, plant):
    """Closed-loop poles from transfer functions: 1 - G(z) C(z) = 0 with u = C(z) y."""
    comp_num, comp_den = signal.ss2tf(
        np.array(lqg.Ac), np.array(lqg.Bc)[:, None], np.array(lqg.Cc)[None, :], np.array([[lqg.Dc]])
    )
    g_num, g_den, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / FS, "zoh")
    poly = np.polysub(np.polymul(g_den, comp_den), np.polymul(g_num.ravel(), comp_num.ravel()))
    return np.roots(poly)


@pytest.mark.parametrize("name", ["avgA", "0.0A", "2.5A"])
def test_closed_loop_stable_for_all_identified_models(lqg, name):
    plant = Plant.builtin(name)
    roots = characteristic_roots(lqg, plant)
    assert np.max(np.abs(roots)) < 0.99
    # and the module's own state-space eigenvalues agree with the polynomial roots
    np.testing.assert_allclose(
        np.sort_complex(lqg.closed_loop_poles(plant)), np.sort_complex(roots), atol=1e-6
    )


# -- tracking ---------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def reference():
    return blwn((0.0, 5.0), 0.254e-3, 8.0, seed=3, fs=FS)


@pytest.mark.parametrize("true_plant", ["2.5A", "0.0A"])
def test_lqg_reduces_rms_error_on_mismatched_plant(lqg, reference, true_plant):
    ff = ffgen.design("avgA", FS, method="bdm", accuracy=2)
    plant = Plant.builtin(true_plant)
    alone = rms_percent(reference, track(ff, plant, reference))
    with_lqg = rms_percent(reference, track(ff, plant, reference, lqg))
    assert alone > 1.0  # the mismatch is visible (paper: 2.21 % with the avgA controller)
    assert with_lqg < 0.7 * alone


def test_lqg_removes_a_steady_state_error(lqg):
    # Integral action: a held displacement on a plant whose DC gain differs from the model's.
    ff = ffgen.design("avgA", FS, method="bdm", accuracy=2)
    t = np.arange(int(3 * FS)) / FS
    s = np.clip(t / 0.5, 0, 1)
    desired = 1e-3 * s**3 * (10 - 15 * s + 6 * s**2)
    plant = Plant.from_string("1.5e7/((s+151.7)*(s^2+250.4*s+1.061e5))")  # 6 % low gain
    alone = track(ff, plant, desired)
    y = track(ff, plant, desired, lqg)
    assert abs(alone[-1] - 1e-3) > 5e-5
    assert abs(y[-1] - 1e-3) < 1e-9


def test_no_error_no_correction(lqg):
    lqg.reset(0.0)
    assert [lqg.step(2e-3, 2e-3) for _ in range(50)] == [0.0] * 50


def test_reset_restarts_the_sequence(lqg):
    rng = np.random.default_rng(0)
    d, y = rng.standard_normal(100), rng.standard_normal(100)
    first = lqg.run(d, y)
    lqg.step(1.0, 0.0)
    lqg.reset(0.5)
    assert [lqg.step(a, b) for a, b in zip(d, y)] == first


def test_step_is_the_state_space_compensator(lqg):
    # Compare with scipy's dlsim of (Ac, Bc, Cc, Dc) driven by m = measured - desired.
    rng = np.random.default_rng(1)
    d, y = rng.standard_normal(200), rng.standard_normal(200)
    sys = (
        np.array(lqg.Ac),
        np.array(lqg.Bc)[:, None],
        np.array(lqg.Cc)[None, :],
        np.array([[lqg.Dc]]),
        1 / FS,
    )
    _, want, _ = signal.dlsim(sys, y - d)
    np.testing.assert_allclose(lqg.run(d, y), want.ravel(), rtol=1e-10, atol=1e-12)


def test_to_dict_is_json_ready(lqg):
    data = json.loads(json.dumps(lqg.to_dict(), allow_nan=False))
    assert data["n_states"] == 4 and data["closed_loop_spectral_radius"] < 1
    assert data["weights"] == DEFAULT_WEIGHTS
    assert isinstance(lqg, LQGController)


def test_stiffer_weights_track_better(reference):
    ff = ffgen.design("avgA", FS, method="bdm", accuracy=2)
    plant = Plant.builtin("2.5A")
    soft = design_lqg("avgA", FS, process_noise=1e-4)
    stiff = design_lqg("avgA", FS, process_noise=1e-2)
    assert rms_percent(reference, track(ff, plant, reference, stiff)) < rms_percent(
        reference, track(ff, plant, reference, soft)
    )


def test_lqg_helps_during_a_current_pulse_and_with_sensor_noise(lqg, reference):
    # avgA controller, specimen switching 0.0 A <-> 2.5 A at 0.5 Hz, 50 % duty (Table 3);
    # 1 um RMS noise on the fed-back measurement.
    ff = ffgen.design("avgA", FS, method="bdm", accuracy=2)
    pulse = (Plant.builtin("2.5A"), 0.5, 0.5)
    base = Plant.builtin("0.0A")
    alone = rms_percent(reference, track(ff, base, reference, pulse=pulse))
    noisy = rms_percent(
        reference, track(ff, base, reference, lqg, pulse=pulse, noise_std=1e-6, seed=2)
    )
    assert noisy < 0.7 * alone


# -- bad input --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "model",
    [
        "(s+1)*(s+2)/(s+3)",  # improper
        "(s+1)/(s+3)",  # biproper: measured_i would depend on command i
        "5",  # static gain
    ],
)
def test_plant_the_lqg_cannot_use(model):
    with pytest.raises(EvaluationError, match="LQG"):
        design_lqg(model, FS)


def test_hidden_unstable_mode_is_refused():
    # (s-1) cancels: the unstable mode is unobservable, no stabilizing Kalman filter exists.
    plant = Plant.from_coeffs([1, -1], np.polymul([1, -1], [1, 5, 6]))
    with pytest.raises(EvaluationError, match="LQG"):
        design_lqg(plant, FS)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(q=0.0),
        dict(r=-1.0),
        dict(process_noise=float("nan")),
        dict(measurement_noise=float("inf")),
        dict(q=True),
        dict(q="1"),
    ],
)
def test_bad_weights(kwargs):
    with pytest.raises(EvaluationError):
        design_lqg("avgA", FS, **kwargs)


@pytest.mark.parametrize("fs", [0.0, -2000.0, float("nan")])
def test_bad_fs(fs):
    with pytest.raises(EvaluationError):
        design_lqg("avgA", fs)


def test_unknown_plant_is_an_evaluation_error():
    with pytest.raises(EvaluationError):
        design_lqg(object(), FS)


def test_margins_match_the_transfer_function_loop(lqg):
    # Loop gain -C(z) G(z) from scipy transfer functions at the reported crossover.
    plant = Plant.builtin("2.5A")
    m = lqg.margins(plant)
    comp_num, comp_den = signal.ss2tf(
        np.array(lqg.Ac), np.array(lqg.Bc)[:, None], np.array(lqg.Cc)[None, :], np.array([[lqg.Dc]])
    )
    g_num, g_den, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / FS, "zoh")
    z = np.exp(2j * np.pi * m["crossover_hz"] / FS)
    loop = -(
        np.polyval(comp_num.ravel(), z)
        / np.polyval(comp_den, z)
        * np.polyval(g_num.ravel(), z)
        / np.polyval(g_den, z)
    )
    assert abs(loop) == pytest.approx(1.0, abs=0.01)
    assert m["phase_margin_deg"] == pytest.approx(180 + np.degrees(np.angle(loop)), abs=0.5)
    assert 45 < m["phase_margin_deg"] < 120 and m["peak_sensitivity"] < 2


def test_loop_does_not_depend_on_command_units_or_fs(lqg):
    # The same plant in other command units (x10) gets a compensator 10x smaller: same loop.
    scaled = design_lqg("1.6e8/((s+151.7)*(s^2+250.4*s+1.061e5))", FS)
    f = np.array([0.5, 5.0, 12.0, 40.0])
    np.testing.assert_allclose(10 * scaled.freqresp(f), lqg.freqresp(f), rtol=1e-6)
    # and about the same crossover at other sampling rates
    for fs in (1000.0, 4096.0):
        other = design_lqg("avgA", fs).margins()["crossover_hz"]
        assert other == pytest.approx(lqg.margins()["crossover_hz"], rel=0.05)


@pytest.mark.parametrize("hold", ["zoh", "none"])
def test_tracking_response_matches_a_steady_state_sine_simulation(hold):
    """y/r of tracking_response against the time-domain loop of ffgen.analysis.simulate (independent
    code path): amplitude and phase of the last cycles of a 7 Hz sine on a mismatched plant."""
    fs, f0 = 2000.0, 7.0
    ff = ffgen.design("avgA", fs=fs)
    lqg = design_lqg(Plant.builtin("avgA"), fs)
    t = np.arange(int(6 * fs)) / fs
    r = 1e-3 * np.sin(2 * np.pi * f0 * t) * np.minimum(1.0, t / 1.0) ** 3  # from rest
    run = simulate_tracking(ff, Plant.builtin("2.5A"), r, fs, hold=hold, feedback=lqg)
    tail = slice(int(4 * fs), None)  # whole cycles of 7 Hz in the last 2 s
    e = np.exp(-2j * np.pi * f0 * t[tail])
    measured = np.sum(run.measured[tail] * e) / np.sum(run.desired[tail] * e)
    expected = lqg.tracking_response(ff, Plant.builtin("2.5A"), [f0], hold=hold)[0]
    assert abs(measured / expected - 1) < 1e-4
