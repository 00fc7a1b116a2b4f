"""Virtual tracking simulation: hold models, switching specimen, feedback, noise."""

import json
import math
import tracemalloc
import warnings

import numpy as np
import pytest
from scipy import signal
from scipy.integrate import solve_ivp

from ffgen.analysis import plant_sampling, signals
from ffgen.analysis.current_pulse import pulse_schedule
from ffgen.analysis.metrics import fei
from ffgen.analysis.plant_sampling import common_state_space, discretize_plant, sampled_freqresp
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking, write_run
from ffgen.cli import main
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.errors import EvaluationError, FFGenWarning
from ffgen.files import atomic as atomic_module

FS = 2000.0
AVG = Plant.builtin("avgA")
P00 = Plant.builtin("0.0A")
P25 = Plant.builtin("2.5A")


def bdm2(plant, fs):
    """Eq. 34 of the paper, by hand: G_FF = a0 + a1 s + a2 s^2 + a3 s^3 with the BDM-2
    stencils of Table 1."""
    k = float(plant.num[0])
    a3, a2, a1, a0 = (float(c) / k for c in plant.den)
    dt = 1.0 / fs
    b = (
        a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
        -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
        a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
        -a2 / dt**2 - 7 * a3 / dt**3,
        3 * a3 / (2 * dt**3),
    )
    return DiscreteFeedforward(
        b=b,
        a=(1.0,),
        fs=fs,
        method="bdm",
        plant=plant,
        name=f"bdm2_{plant.name.replace('.', 'p')}",
        target_num=plant.den,
        target_den=plant.num,
    )


def steady_sine_fit(y, fs, f, cycles):
    """Amplitude and phase (rad) of the last `cycles` periods of y, by least squares."""
    n = int(round(cycles * fs / f))
    t = np.arange(len(y))[-n:] / fs
    basis = np.column_stack([np.sin(2 * np.pi * f * t), np.cos(2 * np.pi * f * t)])
    s, c = np.linalg.lstsq(basis, y[-n:], rcond=None)[0]
    return math.hypot(s, c), math.atan2(c, s)


@pytest.mark.parametrize("f", [1.0, 13.0, 40.0, 200.0])
def test_no_hold_reproduces_g_at_the_warped_frequency(f):
    t = np.arange(int(1.5 * FS)) / FS
    u = np.sin(2 * np.pi * f * t)
    run = simulate_tracking(None, AVG, u, FS, hold="none")
    amplitude, phase = steady_sine_fit(run.measured, FS, f, cycles=max(1, int(f / 2)))
    f_c = FS / math.pi * math.tan(math.pi * f / FS)
    g = complex(AVG.freqresp(f_c))
    assert amplitude == pytest.approx(abs(g), rel=1e-7)
    assert phase == pytest.approx(math.atan2(g.imag, g.real), abs=1e-7)
    if f >= 40:  # the warping is real: G at the unwarped frequency is measurably different
        assert abs(abs(complex(AVG.freqresp(f))) - amplitude) > 1e-4 * amplitude


def test_zoh_matches_scipy_zoh_equivalent():
    x = blwn((0, 30), 1e-3, 3.0, seed=1, fs=FS)
    run = simulate_tracking(None, AVG, x, FS, hold="zoh")
    num, den, _ = signal.cont2discrete((AVG.num_float, AVG.den_float), 1 / FS, method="zoh")
    expected = signal.lfilter(num.ravel(), den, x)
    assert np.max(np.abs(run.measured - expected)) < 1e-9 * np.max(np.abs(expected))
    f = np.array([0.5, 10.0, 50.0])
    _, h = signal.freqz(num.ravel(), den, worN=2 * np.pi * f / FS)
    assert np.allclose(sampled_freqresp(AVG, FS, f, "zoh"), h, rtol=1e-9)


def test_zoh_costs_half_a_sample_no_hold_does_not():
    x = blwn((0, 5), 0.254e-3, 20.0, seed=0, fs=FS)
    ff = bdm2(AVG, FS)
    zoh = simulate_tracking(ff, AVG, x, FS, hold="zoh")
    none = simulate_tracking(ff, AVG, x, FS, hold="none")
    assert fei(x, zoh.measured, FS)["delay_ms"] == pytest.approx(500 / FS, abs=0.02)
    assert abs(fei(x, none.measured, FS)["delay_ms"]) < 0.02
    open_loop = simulate_tracking(None, AVG, x, FS, hold="none")
    assert none.metrics()["rms_error_percent"] < 0.2 < 10 < open_loop.metrics()["rms_error_percent"]
    assert none.metrics()["rms_error_percent"] < zoh.metrics()["rms_error_percent"]


