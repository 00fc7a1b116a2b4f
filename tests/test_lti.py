"""ffgen.lti, the one home of the LTI numerics, against independent computations: scipy.signal
and scipy.linalg called directly, closed forms derived by hand and exact arithmetic."""

import math
import subprocess
import sys
from fractions import Fraction

import numpy as np
import pytest
from scipy import linalg, signal

from ffgen import lti
from ffgen.errors import DesignError, FFGenError, FitError, LTIError

FS = 2000.0
RNG = np.random.default_rng(18)


def _stable_poly(n, radius=0.9):
    """Monic polynomial (descending) with n random roots inside |z| < radius, real coefficients."""
    roots = []
    while len(roots) < n:
        r, phi = radius * RNG.uniform(0.1, 1.0), RNG.uniform(0.0, math.pi)
        roots += [r * np.exp(1j * phi), r * np.exp(-1j * phi)] if n - len(roots) >= 2 else [r]
    return np.real(np.poly(roots))


# -- frequency responses ---------------------------------------------------------------------


def test_continuous_response_is_scipy_freqs_in_hz():
    num, den = [2.0, 30.0, 1e4], [1.0, 45.0, 3e3, 6e4]
    f = np.linspace(0.0, 300.0, 97)
    _, expected = signal.freqs(num, den, worN=2 * np.pi * f)
    assert np.allclose(lti.continuous_response(num, den, f), expected, rtol=1e-13, atol=0)


def test_continuous_response_pole_at_zero_and_improper():
    f = np.array([0.5, 3.0, 40.0])
    w = 2 * np.pi * f
    # 1/s: a pole at s = 0, exactly -j / w away from it
    assert np.allclose(lti.continuous_response([1.0], [1.0, 0.0], f), -1j / w, rtol=1e-15)
    # s + 2: an improper model (an inverse target) has a response too
    assert np.allclose(lti.continuous_response([1.0, 2.0], [1.0], f), 2 + 1j * w, rtol=1e-15)
    with np.errstate(divide="ignore", invalid="ignore"):
        at_pole = lti.continuous_response([1.0], [1.0, 0.0], [0.0])
    assert not np.isfinite(at_pole).all()


def test_discrete_response_is_scipy_freqz_in_hz():
    b, a = [0.2, -0.1, 0.05], list(_stable_poly(3)[::1])
    f = np.linspace(0.0, FS / 2, 101)
    _, expected = signal.freqz(b, a, worN=2 * np.pi * f / FS)
    assert np.allclose(lti.discrete_response(b, a, f, FS), expected, rtol=1e-12, atol=1e-15)
    # a frequency normalised to the sampling rate is f_hz with fs = 1
    assert np.allclose(lti.discrete_response(b, a, f / FS, 1.0), expected, rtol=1e-12, atol=1e-15)


def test_discrete_response_fir_and_integrator():
    f = np.array([1.0, 100.0, 750.0])
    zinv = np.exp(-2j * np.pi * f / FS)
    # FIR (a = [1]): B(z^-1) itself
    b = [1.0, -2.0, 1.0]
    assert np.allclose(lti.discrete_response(b, [1.0], f, FS), (1 - zinv) ** 2, rtol=1e-14)
    # the accumulator 1 / (1 - z^-1): a pole at z = 1
    got = lti.discrete_response([1.0], [1.0, -1.0], f, FS)
    assert np.allclose(got, 1 / (1 - zinv), rtol=1e-13)
    two_tap = lti.discrete_response([0.5, 0.5], [1.0], [0.0, FS / 2], FS)
    assert np.allclose(np.abs(two_tap), [1.0, 0.0], rtol=0, atol=1e-15)


def test_state_space_response_is_scipy_dfreqresp():
    den = _stable_poly(4)
    num = np.array([0.3, -0.2, 0.1, 0.05, 0.0])
    A, B, C, D = signal.tf2ss(num, den)
    f = np.linspace(1.0, FS / 2 - 1, 64)
    _, expected = signal.dfreqresp(signal.dlti(A, B, C, D, dt=1 / FS), w=2 * np.pi * f / FS)
    got = lti.state_space_response(A, B, C, D, f, FS)
    assert got.shape == f.shape
    assert np.allclose(got, expected.ravel(), rtol=1e-11, atol=1e-14)


def test_state_space_response_without_states_is_the_gain():
    got = lti.state_space_response(np.zeros((0, 0)), np.zeros(0), np.zeros(0), -2.5, [0.0, 3.0], FS)
    assert got.tolist() == [-2.5 + 0j, -2.5 + 0j]


