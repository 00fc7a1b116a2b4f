"""The adaptive feedforward's design and reference step (ffgen.designers.adaptive).

The expected values are computed here independently: the BDM weights from a Vandermonde solve,
the regression filter with scipy, and the RLS estimate as the regularized weighted least-squares
solution that exact RLS with lambda = 1 must reach.
"""

import math

import numpy as np
import pytest
from scipy.signal import lfilter

from ffgen.analysis.adaptive_step import AdaptiveRunner
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.derive.design import design
from ffgen.derive.plant import as_plant
from ffgen.designers.adaptive import design_adaptive
from ffgen.errors import DesignError

FS = 2000.0


def backward_weights(k: int, p: int) -> np.ndarray:
    """Weights on x_i, x_{i-1}, ... of the k-th derivative, accuracy p (Taylor system)."""
    n = k + p
    offsets = -np.arange(n, dtype=float)
    system = np.array([offsets**m / math.factorial(m) for m in range(n)])
    rhs = np.zeros(n)
    rhs[k] = 1.0
    return np.linalg.solve(system, rhs)


def test_design_coefficients_and_stencils():
    adf = design_adaptive("avgA", FS, accuracy=2, lead=0.0)
    plant = as_plant("avgA")
    b0 = float(plant.num[0])
    expected = [float(c) / b0 for c in reversed(plant.den)]
    assert np.allclose(adf.theta0, expected, rtol=1e-15)
    for k, ws in enumerate(adf.reg_weights, start=1):
        assert np.allclose(np.array(ws) * (1 / FS) ** k, backward_weights(k, 2), atol=1e-12)
    # without lead the feedforward operator of term k is the same stencil on x
    for k, ws in enumerate(adf.ff_weights):
        want = backward_weights(k, 2) * FS**k if k else np.array([0.0])
        got = np.array(ws)[: len(want)]
        if k:
            assert np.allclose(got, want, rtol=1e-12)
        assert adf.ff_direct[k][0] == (1.0 if k == 0 else 0.0)


def _regression(adf, command, measured):
    """Offline: (y_i, phi_i) of the update, y_i = F(u)_{i-1}, phi = s_k BDM_k(F(x_m))."""
    a = np.array(adf.filter_a)
    uf = lfilter([a.sum()], a, command)
    xf = lfilter([a.sum()], a, measured)
    cols = [xf] + [
        lfilter(backward_weights(k, adf.accuracy) * adf.fs**k, [1.0], xf)
        for k in range(1, len(adf.orders))
    ]
    phi = np.array(cols).T * np.array(adf.scale)
    y = np.concatenate([[0.0], uf[:-1]])
    return y, phi


def test_rls_reaches_the_weighted_least_squares_solution():
    """lambda = 1, no dead zone: RLS is exactly the regularized weighted LS estimate."""
    adf = design_adaptive(
        "avgA", FS, law="rls", forgetting=1.0, p0=1e3, dead_zone=0.0, filter_hz=300.0
    )
    x = blwn((0, 10), 2.54e-4, 1.5, seed=3, fs=FS)
    run = simulate_tracking(adf, "0.0A", x, FS)
    y, phi = _regression(adf, run.command, run.measured)
    rows = np.arange(adf.warmup, len(x))
    w = 1.0 / (1e-12 + np.sum(phi[rows] ** 2, axis=1))
    # every term adapts (4 terms, adapt 0..3); the prior is theta~ = 1 with P_0 = p0 I
    normal = (phi[rows].T * w) @ phi[rows] + np.eye(4) / adf.p0
    rhs = (phi[rows].T * w) @ y[rows] + np.ones(4) / adf.p0
    theta_ls = np.linalg.solve(normal, rhs)
    got = run.theta[-1] / np.array(adf.scale)
    assert np.allclose(got, theta_ls, rtol=1e-6, atol=1e-8)
    assert run.info["adaptive"]["updates"] == len(x) - adf.warmup


