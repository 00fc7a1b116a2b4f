"""Precision report: figures against independent computations (the paper's Eq. 34 in exact
arithmetic, Parseval on a frequency grid, simulated A/D quantisation) and the rounding model
against real float32 / float64 / long-double computations with numpy."""

import json
import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from scipy.signal import lfilter

import ffgen
from ffgen import DiscreteFeedforward
from ffgen.analysis.precision import (
    PrecisionOptions,
    check_float,
    impulse_response,
    precision_report,
    rounding_error,
)
from ffgen.errors import CodegenError

PAPER = [(p, m) for p in ("0.0A", "2.5A", "avgA") for m in ("cdm", "bdm")]


def eq34_taps(plant_name, fs=2000):
    """Eq. 34 of the paper, typed from the text, in exact arithmetic: a_k = D_k / N_0."""
    plant = ffgen.Plant.builtin(plant_name)
    a0, a1, a2, a3 = [c / plant.num[0] for c in reversed(plant.den)]
    dt = Fraction(1, fs)
    return [a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
            -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
            a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
            -a2 / dt**2 - 7 * a3 / dt**3,
            3 * a3 / (2 * dt**3)]


def iir():
    return ffgen.design("avgA", fs=2000, method="lowpass", lowpass_order=3,
                        lowpass_cutoff_hz=100.0)


def test_fir_figures_from_eq_34():
    taps = eq34_taps("avgA")
    report = precision_report(ffgen.design("avgA", fs=2000, method="bdm", accuracy=2))
    total = sum(taps)
    assert report.dc_gain == pytest.approx(float(total), rel=1e-12)
    assert report.cancellation_ratio == pytest.approx(
        float(sum(abs(t) for t in taps) / abs(total)), rel=1e-12)
    assert report.noise_gain == pytest.approx(math.sqrt(float(sum(t * t for t in taps))),
                                              rel=1e-12)
    # DESIGN.md: taps sum to about 1.006 while their absolute values sum to about 1.7e4
    assert 1.0055 < report.dc_gain < 1.0065 and 1.6e4 < report.cancellation_ratio < 1.8e4


def test_iir_noise_gain_matches_parseval():
    """sum h^2 = (1/2pi) int |H(e^jw)|^2 dw, evaluated on a fine grid (trapezoid, periodic)."""
    ff = iir()
    report = precision_report(ff)
    w = np.linspace(0, 2 * np.pi, 1 << 16, endpoint=False)
    z = np.exp(-1j * w)
    h = np.polyval(ff.b[::-1], z) / np.polyval(ff.a[::-1], z)
    assert report.noise_gain == pytest.approx(math.sqrt(np.mean(np.abs(h) ** 2)), rel=1e-9)
    assert report.dc_gain == pytest.approx(abs(h[0]), rel=1e-12)
    assert not report.is_fir and report.stable


def test_impulse_response_matches_lfilter():
    ff = iir()
    h, stable = impulse_response(ff.b, ff.a)
    impulse = np.zeros(len(h))
    impulse[0] = 1
    assert stable and np.allclose(h, lfilter(ff.b, ff.a, impulse), rtol=0, atol=1e-13)
    assert abs(h[-1]) < 1e-15 * np.max(np.abs(h))


def test_unstable_denominator_reported_unbounded():
    ff = DiscreteFeedforward(b=(1.0,), a=(1.0, -1.5), fs=100.0, method="fit-iir", name="bad")
    report = precision_report(ff)
    assert not report.stable and report.noise_gain is None and not report.float_ok
    assert "UNSTABLE" in "\n".join(report.lines())


def test_lsb_and_quantisation_noise_by_simulation():
    """An 18-bit A/D over +-3.8 V at 0.1524/3.8 m/V has an LSB of 0.3048/2^18 m; quantising a
    displacement with it and filtering gives the predicted command noise RMS."""
    options = PrecisionOptions()
    assert options.lsb_m == pytest.approx(0.3048 / 2**18, rel=1e-15)
    ff = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
    report = precision_report(ff, options)
    rng = np.random.default_rng(7)
    i = np.arange(200_000)
    x = 0.02 * np.sin(2 * np.pi * 1.3 * i / 2000) + 1e-4 * rng.standard_normal(200_000)
    xq = np.round(x / options.lsb_m) * options.lsb_m
    noise = lfilter(ff.b, ff.a, xq - x)[10:]
    assert np.std(noise) == pytest.approx(report.command_noise_rms_m, rel=0.03)
    assert np.max(np.abs(noise)) <= report.command_error_max_m