def test_responses_match_python_control_when_installed():
    control = pytest.importorskip("control")
    num, den = [2.0, 30.0, 1e4], [1.0, 45.0, 3e3, 6e4]
    f = np.array([0.0, 1.0, 30.0, 250.0])
    expected = control.tf(num, den)(2j * np.pi * f)
    assert np.allclose(lti.continuous_response(num, den, f), expected, rtol=1e-13)
    b, a = [0.2, -0.1, 0.05], [1.0, -0.5, 0.06]
    # python-control writes discrete polynomials in descending powers of z
    expected = control.tf(b, a, 1 / FS)(np.exp(2j * np.pi * f / FS))
    assert np.allclose(lti.discrete_response(b, a, f, FS), expected, rtol=1e-13)


# -- state space -----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "num, den",
    [
        ([1.0, 3.0], [1.0, 3.0, 2.0]),  # strictly proper
        ([2.0, 1.0, 5.0], [4.0, 3.0, 2.0]),  # proper, den[0] != 1
        ([1.6e7, 4.8e9], [1.0, 402.1, 1.441e5, 1.61e7]),  # the generated zero plant's scale
        ([7.0], [1.0, 0.0]),  # a pole at 0
        ([1.0, -0.5, 0.25, 0.0], [1.0, 0.0, 0.0, 0.0]),  # a FIR in z: poles at 0
    ],
)
def test_tf2ss_is_scipy_tf2ss_bit_for_bit(num, den):
    expected = signal.tf2ss(num, den)
    got = lti.tf2ss(num, den)
    for g, e in zip(got, expected):
        assert g.shape == e.shape
        assert np.array_equal(g, e)


def test_tf2ss_observable_form_is_the_transpose_with_the_same_transfer_function():
    num, den = [0.5, 2.0, 1.0], [2.0, 3.0, 5.0, 7.0]
    A, B, C, D = lti.tf2ss(num, den, form="observable")
    Ac, Bc, Cc, Dc = lti.tf2ss(num, den)
    assert np.array_equal(A, Ac.T) and np.array_equal(B, Cc.T) and np.array_equal(C, Bc.T)
    assert C.tolist() == [[1.0, 0.0, 0.0]]  # y = x_1
    n2, d2 = signal.ss2tf(A, B, C, D)
    assert np.allclose(n2[0][1:], np.array(num) / den[0], rtol=1e-13)
    assert np.allclose(d2, np.array(den) / den[0], rtol=1e-13)


def test_tf2ss_static_gain_and_leading_zeros():
    A, B, C, D = lti.tf2ss([3.0], [2.0])
    assert (A.shape, B.shape, C.shape, D.tolist()) == ((0, 0), (0, 1), (1, 0), [[1.5]])
    # leading zeros of the numerator do not make it improper
    got = lti.tf2ss([0.0, 0.0, 1.0, 2.0], [1.0, 4.0, 3.0])
    for g, e in zip(got, signal.tf2ss([1.0, 2.0], [1.0, 4.0, 3.0])):
        assert np.array_equal(g, e)


def test_tf2ss_refuses_improper_and_degenerate_systems_with_a_typed_error():
    with pytest.raises(LTIError, match="improper") as err:
        lti.tf2ss([1.0, 0.0, 0.0], [1.0, 1.0])
    assert isinstance(err.value, FFGenError) and isinstance(err.value, ValueError)
    with pytest.raises(LTIError, match="leading coefficient"):
        lti.tf2ss([1.0], [0.0, 1.0])
    with pytest.raises(LTIError, match="finite"):
        lti.tf2ss([math.nan], [1.0, 1.0])
    with pytest.raises(LTIError, match="form"):
        lti.tf2ss([1.0], [1.0, 1.0], form="modal")


def test_discrete_tf2ss_realises_b_over_a():
    b, a = [0.4, -0.3, 0.2, 0.1], [1.0, -0.6, 0.08]
    A, B, C, D = lti.discrete_tf2ss(b, a)
    assert A.shape == (3, 3)  # max(len(b), len(a)) - 1 states
    f = np.linspace(0.0, FS / 2, 33)
    assert np.allclose(
        lti.state_space_response(A, B, C, D, f, FS),
        signal.freqz(b, a, worN=2 * np.pi * f / FS)[1],
        rtol=1e-12,
    )
    # a FIR filter is a delay line whose taps are C and D
    A, B, C, D = lti.discrete_tf2ss([1.0, 2.0, 3.0], [1.0])
    assert np.array_equal(A, [[0.0, 0.0], [1.0, 0.0]]) and C.tolist() == [[2.0, 3.0]]
    assert D.item() == 1.0