def test_command_is_the_controller_output():
    x = blwn((0, 5), 1e-3, 2.0, seed=2, fs=FS)
    ff = bdm2(AVG, FS)
    run = simulate_tracking(ff, AVG, x, FS)
    assert np.allclose(run.command, np.convolve(x, ff.b)[: x.size], rtol=0, atol=1e-15)
    assert np.array_equal(run.desired, x)
    assert run.t[1] == pytest.approx(1 / FS)


def _piecewise_reference(plants, schedule, u, fs):
    """Independent check: integrate y''' = -a1 y'' - a2 y' - a3 y + b0 u in physical
    coordinates with solve_ivp, one ZOH interval at a time, switching the coefficients."""
    coeffs = [(p.den_float / p.den_float[0], p.num_float[0] / p.den_float[0]) for p in plants]
    state = np.zeros(3)
    out = np.empty(len(u))
    for i in range(len(u)):
        out[i] = state[0]
        den, b0 = coeffs[schedule[i]]

        def rhs(_, s, den=den, b0=b0, ui=u[i]):
            return [s[1], s[2], -den[1] * s[2] - den[2] * s[1] - den[3] * s[0] + b0 * ui]

        state = solve_ivp(rhs, (0, 1 / fs), state, method="DOP853", rtol=1e-11, atol=1e-16).y[:, -1]
    return out


def test_pulse_state_continuity_against_piecewise_integration():
    fs = 500.0
    x = blwn((0, 10), 1e-3, 0.8, seed=4, fs=fs, taper_s=0.1)
    run = simulate_tracking(None, P00, x, fs, pulse=(P25, 5.0, 0.5))
    schedule = pulse_schedule(x.size, fs, 5.0, 0.5)
    assert np.array_equal(run.plant_index, schedule)
    assert schedule[0] == 1 and schedule.sum() == pytest.approx(x.size / 2, abs=50)
    expected = _piecewise_reference([P00, P25], schedule, x, fs)
    assert np.max(np.abs(run.measured - expected)) < 1e-7 * np.max(np.abs(expected))


def test_no_jump_at_a_switch_for_models_with_zeros():
    g1 = Plant.from_string("2e4*(s+300)/((s+100)*(s^2+120*s+6e4))", "z1")
    g2 = Plant.from_string("1e4*(s+900)/((s+80)*(s^2+200*s+1.1e5))", "z2")
    t = np.arange(4000) / FS
    x = np.sin(2 * np.pi * 1.0 * t) ** 2 * 1e-3
    for hold in ("zoh", "none"):
        run = simulate_tracking(None, g1, x, FS, hold=hold, pulse=(g2, 2.0, 0.5))
        steps = np.abs(np.diff(run.measured))
        switches = np.flatnonzero(np.diff(run.plant_index)) + 1
        assert switches.size >= 4
        typical = np.max(steps)
        for s in switches:
            assert steps[s - 1] < 1.01 * max(steps[s - 2], steps[s]) + 1e-3 * typical


def test_common_coordinates():
    (a1, b1, c1, d1), (a2, b2, c2, d2) = common_state_space([P00, P25])[0]
    assert np.array_equal(c1, c2) and d1[0, 0] == d2[0, 0] == 0
    for p, (A, B, C, D) in ((P00, (a1, b1, c1, d1)), (P25, (a2, b2, c2, d2))):
        s = 2j * np.pi * 7.0
        g = (C @ np.linalg.solve(s * np.eye(3) - A, B))[0, 0] + D[0, 0]
        assert g == pytest.approx(complex(p.freqresp(7.0)), rel=1e-12)
    assert common_state_space([P00, P25])[1] == "physical"
    with pytest.raises(EvaluationError, match="different orders"):
        common_state_space([AVG, Plant.from_string("1e4/((s+100)*(s+100))")])


class Proportional:
    def __init__(self, k):
        self.k = k
        self.resets = []

    def reset(self, x0=0.0):
        self.resets.append(x0)

    def step(self, desired, measured):
        return self.k * (desired - measured)