def _float32_step(b, a, x):
    """The generated step in float32, same evaluation order (numpy float32 scalars/arrays)."""
    b32, a32, x = np.asarray(b, np.float32), np.asarray(a, np.float32), x.astype(np.float32)
    nb, na, n = len(b), len(a) - 1, len(x)
    if na == 0:
        xp = np.r_[np.zeros(nb - 1, np.float32), x]
        u = b32[0] * xp[nb - 1:]
        for k in range(1, nb):
            u = u + b32[k] * xp[nb - 1 - k:nb - 1 - k + n]
        return u
    xh, uh, out = [np.float32(0)] * nb, [np.float32(0)] * na, np.empty(n, np.float32)
    for i in range(n):
        xh = [x[i]] + xh[:-1]
        s = b32[0] * xh[0]
        for k in range(1, nb):
            s = s + b32[k] * xh[k]
        for k in range(1, na + 1):
            s = s - a32[k] * uh[k - 1]
        uh = [s] + uh[:-1]
        out[i] = s
    return out


def _slow_input(n, magnitude, seed):
    t = np.arange(n) / 2000
    phase = np.random.default_rng(seed).uniform(0, 2 * np.pi)
    return magnitude * (1 + 0.05 * np.sin(2 * np.pi * 3 * t + phase))


@pytest.mark.parametrize("case", PAPER + [("avgA", "lowpass")])
def test_float_model_against_float32_computation(case):
    """Measured RMS relative error of a real float32 computation (vs float64 on the same
    double input) within a factor 3 of the model's expectation and below its worst case."""
    plant, method = case
    ff = iir() if method == "lowpass" else ffgen.design(plant, fs=2000, method=method)
    magnitude = 0.01
    n = 3000 if method == "lowpass" else 20000
    x = _slow_input(n, magnitude, seed=len(plant) + len(method))
    ref = lfilter(ff.b, ff.a, x)
    got = _float32_step(ff.b, ff.a, x).astype(float)
    skip = 500  # start-up from zero history is not the modelled regime
    rel = (got[skip:] - ref[skip:]) / ref[skip:]
    expected, bound = rounding_error(ff.b, ff.a, "float", magnitude)
    measured = math.sqrt(np.mean(rel ** 2))
    assert expected / 3 <= measured <= expected * 3
    assert np.max(np.abs(rel)) <= bound


def test_double_model_against_long_double_reference():
    """Double computation vs an extended-precision (x87 long double) reference with the exact
    taps, on the same double input plus its rounding from a long-double signal."""
    if np.finfo(np.longdouble).nmant < 60:
        pytest.skip("long double is not extended precision on this platform")
    ff = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
    n, magnitude = 20000, 0.01
    t = np.arange(n, dtype=np.longdouble) / 2000
    x_ld = magnitude * (1 + np.longdouble(0.05) * np.sin(2 * np.pi * 3 * t + np.longdouble(0.3)))
    x = x_ld.astype(float)
    b_ld = np.array([np.longdouble(str(sp.N(v, 30))) for v in ff.b_exact])
    xp_ld, xp = np.r_[np.zeros(4, np.longdouble), x_ld], np.r_[np.zeros(4), x]
    ref = sum(b_ld[k] * xp_ld[4 - k:4 - k + n] for k in range(5))
    got = ff.b[0] * xp[4:]
    for k in range(1, 5):
        got = got + ff.b[k] * xp[4 - k:4 - k + n]
    rel = ((got[10:] - ref[10:]) / ref[10:]).astype(float)
    expected, bound = rounding_error(ff.b, ff.a, "double", magnitude)
    assert expected / 3 <= math.sqrt(np.mean(rel ** 2)) <= expected * 3
    assert np.max(np.abs(rel)) <= bound


def test_float_refused_above_bound_unless_forced():
    ff = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
    report = precision_report(ff)
    assert report.rel_error_float > report.options.float_bound and not report.float_ok
    with pytest.raises(CodegenError, match="float refused"):
        check_float(report, ff.name)
    check_float(report, ff.name, force_float=True)
    loose = precision_report(ff, PrecisionOptions(float_bound=1e-2))
    assert loose.float_ok
    check_float(loose, ff.name)


def test_benign_design_accepts_float():
    """A two-tap average has no cancellation: float error is a few units of roundoff."""
    ff = DiscreteFeedforward(b=(0.5, 0.5), a=(1.0,), fs=1000.0, method="fit-fir", name="avg2")
    report = precision_report(ff)
    assert report.cancellation_ratio == 1.0 and report.float_ok
    assert report.rel_error_float < 5 * 2.0**-24


@pytest.mark.parametrize("kwargs", [{"input_bits": 0}, {"input_bits": True},
                                    {"input_range_v": -1.0}, {"float_bound": float("nan")},
                                    {"metres_per_volt": 0}, {"input_magnitude_m": "1"}])
def test_bad_options_refused(kwargs):
    with pytest.raises(CodegenError):
        PrecisionOptions(**kwargs)


def test_report_text_and_json_ready():
    report = precision_report(iir())
    text = "\n".join(report.lines("float"))
    assert "cancellation ratio" in text and "noise gain" in text and "this code: float" in text
    json.dumps(report.to_dict(), allow_nan=False)