def test_zoh_is_scipy_cont2discrete():
    A, B, C, D = signal.tf2ss([1.6e7], [1.0, 402.1, 1.441e5, 1.61e7])
    Ad, Bd = lti.zoh(A, B, FS)
    Ae, Be, *_ = signal.cont2discrete((A, B, C, D), 1 / FS, method="zoh")
    assert np.allclose(Ad, Ae, rtol=1e-12, atol=1e-15)
    assert np.allclose(Bd, Be, rtol=1e-12, atol=1e-18)


def test_zoh_of_a_double_integrator_is_exact():
    dt = 1 / FS
    Ad, Bd = lti.zoh(np.array([[0.0, 1.0], [0.0, 0.0]]), np.array([[0.0], [1.0]]), FS)
    assert np.allclose(Ad, [[1.0, dt], [0.0, 1.0]], rtol=1e-15, atol=0)
    assert np.allclose(Bd, [[dt * dt / 2], [dt]], rtol=1e-15, atol=0)


# -- filtering, impulse response, noise gain -------------------------------------------------


def test_lfilter_fir_from_rest_is_scipy_lfilter_exactly():
    b = RNG.standard_normal(9) * 1e3  # large taps that cancel, as a BDM design's do
    x = np.cumsum(RNG.standard_normal(3000))
    assert np.array_equal(lti.lfilter(b, [1.0], x), signal.lfilter(b, [1.0], x))
    assert np.array_equal(lti.lfilter(b, [2.0], x), signal.lfilter(b, [2.0], x))


def test_lfilter_iir_from_rest_is_scipy_lfilter():
    b, a = [0.2, 0.1, -0.05], list(_stable_poly(3))
    x = RNG.standard_normal(500)
    assert np.allclose(lti.lfilter(b, a, x), signal.lfilter(b, a, x), rtol=0, atol=1e-14)


def test_lfilter_with_a_constant_history():
    x = RNG.standard_normal(200)
    x0 = 0.7
    # FIR: the taps see x0 before x starts; written out as an explicit sum
    b = [1.0, -3.0, 3.0, -1.0]
    hist = np.concatenate([np.full(3, x0), x])
    expected = [sum(b[k] * hist[i + 3 - k] for k in range(4)) for i in range(x.size)]
    assert np.allclose(lti.lfilter(b, [1.0], x, x0=x0), expected, rtol=0, atol=1e-13)
    # IIR: the steady state of x0 held forever, i.e. a long constant lead-in from rest
    b, a = [0.3, 0.1], [1.0, -1.2, 0.5]
    lead_in = signal.lfilter(b, a, np.concatenate([np.full(4000, x0), x]))[4000:]
    assert np.allclose(lti.lfilter(b, a, x, x0=x0), lead_in, rtol=0, atol=1e-13)
    # a constant input stays at its DC response from the first sample
    dc = sum(b) / sum(a)
    assert np.allclose(lti.lfilter(b, a, np.full(5, x0), x0=x0), dc * x0, rtol=1e-14)


def test_lfilter_refuses_a_zero_leading_denominator():
    with pytest.raises(LTIError):
        lti.lfilter([1.0], [0.0, 1.0], [1.0, 2.0])


def test_impulse_response_is_lfilter_of_an_impulse():
    b, a = [0.5, 0.25], [1.0, -1.5, 0.7]
    h, stable = lti.impulse_response(b, a)
    assert stable and len(h) > 100
    delta = np.zeros(len(h))
    delta[0] = 1.0
    assert np.allclose(h, signal.lfilter(b, a, delta), rtol=0, atol=1e-15)
    # the neglected tail is below double precision of the energy
    assert abs(h[-1]) < 1e-15 * math.sqrt(np.sum(h * h))
    # FIR: the taps; unstable: a short response, flagged
    h, stable = lti.impulse_response([2.0, 4.0], [2.0])
    assert stable and h.tolist() == [1.0, 2.0]
    h, stable = lti.impulse_response([1.0], [1.0, -1.5])
    assert not stable and h.tolist() == [1.0, 1.5, 2.25]


def test_noise_gain_of_a_fir_is_the_exact_root_sum_of_squares():
    b = [0.1, -0.7, 1e4, -2e4, 1e4 + 0.3]
    exact = sum(Fraction(v) ** 2 for v in b)
    assert lti.noise_gain(b) == pytest.approx(math.sqrt(exact), rel=1e-16)
    assert lti.noise_gain([3.0, 4.0]) == 5.0