@pytest.mark.parametrize("hold", ["zoh", "none"])
def test_feedback_loop_matches_closed_loop_transfer_function(hold):
    k = 0.4
    x = blwn((0, 20), 1e-3, 2.0, seed=3, fs=FS)
    fb = Proportional(k)
    run = simulate_tracking(None, AVG, x, FS, hold=hold, feedback=fb)
    method = "zoh" if hold == "zoh" else "bilinear"
    num, den, _ = signal.cont2discrete((AVG.num_float, AVG.den_float), 1 / FS, method=method)
    num = num.ravel()
    if hold == "none":  # measured_i = y_{i-1}: u = x + k (x - z^-1 y)
        fb_num = np.concatenate([[0.0], num])
        den_cl = np.concatenate([den, [0.0]]) + k * fb_num
        num_cl = np.concatenate([num, [0.0]])
    else:  # ZOH: y_i does not depend on u_i, measured_i = y_i
        den_cl = den + k * num
        num_cl = num
    expected = signal.lfilter(num_cl, den_cl, (1 + k) * x)
    assert np.max(np.abs(run.measured - expected)) < 1e-9 * np.max(np.abs(expected))
    assert fb.resets == [0.0]


def test_feedback_with_pulse_matches_open_loop_when_it_does_nothing():
    x = blwn((0, 15), 1e-3, 3.0, seed=5, fs=FS)
    ff = bdm2(AVG, FS)
    for hold in ("zoh", "none"):
        open_run = simulate_tracking(ff, P00, x, FS, hold=hold, pulse=(P25, 0.5, 0.5))
        loop_run = simulate_tracking(
            ff, P00, x, FS, hold=hold, pulse=(P25, 0.5, 0.5), feedback=Proportional(0.0)
        )
        assert np.max(np.abs(open_run.measured - loop_run.measured)) < 1e-12 * 1e-3


def test_noise_reaches_the_feedback_only():
    x = blwn((0, 5), 1e-3, 5.0, seed=0, fs=FS)
    clean = simulate_tracking(None, AVG, x, FS, feedback=Proportional(0.0))
    noisy = simulate_tracking(None, AVG, x, FS, feedback=Proportional(0.0), noise_std=1e-5, seed=1)
    assert np.array_equal(clean.measured, noisy.measured)  # no effect through a zero gain
    assert np.std(noisy.sensor - noisy.measured) == pytest.approx(1e-5, rel=0.05)
    fed_back = simulate_tracking(
        None, AVG, x, FS, feedback=Proportional(0.5), noise_std=1e-5, seed=1
    )
    assert not np.array_equal(fed_back.measured, clean.measured)
    assert fed_back.metrics()["rms_error_percent"] == pytest.approx(
        100 * np.sqrt(np.sum(fed_back.error**2) / np.sum(x**2))
    )


def test_steady_initialisation_holds_a_constant_reference():
    x = np.full(2000, 2e-3)
    ff = bdm2(AVG, FS)
    steady = simulate_tracking(ff, AVG, x, FS, initial="steady")
    # BDM sum(b) = a0 = 1/G(0): the loop gain at DC is one, so nothing moves
    assert np.max(np.abs(steady.measured - 2e-3)) < 1e-12
    rest = simulate_tracking(ff, AVG, x, FS, initial="rest")
    assert np.max(np.abs(rest.measured - 2e-3)) > 1e-3


def test_bad_input():
    x = blwn((0, 5), 1e-3, 1.0, seed=0, fs=FS)
    ff = bdm2(AVG, FS)
    with pytest.raises(EvaluationError, match="Nyquist"):
        simulate_tracking(ff, AVG, x, FS, pulse=(P25, 1000.0, 0.5))
    with pytest.raises(EvaluationError, match="duty"):
        simulate_tracking(ff, AVG, x, FS, pulse=(P25, 1.0, 1.5))
    with pytest.raises(EvaluationError, match="designed for"):
        simulate_tracking(ff, AVG, x, 1000.0)
    with pytest.raises(EvaluationError, match="NaN"):
        simulate_tracking(ff, AVG, np.array([0.0, np.nan, 1.0]), FS)
    with pytest.raises(EvaluationError, match="one column"):
        simulate_tracking(ff, AVG, np.zeros((10, 2)), FS)
    with pytest.raises(EvaluationError, match="hold"):
        simulate_tracking(ff, AVG, x, FS, hold="foh")
    with pytest.raises(EvaluationError, match="unstable"):
        simulate_tracking(None, Plant.from_string("1/(s-1)"), x, FS)
    with pytest.raises(EvaluationError, match="different orders"):
        simulate_tracking(None, AVG, x, FS, pulse=(Plant.from_string("100/(s+100)"), 1.0, 0.5))


