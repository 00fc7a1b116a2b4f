"""Tracking metrics against hand-computed cases."""

import math
import tracemalloc
import warnings

import numpy as np
import pytest

from ffgen.analysis.metrics import (
    fei,
    j1_delay,
    j2_percent,
    j3_percent,
    peak_error_percent,
    rms_error_percent,
    tracking_indicator,
    tracking_metrics,
)
from ffgen.analysis.signals import blwn
from ffgen.errors import EvaluationError

FS = 2000.0


@pytest.fixture(scope="module")
def reference():
    return blwn((0, 10), 1e-3, 10.0, seed=7, fs=FS)


@pytest.mark.parametrize("k", [0, 1, 3, 17, -4])
def test_pure_delay_of_k_samples_gives_j1_k_over_fs(reference, k):
    y = np.roll(reference, k)  # the ends are at rest, so the roll is a pure delay
    out = j1_delay(reference, y, FS)
    assert out["J1_ms"] == pytest.approx(1000.0 * k / FS, abs=1e-12)
    assert out["J1_interp_ms"] == pytest.approx(1000.0 * k / FS, abs=1e-3)
    assert out["correlation"] == pytest.approx(1.0, abs=1e-9)


def test_j1_matches_brute_force_correlation():
    rng = np.random.default_rng(5)
    r = np.cumsum(rng.standard_normal(600))
    y = np.concatenate([np.zeros(5), r[:-5]]) * 0.7 + 0.3 * rng.standard_normal(600)
    lags = range(-20, 21)

    def corr(k):
        a, b = (y[k:], r[: len(r) - k]) if k >= 0 else (y[: len(y) + k], r[-k:])
        return np.corrcoef(a, b)[0, 1]

    best = max(lags, key=corr)
    out = j1_delay(r, y, 1000.0, max_lag_s=0.02)
    assert out["J1_ms"] == float(best)
    assert out["correlation"] == pytest.approx(corr(best), rel=1e-12)


def test_sub_sample_delay_is_interpolated():
    fs = 1000.0
    t = np.arange(4000) / fs
    r = np.sin(2 * np.pi * 3 * t) * np.sin(np.pi * t / 4) ** 2
    y = np.sin(2 * np.pi * 3 * (t - 0.0004)) * np.sin(np.pi * (t - 0.0004) / 4) ** 2
    out = j1_delay(r, y, fs)
    assert out["J1_ms"] == 0.0
    assert out["J1_interp_ms"] == pytest.approx(0.4, abs=0.02)


def test_scaled_signal_has_known_errors(reference):
    y = 0.9 * reference
    assert rms_error_percent(reference, y) == pytest.approx(10.0, rel=1e-12)
    assert peak_error_percent(reference, y) == pytest.approx(10.0, rel=1e-12)
    assert j2_percent(reference, y) == pytest.approx(10.0, rel=1e-12)
    assert j3_percent(reference, y) == pytest.approx(10.0, rel=1e-12)
    index = fei(reference, y, FS)
    assert index["amplitude"] == pytest.approx(0.9, rel=1e-12)
    assert index["phase_rad"] == pytest.approx(0.0, abs=1e-12)
    assert index["delay_ms"] == pytest.approx(0.0, abs=1e-9)


def test_eq41_and_j2_differ_on_an_offset():
    r = np.array([1.0, -1.0, 2.0, -2.0])
    y = r + 0.5
    # Eq. 41: sqrt(4 * 0.25 / 10); J2 removes means, so a pure offset is no error
    assert rms_error_percent(r, y) == pytest.approx(100 * math.sqrt(1.0 / 10.0))
    assert j2_percent(r, y) == pytest.approx(0.0, abs=1e-12)
    assert peak_error_percent(r, y) == pytest.approx(25.0)


def test_tracking_indicator_is_the_enclosed_area():
    t = np.linspace(0, 3, 300001)  # three cycles of 1 Hz
    r = 2.0 * np.sin(2 * np.pi * t)
    lag = 2.0 * np.sin(2 * np.pi * t - 0.2)
    lead = 2.0 * np.sin(2 * np.pi * t + 0.2)
    expected = 3 * math.pi * 4.0 * math.sin(0.2)  # cycles * pi X^2 sin(phi)
    assert tracking_indicator(r, lag) == pytest.approx(expected, rel=1e-6)
    assert tracking_indicator(r, lead) == pytest.approx(-expected, rel=1e-6)
    assert tracking_indicator(r, r) == pytest.approx(0.0, abs=1e-12)
    history = tracking_indicator(r, lag, history=True)
    assert history[0] == 0 and history[-1] == pytest.approx(expected, rel=1e-6)


def test_fei_of_a_delayed_sine():
    fs, f0, tau = 1000.0, 5.0, 0.0123
    t = np.arange(2000) / fs  # an integer number of cycles: one FFT bin
    r = np.sin(2 * np.pi * f0 * t)
    y = 0.8 * np.sin(2 * np.pi * f0 * (t - tau))
    index = fei(r, y, fs)
    assert index["amplitude"] == pytest.approx(0.8, rel=1e-9)
    assert index["f_eq_hz"] == pytest.approx(f0, rel=1e-9)
    assert index["delay_ms"] == pytest.approx(1000 * tau, rel=1e-9)
    assert index["phase_rad"] == pytest.approx(-2 * math.pi * f0 * tau, rel=1e-9)