def test_noise_gain_of_an_iir_matches_the_lyapunov_solution():
    # first order: sum p^(2k) = 1 / (1 - p^2)
    assert lti.noise_gain([1.0], [1.0, -0.9]) == pytest.approx(1 / math.sqrt(1 - 0.81), rel=1e-14)
    # general: ||H||_2^2 = C P C^T + D^2 with P = A P A^T + B B^T
    b, a = [0.3, -0.2, 0.4], list(_stable_poly(3, radius=0.95))
    A, B, C, D = signal.tf2ss(*(np.r_[b, 0.0], a))
    P = linalg.solve_discrete_lyapunov(A, B @ B.T)
    h2 = math.sqrt((C @ P @ C.T).item() + D.item() ** 2)
    assert lti.noise_gain(b, a) == pytest.approx(h2, rel=1e-11)


def test_noise_gain_of_an_unstable_filter_is_infinite():
    assert lti.noise_gain([1.0], [1.0, -1.01]) == math.inf


# -- Butterworth -----------------------------------------------------------------------------


@pytest.mark.parametrize("order", [1, 2, 3, 6])
def test_butterworth_poles_are_scipy_butter(order):
    fc = 123.0
    _, p, _ = signal.butter(order, 2 * np.pi * fc, analog=True, output="zpk")
    got = lti.butterworth_poles(order, fc)
    key = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
    assert np.allclose(sorted(got, key=key), sorted(p, key=key), rtol=1e-13)
    # -3 dB at the cut-off
    den = np.real(np.poly(got))
    g = lti.continuous_response([den[-1]], den, [0.0, fc])
    assert abs(g[0]) == pytest.approx(1.0, rel=1e-14)
    assert abs(g[1]) == pytest.approx(1 / math.sqrt(2), rel=1e-12)


def test_butterworth_agrees_with_the_exact_design_polynomial():
    from ffgen.derive.inverse import butterworth_asc

    order, fc = 4, 80.0
    den = np.real(np.poly(lti.butterworth_poles(order, fc)))
    ascending = den[::-1] / den[-1]  # C(0) = 1, as the exact design writes it
    exact = [float(c) for c in butterworth_asc(order, fc)]
    assert np.allclose(ascending, exact, rtol=1e-12, atol=0)


def test_matched_butterworth_maps_the_analog_poles():
    order, fc = 3, 200.0
    a = lti.matched_butterworth(order, fc, FS)
    assert isinstance(a, tuple) and len(a) == order + 1 and a[0] == 1.0
    _, p, _ = signal.butter(order, 2 * np.pi * fc, analog=True, output="zpk")
    key = lambda z: (round(z.real, 6), round(z.imag, 6))  # noqa: E731
    assert np.allclose(sorted(np.roots(a), key=key), sorted(np.exp(p / FS), key=key), rtol=1e-12)


def test_butterworth_refuses_bad_arguments_with_a_typed_error():
    for args in [(0, 100.0, FS), (2, -1.0, FS), (2, FS / 2, FS), (2.5, 100.0, FS)]:
        with pytest.raises(LTIError):
            lti.matched_butterworth(*args)


def test_the_adaptive_designer_refuses_a_bad_filter_without_a_fit_error():
    from ffgen.designers.adaptive import design_adaptive

    for kwargs in [{"filter_hz": FS / 2}, {"filter_order": 0}]:
        with pytest.raises(DesignError) as err:
            design_adaptive("avgA", FS, **kwargs)
        assert not isinstance(err.value, FitError)


# -- the module itself -----------------------------------------------------------------------


def test_importing_lti_loads_neither_numpy_nor_scipy_nor_the_fit_layer():
    code = (
        "import sys, ffgen.lti, ffgen.designers.adaptive; "
        "print(sorted(m for m in ('numpy', 'scipy', 'ffgen.fit.regularized') if m in sys.modules))"
    )
    # ffgen.designers.adaptive needs NumPy through other modules: check lti alone first
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            "import sys, ffgen.lti; print('numpy' in sys.modules or 'scipy' in sys.modules)",
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "False"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert "ffgen.fit.regularized" not in out.stdout


def test_every_primitive_documents_parameters_returns_and_examples():
    for name in lti.__all__:
        doc = getattr(lti, name).__doc__
        for section in ("Parameters\n", "Returns\n", "Examples\n"):
            assert section in doc, f"{name} lacks {section.strip()}"