def test_no_hold_pulse_against_implicit_trapezoid_rule():
    """Independent statement of the no-hold model: the trapezoidal rule in physical
    coordinates x = [y, y', y''], the step i -> i+1 made with the plant active at i."""
    fs = 1000.0
    x = blwn((0, 10), 1e-3, 1.0, seed=6, fs=fs, taper_s=0.1)
    run = simulate_tracking(None, P00, x, fs, hold="none", pulse=(P25, 4.0, 0.5))
    h = 0.5 / fs
    mats = []
    for p in (P00, P25):
        den = p.den_float / p.den_float[0]
        A = np.array([[0, 1, 0], [0, 0, 1], [-den[3], -den[2], -den[1]]])
        B = np.array([0, 0, p.num_float[0] / p.den_float[0]])
        mats.append((A, B))
    state = np.zeros(3)
    expected = np.empty(x.size)
    for i in range(x.size):
        expected[i] = state[0]
        if i + 1 < x.size:
            A, B = mats[run.plant_index[i]]
            rhs = (np.eye(3) + h * A) @ state + h * B * (x[i] + x[i + 1])
            state = np.linalg.solve(np.eye(3) - h * A, rhs)
    assert np.max(np.abs(run.measured - expected)) < 1e-9 * np.max(np.abs(expected))


def test_repeated_poles_use_the_matrix_fallback():
    triple = Plant.from_string("1e6/(s+100)^3", "triple")
    assert not discretize_plant(common_state_space([triple])[0][0], FS, "zoh").modal
    x = blwn((0, 10), 1e-3, 0.5, seed=8, fs=FS, taper_s=0.05)
    num, den, _ = signal.cont2discrete((triple.num_float, triple.den_float), 1 / FS, method="zoh")
    num = num.ravel()
    open_run = simulate_tracking(None, triple, x, FS)
    expected = signal.lfilter(num, den, x)
    assert np.max(np.abs(open_run.measured - expected)) < 1e-9 * np.max(np.abs(expected))
    k = 0.3
    loop_run = simulate_tracking(None, triple, x, FS, feedback=Proportional(k))
    expected = signal.lfilter(num, den + k * num, (1 + k) * x)
    assert np.max(np.abs(loop_run.measured - expected)) < 1e-9 * np.max(np.abs(expected))


# -- blocks, limits, checks of the input, atomic saving ----------------------------------------
@pytest.mark.parametrize("pulse", [None, (P25, 0.5, 0.5)])
def test_blocks_give_the_same_run_as_scipy(monkeypatch, pulse):
    """Runs cut into many blocks (and segments) against scipy's ZOH equivalent, open and
    closed loop: the state carries across every block boundary."""
    monkeypatch.setattr(plant_sampling, "CHUNK_SAMPLES", 700)
    x = blwn((0, 10), 1e-3, 3.0, seed=9, fs=FS)
    plant = P00 if pulse else AVG
    k = 0.3
    for feedback in (None, Proportional(k)):
        run = simulate_tracking(None, plant, x, FS, pulse=pulse, feedback=feedback)
        if pulse is None:
            num, den, _ = signal.cont2discrete((AVG.num_float, AVG.den_float), 1 / FS, method="zoh")
            num = num.ravel()
            expected = (
                signal.lfilter(num, den, x)
                if feedback is None
                else signal.lfilter(num, den + k * num, (1 + k) * x)
            )
        else:
            monkeypatch.setattr(plant_sampling, "CHUNK_SAMPLES", 1 << 16)
            expected = simulate_tracking(
                None, plant, x, FS, pulse=pulse, feedback=feedback
            ).measured
            monkeypatch.setattr(plant_sampling, "CHUNK_SAMPLES", 700)
        assert np.max(np.abs(run.measured - expected)) < 1e-9 * np.max(np.abs(expected))


def test_blas_runs_on_one_thread_during_the_loop():
    from threadpoolctl import threadpool_info

    class Probe(Proportional):
        def step(self, desired, measured):
            self.threads = {
                lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"
            }
            return 0.0

    probe = Probe(0.0)
    simulate_tracking(None, AVG, blwn((0, 5), 1e-3, 0.5, seed=0, fs=FS), FS, feedback=probe)
    assert probe.threads <= {1}