def test_adaptive_beats_the_mismatched_design_and_the_matched_one():
    x = blwn((0, 5), 2.54e-4, 10.0, seed=0, fs=FS)
    adf = design_adaptive("avgA", FS)
    late = slice(len(x) // 2, None)

    def rms(run):
        return float(np.sqrt(np.mean(run.error[late] ** 2) / np.mean(x[late] ** 2)))

    adaptive = rms(simulate_tracking(adf, "2.5A", x, FS))
    fixed = rms(simulate_tracking(design("avgA", fs=FS, accuracy=2), "2.5A", x, FS))
    matched = rms(simulate_tracking(design("2.5A", fs=FS, accuracy=2), "2.5A", x, FS))
    assert adaptive < 0.5 * matched < fixed


def test_bounds_freeze_reset_and_clipping():
    x = blwn((0, 5), 2.54e-4, 2.0, seed=1, fs=FS)
    tight = design_adaptive("avgA", FS, bounds=(0.95, 1.05), gain=1.0)
    run = simulate_tracking(tight, "2.5A", x, FS)
    rel = run.theta / np.array(tight.scale)
    assert rel.min() >= 0.95 - 1e-15 and rel.max() <= 1.05 + 1e-15
    assert np.any(np.isclose(rel, 1.05)) or np.any(np.isclose(rel, 0.95))

    adf = design_adaptive("avgA", FS)
    runner = AdaptiveRunner(adf)
    runner.freeze(True)
    for v in x[:1000]:
        runner.step((v,), 0.9 * v)
    assert runner.updates == 0 and runner.theta == list(adf.theta0)
    runner.freeze(False)
    for v in x[:1000]:
        runner.step((v,), 0.9 * v)
    assert runner.updates > 0 and runner.theta != list(adf.theta0)
    runner.reset()
    assert runner.theta == list(adf.theta0) and runner.count == 0

    small = design_adaptive("avgA", FS, u_max=1e-4)
    runner = AdaptiveRunner(small)
    u = [runner.step((v,), 0.9 * v) for v in x]
    assert max(abs(v) for v in u) <= 1e-4
    assert runner.clipped > 0
    # clipped samples never update: updates + clipped + warmup <= samples
    assert runner.updates + runner.clipped + small.warmup <= len(x)


def test_gradient_step_by_hand():
    """One update of the normalized gradient, computed from the definition."""
    adf = design_adaptive(  # u_max: white random x drives the command far past the D/A range
        "avgA", FS, gain=0.7, dead_zone=0.0, lead=0.0, filter_order=1, u_max=10.0
    )
    runner = AdaptiveRunner(adf)
    rng = np.random.default_rng(0)
    xs, ms = rng.normal(size=adf.warmup + 1) * 1e-3, rng.normal(size=adf.warmup + 1) * 1e-3
    for v, m in zip(xs[:-1], ms[:-1]):
        runner.step((v,), m)
    before = list(runner.rel)
    uf_prev = runner.uf[0]
    a = np.array(adf.filter_a)
    xf = lfilter([a.sum()], a, ms)
    xf_hist = xf[::-1]
    phi = [xf_hist[0]] + [
        float(np.dot(backward_weights(k, adf.accuracy) * FS**k, xf_hist[: k + adf.accuracy]))
        for k in range(1, 4)
    ]
    phi = np.array(phi) * np.array(adf.scale)
    e = uf_prev - float(np.dot(before, phi))
    runner.step((xs[-1],), ms[-1])
    want = np.array(before) + 0.7 * e * phi / (1e-12 + phi @ phi)
    want = np.clip(want, adf.lower, adf.upper)
    assert np.allclose(runner.rel, want, rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize(
    "kwargs, words",
    [
        ({"forgetting": 0.0}, "forgetting factor"),
        ({"forgetting": 1.5}, "forgetting factor"),
        ({"gain": -0.1}, "gradient gain"),
        ({"gain": 2.0}, r"in \(0, 2\)"),
        ({"bounds": (2.0, 5.0)}, "exclude the design"),
        ({"bounds": (0.1, 0.9)}, "exclude the design"),
        ({"law": "kalman"}, "unknown adaptation law"),
        ({"p0": float("nan")}, "initial covariance"),
        ({"dead_zone": -1.0}, "dead zone"),
        ({"filter_hz": 1500.0}, "Nyquist"),
        ({"given": 3}, "highest derivative"),
        ({"adapt": (7,)}, "adapted derivatives"),
        ({"u_max": 0.0}, "command bound"),
    ],
)
def test_bad_tuning_is_refused(kwargs, words):
    with pytest.raises(DesignError, match=words):
        design_adaptive("avgA", FS, **kwargs)


def test_plant_with_zeros_is_refused():
    with pytest.raises(DesignError, match="all-pole"):
        design_adaptive("1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))", FS)


def test_rls_stays_bounded_on_a_long_switching_track():
    """P is kept exactly symmetric: without it, rounding makes P lose definiteness after
    some 40000 steps of the pulse and theta bursts to its bounds (measured: 71 % RMS error
    over 20-30 s, against 1.9 % with it)."""
    x = blwn((0, 5), 2.54e-4, 30.0, seed=0, fs=FS)
    adf = design_adaptive("avgA", FS, law="rls", forgetting=0.999, p0=0.1, filter_hz=600.0)
    run = simulate_tracking(adf, "0.0A", x, FS, pulse=("2.5A", 0.5, 0.5))
    late = slice(int(20 * FS), None)
    adaptive = np.sqrt(np.mean(run.error[late] ** 2) / np.mean(x[late] ** 2))
    fixed_run = simulate_tracking(
        design("avgA", fs=FS, accuracy=2), "0.0A", x, FS, pulse=("2.5A", 0.5, 0.5)
    )
    fixed = np.sqrt(np.mean(fixed_run.error[late] ** 2) / np.mean(x[late] ** 2))
    assert adaptive < fixed


def test_default_command_bound_is_the_noise_models_da_range():
    """--u-max defaulted to 10 command units (10 m for avgA, 65 x the +-0.1524 m the noise
    model's D/A spans): the default is that D/A range, in command units."""
    from ffgen.analysis.precision_options import PrecisionOptions

    da = PrecisionOptions().noise_model(FS, (0,)).output
    adf = design_adaptive("avgA", FS)
    assert adf.u_max == pytest.approx(da.full_scale, rel=1e-12)
    assert adf.u_max == pytest.approx(3.8 * 0.1524 / 3.8)