def test_fei_exponent_weights_the_bins():
    fs = 1000.0
    t = np.arange(1000) / fs
    r = np.sin(2 * np.pi * 10 * t) + 0.5 * np.sin(2 * np.pi * 40 * t)
    # |X_d| ratio 2:1, so with l = 2 the weights are 4:1 and f_eq = (4*10 + 40)/5
    assert fei(r, r, fs, l=2)["f_eq_hz"] == pytest.approx(16.0, rel=1e-9)
    assert fei(r, r, fs, l=1)["f_eq_hz"] == pytest.approx(20.0, rel=1e-9)
    with pytest.raises(EvaluationError):
        fei(r, r, fs, l=0)


def test_tracking_metrics_keys(reference):
    m = tracking_metrics(reference, np.roll(reference, 2), FS)
    for key in (
        "rms_error_percent",
        "peak_error_percent",
        "J1_ms",
        "J2_percent",
        "J3_percent",
        "fei_amplitude",
        "fei_delay_ms",
        "TI_m2",
    ):
        assert math.isfinite(m[key])
    assert m["J1_ms"] == 1.0
    assert m["fei_delay_ms"] == pytest.approx(1.0, rel=1e-3)
    assert m["TI_m2"] > 0  # a lag


def test_bad_input():
    with pytest.raises(EvaluationError, match="length"):
        rms_error_percent([1, 2, 3], [1, 2])
    with pytest.raises(EvaluationError, match="NaN"):
        rms_error_percent([1, float("nan")], [1, 2])
    with pytest.raises(EvaluationError, match="zero"):
        rms_error_percent([0, 0, 0], [1, 2, 3])
    with pytest.raises(EvaluationError, match="constant"):
        j1_delay(np.ones(100), np.ones(100), 100.0)


# -- blockwise sums, bounded memory, overflow ------------------------------------------------
@pytest.fixture(scope="module")
def long_pair():
    """A record several blocks long and a delayed, scaled, noisy measurement of it."""
    rng = np.random.default_rng(11)
    r = blwn((0, 20), 1e-3, 100.0, seed=2, fs=FS)  # 200 000 samples
    y = 0.95 * np.roll(r, 7) + 1e-6 * rng.standard_normal(r.size) + 2e-6
    return r, y


def test_blockwise_metrics_equal_the_formulas(long_pair):
    r, y = long_pair
    e = y - r
    m = tracking_metrics(r, y, FS)
    assert m["rms_error_percent"] == pytest.approx(
        100 * np.sqrt(np.sum(e**2) / np.sum(r**2)), rel=1e-12
    )
    assert m["J2_percent"] == pytest.approx(100 * np.std(e) / np.std(r), rel=1e-12)
    assert m["peak_error_m"] == np.max(np.abs(e))
    assert m["rms_error_m"] == pytest.approx(np.sqrt(np.mean(e**2)), rel=1e-12)
    ti = 0.5 * np.sum(0.5 * (r[1:] + r[:-1]) * np.diff(y) - 0.5 * (y[1:] + y[:-1]) * np.diff(r))
    assert m["TI_m2"] == pytest.approx(ti, rel=1e-9)
    assert m["J1_ms"] == 1000.0 * 7 / FS
    assert m["J1_correlation"] == pytest.approx(np.corrcoef(y[7:], r[:-7])[0, 1], rel=1e-10)
    xd, xm = np.fft.rfft(r), np.fft.rfft(y)
    w = np.abs(xd) ** 2
    f = np.fft.rfftfreq(r.size, 1 / FS)
    assert m["fei_f_eq_hz"] == pytest.approx(np.sum(f * w) / np.sum(w), rel=1e-12)
    assert m["fei_amplitude"] == pytest.approx(abs(np.sum(xm * np.conj(xd)) / np.sum(w)), rel=1e-12)


def test_metrics_memory_is_bounded(long_pair):
    """Temporaries of all the metrics <= the two signals' size (16 bytes a sample); J1's
    whole-record FFT of 4 n samples alone took about 8 times that."""
    r, y = long_pair
    tracemalloc.start()
    try:
        tracking_metrics(r, y, FS)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak <= 2 * 16 * r.size


def test_huge_displacements_are_refused_without_runtime_warnings(reference):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # an overflow RuntimeWarning would fail here
        with pytest.raises(EvaluationError, match="overflows beyond 1e\\+150 m"):
            tracking_metrics(1e300 * reference, 1e300 * reference, FS)


def test_tiny_reference_is_refused_and_large_fei_exponents_stay_finite(reference):
    with pytest.raises(EvaluationError, match="underflows below 1e-150 m"):
        tracking_metrics(1e-300 * reference, 1e-300 * reference, FS)
    y = 0.9 * np.roll(reference, 3)  # a pure delay of 3 samples, scaled
    # l -> infinity weights the largest bin alone: exactly the gain and the delay
    index = fei(reference, y, FS, l=1e300)
    assert index["amplitude"] == pytest.approx(0.9, rel=1e-12)
    assert index["delay_ms"] == pytest.approx(1000 * 3 / FS, rel=1e-9)
    for l in (1.0, 4.0, 50.0):  # noqa: E741 - the paper's l
        assert math.isfinite(fei(reference, y, FS, l=l)["amplitude"])