def test_track_memory_is_bounded():
    """Peak memory of a run and its metrics <= 3x the run's binary size (t, desired, command,
    measured: 32 bytes a sample); whole-record temporaries took 125-165 bytes a sample."""
    ff = bdm2(AVG, FS)
    x = blwn((0, 5), 1e-3, 300.0, seed=0, fs=FS)
    tracemalloc.start()
    try:
        run = simulate_tracking(ff, P00, x, FS, pulse=(P25, 0.5, 0.5))
        run.metrics()
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= 3 * 32 * x.size


def test_absurd_reference_is_refused_without_runtime_warnings():
    x = blwn((0, 5), 1e-3, 1.0, seed=0, fs=FS)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a RuntimeWarning (overflow) would fail here
        with pytest.raises(EvaluationError, match="give the displacement in metres"):
            simulate_tracking(bdm2(AVG, FS), AVG, 1e303 * x, FS)
    with pytest.warns(FFGenWarning, match="ffgen works in metres"):
        simulate_tracking(None, AVG, 200.0 * x / np.max(np.abs(x)), FS)


def test_sampling_rate_below_the_plant_warns():
    x = blwn((0, 5), 1e-3, 2.0, seed=0, fs=FS)
    with pytest.warns(FFGenWarning, match="below the plant's fastest pole"):
        simulate_tracking(None, AVG, x[:200], 20.0)


def test_runaway_reference_length_is_refused(monkeypatch):
    monkeypatch.setattr(signals, "MAX_SAMPLES", 100)
    with pytest.raises(EvaluationError, match="more than the 100 samples"):
        simulate_tracking(None, AVG, np.zeros(101), FS)


@pytest.mark.parametrize("suffix", [".csv", ".npz"])
def test_write_run_is_atomic_and_complete(tmp_path, monkeypatch, suffix):
    run = simulate_tracking(None, AVG, blwn((0, 5), 1e-3, 1.0, seed=0, fs=FS), FS)
    path = tmp_path / f"run{suffix}"
    write_run(path, run)
    if suffix == ".csv":
        data = np.loadtxt(path, delimiter=",", skiprows=1)
        assert path.read_text().splitlines()[0] == "t_s,desired_m,command_m,measured_m"
        np.testing.assert_array_equal(
            data, np.column_stack([run.t, run.desired, run.command, run.measured])
        )
    else:
        with np.load(path) as data:
            np.testing.assert_array_equal(data["measured"], run.measured)
    before = path.read_bytes()

    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic_module.os, "replace", refuse)
    with pytest.raises(EvaluationError, match="No space left"):
        write_run(path, run)
    assert path.read_bytes() == before and [p.name for p in tmp_path.iterdir()] == [path.name]


def _track(capsys, *argv):
    code = main(["track", *argv, "--format", "json"])
    out, err = capsys.readouterr()
    return code, out, err


def test_cli_integrator_plant_is_one_line(capsys):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code, out, err = _track(
            capsys, "avgA", "--plant", "1/(s*(s+10))", "--blwn", "0-5,0.000254,4,0"
        )
    assert code == 2 and out == "" and err.count("\n") == 1 and "unstable" in err


def test_cli_reference_of_1e300_says_what_is_wrong(capsys, tmp_path):
    x = blwn((0, 5), 1e-3, 2.0, seed=0, fs=FS) * 1e303
    ref = tmp_path / "ref.npy"
    np.save(ref, x)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        code, out, err = _track(capsys, "avgA", "--reference", str(ref))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "metres" in err and "J1" not in err


def test_cli_band_above_nyquist_warns_once(capsys):
    code, out, err = _track(capsys, "avgA", "--band", "5000", "--blwn", "0-5,0.000254,2,0")
    assert code == 0 and err.count("\n") == 1 and "above Nyquist" in err
    assert json.loads(out)["frequency"]["loop"]["band_hz"][1] < 1000.0


def test_cli_save_failure_leaves_nothing(capsys, tmp_path, monkeypatch):
    def refuse(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(atomic_module.os, "replace", refuse)
    code, out, err = _track(
        capsys, "avgA", "--blwn", "0-5,0.000254,2,0", "--save", str(tmp_path / "run.csv")
    )
    assert code == 2 and out == "" and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []
