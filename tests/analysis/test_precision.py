"""Precision report: figures against independent computations (the paper's Eq. 34 in exact
arithmetic, Parseval on a frequency grid, simulated A/D quantization) and the rounding model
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
    difference_weights,
    exact_taps,
    impulse_response,
    precision_report,
    rounding_error,
)
from ffgen.analysis.precision_rules import check_error, check_float
from ffgen.errors import CodegenError

PAPER = [(p, m) for p in ("0.0A", "2.5A", "avgA") for m in ("cdm", "bdm")]


def eq34_taps(plant_name, fs=2000):
    """Eq. 34 of the paper, typed from the text, in exact arithmetic: a_k = D_k / N_0."""
    plant = ffgen.Plant.builtin(plant_name)
    a0, a1, a2, a3 = [c / plant.num[0] for c in reversed(plant.den)]
    dt = Fraction(1, fs)
    return [
        a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
        -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
        a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
        -a2 / dt**2 - 7 * a3 / dt**3,
        3 * a3 / (2 * dt**3),
    ]


def iir():
    return ffgen.design("avgA", fs=2000, method="lowpass", lowpass_order=3, lowpass_cutoff_hz=100.0)


def test_fir_figures_from_eq_34():
    taps = eq34_taps("avgA")
    report = precision_report(ffgen.design("avgA", fs=2000, method="bdm", accuracy=2))
    total = sum(taps)
    assert report.dc_gain == pytest.approx(float(total), rel=1e-12)
    assert report.cancellation_ratio == pytest.approx(
        float(sum(abs(t) for t in taps) / abs(total)), rel=1e-12
    )
    assert report.noise_gain == pytest.approx(math.sqrt(float(sum(t * t for t in taps))), rel=1e-12)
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


def test_lsb_and_quantization_noise_by_simulation():
    """An 18-bit A/D over +-3.8 V at 0.1524/3.8 m/V has an LSB of 0.3048/2^18 m; quantizing a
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
        u = b32[0] * xp[nb - 1 :]
        for k in range(1, nb):
            u = u + b32[k] * xp[nb - 1 - k : nb - 1 - k + n]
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
    measured = math.sqrt(np.mean(rel**2))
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
    ref = sum(b_ld[k] * xp_ld[4 - k : 4 - k + n] for k in range(5))
    got = ff.b[0] * xp[4:]
    for k in range(1, 5):
        got = got + ff.b[k] * xp[4 - k : 4 - k + n]
    rel = ((got[10:] - ref[10:]) / ref[10:]).astype(float)
    expected, bound = rounding_error(ff.b, ff.a, "double", magnitude)
    assert expected / 3 <= math.sqrt(np.mean(rel**2)) <= expected * 3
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


@pytest.mark.parametrize(
    "kwargs",
    [
        {"input_bits": 0},
        {"input_bits": True},
        {"input_range_v": -1.0},
        {"float_bound": float("nan")},
        {"metres_per_volt": 0},
        {"input_magnitude_m": "1"},
    ],
)
def test_bad_options_refused(kwargs):
    with pytest.raises(CodegenError):
        PrecisionOptions(**kwargs)


def test_report_text_and_json_ready():
    report = precision_report(iir())
    text = "\n".join(report.lines("float"))
    assert "cancellation ratio" in text and "noise gain" in text and "this code: float" in text
    json.dumps(report.to_dict(), allow_nan=False)


# -- exact DC gain, two causes, the difference form, refusals ------------------------------------


def _support(module):
    """A module of tests/support (the tests run with --import-mode=importlib)."""
    import importlib.util
    from pathlib import Path

    path = Path(__file__).parents[1] / "support" / f"{module}.py"
    spec = importlib.util.spec_from_file_location(f"ffgen_tests_{module}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


REFERENCE = _support("reference")


def test_dc_gain_is_the_exact_one_not_the_rounded_taps():
    """At fs = 1e12 the taps of avgA BDM2 round to a sum of about -7.0e13; the report gives the
    exact DC gain d_0/n_0 and the rounded taps' sum beside it."""
    ff = ffgen.design("avgA", fs=1e12)
    report = precision_report(ff)
    plant = ffgen.Plant.builtin("avgA")
    assert report.dc_gain == float(plant.den[-1] / plant.num[-1]) == 1.005960625
    rounded = float(sum(Fraction(v) for v in ff.b))
    assert report.dc_gain_direct == rounded and -8e13 < rounded < -6e13
    assert report.direct_error_double > 1e13 and report.difference_error_double < 1e-15


def _nabla_series_weights(ff, p):
    """sum_j (d_j / n_0) D^j with D^j = (-ln(1 - nabla))^j / dt^j truncated at nabla^(j+p-1):
    the backward-difference form of the BDM stencils, from the plant alone."""
    nabla = sp.Symbol("nabla")
    plant = ff.plant
    d = [sp.Rational(c.numerator, c.denominator) for c in reversed(plant.den)]
    n0 = sp.Rational(plant.num[-1].numerator, plant.num[-1].denominator)
    dt = sp.Rational(1, int(ff.fs))
    total = d[0] / n0
    for j in range(1, len(d)):
        series = sp.series((-sp.log(1 - nabla)) ** j, nabla, 0, j + p).removeO()
        total += d[j] / n0 * sp.expand(series) / dt**j
    poly = sp.Poly(sp.expand(total), nabla)
    return [poly.coeff_monomial(nabla**k) for k in range(poly.degree() + 1)]


@pytest.mark.parametrize("plant, fs, p", [("avgA", 2000, 2), ("0.0A", 2000, 4), ("bench", 4096, 3)])
def test_difference_weights_are_the_stencils_in_backward_differences(plant, fs, p):
    model = REFERENCE.benchmark_plant() if plant == "bench" else plant
    ff = ffgen.design(model, fs=fs, method="bdm", accuracy=p)
    assert list(difference_weights(list(ff.b_exact))) == _nabla_series_weights(ff, p)


def test_the_two_causes_are_separated():
    """Ten poles at accuracy 6 at 4096 Hz: the direct form's rounding is at least its rounded
    taps' DC error (about 4e9 relative); the difference form's is a few units of roundoff; the input
    precision is sigma u |X| sqrt(sum b^2) / |Y| in either, and float's is 2^29 times double's."""
    ff = ffgen.design(REFERENCE.ten_pole_plant(), fs=4096, accuracy=6)
    r = precision_report(ff)
    b = [
        Fraction(str(sp.N(v, 50))) if not v.is_Rational else Fraction(int(v.p), int(v.q))
        for v in ff.b_exact
    ]
    dc = sum(b)
    assert dc == 1
    rounded_dc = sum(Fraction(v) for v in ff.b)
    assert float(abs(rounded_dc - dc)) <= r.direct_error_double <= 2 * float(abs(rounded_dc - dc))
    assert r.difference_error_double < 4 * 2.0**-53
    noise = math.sqrt(sum(float(v) ** 2 for v in b))
    assert r.noise_gain == pytest.approx(noise, rel=1e-12)
    assert r.input_error_double == pytest.approx(2.0**-53 / math.sqrt(3) * noise, rel=1e-9)
    assert r.input_error_float == pytest.approx(2.0**29 * r.input_error_double, rel=1e-12)
    assert r.default_realization("double") == "difference"


@pytest.mark.parametrize(
    "case", [("avgA", "bdm", 2000), ("0.0A", "cdm", 2000), ("bench", "bdm", 4096)]
)
def test_realization_models_against_double_computations(case):
    """Both realizations computed in double (the generated evaluation order) against the
    exact filter on the same doubles: measured RMS relative error within a factor 3 of each
    prediction."""
    plant, method, fs = case
    model = REFERENCE.benchmark_plant() if plant == "bench" else plant
    ff = ffgen.design(model, fs=fs, method=method, accuracy=3 if plant == "bench" else 2)
    report = precision_report(ff)
    b, a = exact_taps(ff)
    x = _slow_input(6000, 0.01, seed=3)
    exact = np.array(REFERENCE.exact_filter(b, a, x, x0=x[0]))
    w = [float(v) for v in difference_weights(list(b))]
    direct, difference = [], []
    xs, ds = [x[0]] * (len(b) - 1), [x[0]] + [0.0] * (len(b) - 2)
    for xi in x:
        u = ff.b[0] * xi
        for k in range(1, len(b)):
            u = u + ff.b[k] * xs[k - 1]
        xs = [xi] + xs[:-1]
        direct.append(u)
        e = [xi]
        for k in range(1, len(w)):
            e.append(e[k - 1] - ds[k - 1])
        u = w[0] * e[0]
        for k in range(1, len(w)):
            u = u + w[k] * e[k]
        ds = e[: len(w) - 1]
        difference.append(u)
    for got, predicted in (
        (direct, report.direct_error_double),
        (difference, report.difference_error_double),
    ):
        measured = math.sqrt(np.mean(((np.asarray(got) - exact) / exact) ** 2))
        assert predicted / 3 <= measured <= predicted * 3


def test_refusals_name_the_cause_and_the_remedy():
    big = precision_report(ffgen.design("avgA", fs=1e12))
    assert big.default_realization("double") == "difference"
    with pytest.raises(CodegenError, match=r"in any realization; lower the accuracy or fs"):
        check_error(big, "big", "double", "difference")
    check_error(big, "big", "double", "difference", force=True)
    # avgA BDM2 with a bound between its difference-form and direct-form predictions
    tight = precision_report(ffgen.design("avgA", fs=2000), PrecisionOptions(double_bound=7e-13))
    assert (
        tight.predicted_error("difference", "double")
        < 7e-13
        < tight.predicted_error("direct", "double")
    )
    assert tight.default_realization("double") == "difference"
    check_error(tight, "tight", "double", "difference")
    with pytest.raises(
        CodegenError,
        match=r"cancel 1.72e\+04-fold.*use --realization "
        r"difference, or --force",
    ):
        check_error(tight, "tight", "double", "direct")
    paper = precision_report(ffgen.design("avgA", fs=2000))
    assert paper.default_realization("double") == "direct"
    check_error(paper, "paper", "double", "direct")
    with pytest.raises(
        CodegenError,
        match=r"^float refused for paper: .*use double, or "
        r"--force-float$",
    ):
        check_float(paper, "paper")
    assert paper.default_realization("float") == "difference"


def test_input_quantization_warning():
    """avgA BDM2: LSB/sqrt(12) * noise gain = 3.0 mm RMS, 2% of the +-152.4 mm range: warned;
    with a 24-bit converter it is 64 times smaller and not."""
    ff = ffgen.design("avgA", fs=2000)
    report = precision_report(ff)
    lsb = 2 * 3.8 / 2**18 * (0.1524 / 3.8)
    noise = math.sqrt(sum(v * v for v in ff.b))
    assert report.noise_fraction == pytest.approx(lsb / math.sqrt(12) * noise / 0.1524, rel=1e-12)
    text = report.warning_text(ff.name)
    assert text.startswith(
        "ff_avgA_bdm2: 18-bit input quantization gives 0.00304 m RMS of "
        "command noise (2% of the +-0.1524 m command range"
    )
    assert "\n" not in text and "WARNING" in "\n".join(report.lines("double", "direct"))
    quiet = precision_report(ff, PrecisionOptions(input_bits=24))
    assert not quiet.noise_warning and quiet.warning_text(ff.name) is None


def test_report_names_the_realization_and_json_has_both():
    report = precision_report(iir())
    text = "\n".join(report.lines("double", "difference"))
    assert "realization: difference form, predicted double error" in text
    assert text.endswith("  this code: double")
    data = report.to_dict()
    for key in (
        "direct_error_double",
        "difference_error_double",
        "input_error_double",
        "dc_gain_direct",
        "noise_fraction",
    ):
        assert key in data
    json.dumps(data, allow_nan=False)


@pytest.mark.parametrize(
    "argv",
    [
        ["design", "avgA", "--input-noise-rms", "1e308"],
        ["design", "avgA", "--given", "2", "--input-noise-rms", "0.001,1e200", "--noise"],
    ],
)
def test_overflowing_noise_levels_are_refused_in_one_line(argv, capsys):
    """They were internal errors (OverflowError, exit 1)."""
    from ffgen.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "1e+100" in err


def test_a_design_whose_taps_square_to_inf_reports_it_without_numpy_warnings(capsys):
    """Taps near 1e308: the noise gain is inf, said in the report, and no RuntimeWarning."""
    import warnings

    from ffgen.cli import main

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        assert main(["design", "1/(s+1e308)"]) == 0
    assert "noise gain sqrt(sum h^2) = inf" in capsys.readouterr().out


def test_the_difference_form_dc_gain_needs_only_the_taps_sum(monkeypatch):
    """w_0 = B(1): the report of a 4096-tap controller took minutes computing every
    difference-form weight (O(n^2) exact sums) to use the first; the figures are unchanged."""
    from ffgen.analysis import rounding
    from ffgen.analysis.precision import precision_report
    from ffgen.rths.external import external_feedforward

    rng = np.random.default_rng(0)
    b = rng.normal(size=64) * 1e-3
    b[0] += 1
    ff = external_feedforward(list(b), name="wide")
    before = precision_report(ff).to_dict()
    monkeypatch.setattr(
        rounding, "difference_weights", lambda b: pytest.fail("all the weights were computed")
    )
    assert precision_report(ff).to_dict() == before
