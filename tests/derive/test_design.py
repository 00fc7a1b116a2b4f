"""design(): closed forms against the paper's equations, numbers against an independent
numeric pipeline (scipy.signal + numpy), convergence orders, ZPETC, low-pass, errors."""

import math
import warnings

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy import signal

import ffgen
from ffgen.derive.plant import Plant
from ffgen.errors import DesignError, FFGenWarning

a0, a1, a2, a3, b0, dt = sp.symbols("a_0 a_1 a_2 a_3 b_0 dt")
DT = sp.Symbol("dt", positive=True)


def closed_with_b0_one(ff):
    subs = {sp.Symbol("b_0"): 1, DT: dt}
    return [sp.expand(e.xreplace(subs)) for e in ff.b_closed]


def test_eq_34_reproduced_symbolically():
    """Eq. 34 (second-order BDM, m = 0, n = 3), typed from the paper."""
    ff = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
    paper = [
        a0 + 3 * a1 / (2 * dt) + 2 * a2 / dt**2 + 5 * a3 / (2 * dt**3),
        -2 * a1 / dt - 5 * a2 / dt**2 - 9 * a3 / dt**3,
        a1 / (2 * dt) + 4 * a2 / dt**2 + 12 * a3 / dt**3,
        -a2 / dt**2 - 7 * a3 / dt**3,
        3 * a3 / (2 * dt**3),
    ]
    got = closed_with_b0_one(ff)
    assert len(got) == 5 and ff.a == (1.0,)
    for g, p in zip(got, paper):
        assert sp.simplify(g - p) == 0


def test_eq_31_reproduced_symbolically():
    """Eq. 31 (CDM with linear acceleration extrapolation), typed from the paper."""
    ff = ffgen.design("avgA", fs=2000, method="cdm")
    paper = [
        a0 + 2 * a1 / dt + 2 * a2 / dt**2 + a3 / dt**3,
        -7 * a1 / (2 * dt) - 5 * a2 / dt**2 - 3 * a3 / dt**3,
        2 * a1 / dt + 4 * a2 / dt**2 + 3 * a3 / dt**3,
        -a1 / (2 * dt) - a2 / dt**2 - a3 / dt**3,
    ]
    for g, p in zip(closed_with_b0_one(ff), paper):
        assert sp.simplify(g - p) == 0


def test_numeric_taps_are_the_closed_forms_evaluated():
    """Evaluate the closed forms in floating point (lambdify) and compare with b."""
    for method in ("bdm", "cdm"):
        ff = ffgen.design("0.0A", fs=2000, method=method)
        values = {k: float(v) for k, v in ff.symbols}
        for expr, tap in zip(ff.b_closed, ff.b):
            subs = {s: values[s.name] for s in expr.free_symbols}
            assert float(expr.xreplace(subs)) == pytest.approx(tap, rel=1e-13)


def test_avga_taps_from_hand_evaluation_of_eq_34():
    """Plug the avgA model (Eq. 40 expanded by numpy) into Eq. 34 by hand."""
    den = np.polymul([1, 151.7], [1, 250.4, 1.061e5])
    a = den[::-1] / 1.6e7  # a_0..a_3
    h = 1 / 2000
    ref = [
        a[0] + 1.5 * a[1] / h + 2 * a[2] / h**2 + 2.5 * a[3] / h**3,
        -2 * a[1] / h - 5 * a[2] / h**2 - 9 * a[3] / h**3,
        0.5 * a[1] / h + 4 * a[2] / h**2 + 12 * a[3] / h**3,
        -a[2] / h**2 - 7 * a[3] / h**3,
        1.5 * a[3] / h**3,
    ]
    ff = ffgen.design("avgA", fs=2000)
    np.testing.assert_allclose(ff.b, ref, rtol=1e-12)
    assert sum(ff.b) == pytest.approx(den[-1] / 1.6e7, rel=1e-12)  # DC gain D(0)/N(0)


def numpy_bdm_weights(k, p):
    n = k + p
    l = np.arange(n)
    V = np.array([(-l) ** j / math.factorial(j) for j in range(n)], float)
    rhs = np.zeros(n)
    rhs[k] = 1
    return np.linalg.solve(V, rhs)


def independent_design(num, den, fs, p):
    """Eqs. 12-13 done with floats: split, scipy's bilinear for the filters, numpy stencils."""
    dt = 1 / fs
    D = np.asarray(den, float)[::-1]  # ascending a_k
    N = np.asarray(num, float)[::-1]
    m, n = len(N) - 1, len(D) - 1
    bz, az = signal.bilinear(D[: m + 1][::-1], N[::-1], fs)  # P/N
    total = np.asarray(bz, float)
    hz, _ = signal.bilinear(np.r_[1.0, np.zeros(m)], N[::-1], fs)  # s^m/N, same denominator
    for j in range(1, n - m + 1):
        term = D[m + j] * np.convolve(hz, numpy_bdm_weights(j, p)) / dt**j
        total = np.pad(total, (0, max(0, len(term) - len(total))))
        total[: len(term)] += term
    return total / az[0], np.asarray(az) / az[0]


@pytest.mark.parametrize(
    "model,p",
    [
        ("1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))", 2),
        ("3e9*(s^2+40*s+900)/((s+100)*(s+200)*(s^2+300*s+9e4)*(s+50))", 3),
    ],
)
def test_tustin_split_matches_independent_pipeline(model, p):
    plant = Plant.from_string(model)
    ff = ffgen.design(plant, fs=1000, accuracy=p)
    b_ref, a_ref = independent_design(plant.num_float, plant.den_float, 1000, p)
    np.testing.assert_allclose(ff.a, a_ref, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(ff.b, b_ref, rtol=1e-8, atol=1e-8 * np.max(np.abs(b_ref)))


def test_matched_poles_and_dc_gain():
    plant = Plant.from_string("2e6*(s+40)*(s+90)/((s+100)*(s+200)*(s+300)*(s+400))")
    ff = ffgen.design(plant, fs=2000, discretization="matched")
    poles = np.sort(np.roots(ff.a).real)  # a ascending in z^-1 -> roots in z
    expected = np.sort(np.exp(-np.array([40.0, 90.0]) / 2000))
    np.testing.assert_allclose(poles, expected, rtol=1e-12)
    assert sum(ff.b) / sum(ff.a) == pytest.approx(1 / plant.dc_gain(), rel=1e-10)


def test_tustin_prewarp_is_exact_at_the_prewarp_frequency():
    plant = Plant.from_string("(s^2+30*s+5000)/(s^2+80*s+20000)")  # proper inverse
    ff = ffgen.design(plant, fs=500, method="proper", prewarp_hz=40.0)
    assert ff.freqresp([40.0])[0] == pytest.approx(ff.target_freqresp([40.0])[0], rel=1e-12)
    plain = ffgen.design(plant, fs=500, method="proper")
    assert abs(plain.freqresp([40.0])[0] / plain.target_freqresp([40.0])[0] - 1) > 1e-4


def rel_err(ff, f):
    return np.abs(ff.freqresp(f) / ff.target_freqresp(f) - 1)


@st.composite
def stable_min_phase(draw, zeros):
    # poles >= 50 rad/s and n <= 4 keep the cancellation ratio at fs = 1 kHz below ~1e6,
    # so the rounding floor (~1e-10) stays far under the truncation errors compared
    n = draw(st.integers(2, 4))
    poles = [-draw(st.floats(50, 600)) for _ in range(n)]
    zs = [-draw(st.floats(50, 600)) for _ in range(zeros)]
    return Plant.from_zpk(zs, poles, float(np.prod(np.abs(poles)) / max(1, np.prod(np.abs(zs)))))


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plant=stable_min_phase(0), p=st.integers(1, 3))
def test_bdm_converges_at_its_accuracy_order(plant, p):
    """FIR case: the error at 1 Hz falls like dt^p as fs doubles."""
    f = [1.0]
    e1 = rel_err(ffgen.design(plant, fs=500, accuracy=p), f)[0]
    e2 = rel_err(ffgen.design(plant, fs=1000, accuracy=p), f)[0]
    assert math.log2(e1 / e2) == pytest.approx(p, abs=0.25)


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(plant=stable_min_phase(1), p=st.integers(1, 3))
def test_split_converges_at_min_of_bdm_and_tustin_orders(plant, p):
    """Models with a zero: BDM's O(dt^p) and Tustin's O(dt^2) add up.

    * p = 1: BDM leads, order 1; its coefficient can be small next to Tustin's, so the test
      goes to fine steps (4 and 8 kHz, 10 Hz) to be in the asymptotic regime;
    * p = 2: two O(dt^2) terms that can partly cancel, so the order is at least 2;
    * p = 3: Tustin leads, order 2 (5 Hz, 2 and 4 kHz).
    """
    f, fs = ([10.0], 4000) if p == 1 else ([5.0], 2000)
    e1 = rel_err(ffgen.design(plant, fs=fs, accuracy=p), f)[0]
    e2 = rel_err(ffgen.design(plant, fs=2 * fs, accuracy=p), f)[0]
    if p == 2:
        assert math.log2(e1 / e2) >= 2 - 0.3
    else:
        assert math.log2(e1 / e2) == pytest.approx(min(p, 2), abs=0.3)


def test_rhp_zero_refused_with_its_value():
    with pytest.raises(DesignError, match=r"right-half-plane zeros at s = 5 "):
        ffgen.design("100*(s-5)/((s+10)*(s+20)*(s+30))", fs=1000)


def test_zpetc_keeps_dc_gain_and_unstable_inverse_phase():
    """Eqs. 19-20: DC gain 1/G(0) and the phase of the (unstable) exact inverse D/N."""
    plant = Plant.from_string("100*(s-5)*(s+40)/((s+10)*(s+20)*(s+30))")
    ff = ffgen.design(plant, fs=2000, zpetc=True)
    f = np.array([0.3, 1.0, 3.0, 10.0])
    exact_inverse = 1 / plant.freqresp(f)
    target = ff.target_freqresp(f)
    np.testing.assert_allclose(np.angle(target), np.angle(exact_inverse), atol=1e-9)
    assert ff.target_freqresp([0.0])[0].real == pytest.approx(1 / plant.dc_gain(), rel=1e-12)
    # exact sums: the float taps cancel too much (sum|b|/|sum b| ~ 1e7) for a 1e-9 check
    dc = float(sum(ff.b_exact) / sum(ff.a_exact))
    assert dc == pytest.approx(1 / plant.dc_gain(), rel=1e-12)
    # magnitude is distorted (|n_u(jw)|^2 / n_u(0)^2 larger than 1) but the discrete design
    # still tracks its own target
    assert np.all(np.abs(target) >= np.abs(exact_inverse) * (1 - 1e-12))
    assert ff.max_errors(20.0)["max_rel_error"] < 0.01


def test_butterworth_lowpass_against_scipy():
    from ffgen.derive.inverse import butterworth_asc

    for order in (1, 2, 3, 5):
        coeffs = [float(c) for c in butterworth_asc(order, 50.0)]
        _, den = signal.butter(order, 2 * np.pi * 50.0, analog=True)
        np.testing.assert_allclose(coeffs[::-1], den / den[-1], rtol=1e-12)


def test_lowpass_inverse_is_proper_and_tracks_its_target():
    ff = ffgen.design("avgA", fs=2000, method="lowpass", lowpass_cutoff_hz=100.0)
    assert len(ff.a) == 4  # order n - m = 3 Butterworth: IIR of order 3
    assert ff.max_errors(50.0)["max_rel_error"] < 0.02
    f = np.array([10.0, 50.0])
    lp = np.abs(ff.target_freqresp(f) * ff.plant.freqresp(f))
    np.testing.assert_allclose(lp, 1 / np.sqrt(1 + (f / 100.0) ** 6), rtol=1e-9)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(fs=0), "fs"),
        (dict(fs=-5), "fs"),
        (dict(fs=float("nan")), "fs"),
        (dict(fs="x"), "fs"),
        (dict(accuracy=0), "accuracy"),
        (dict(method="magic"), "method"),
        (dict(discretization="euler"), "discretization"),
        (dict(method="proper"), "improper"),
        (dict(method="lowpass"), "cut-off"),
        (dict(lowpass_order=2), "lowpass"),
    ],
)
def test_bad_design_arguments(kwargs, match):
    args = dict(fs=2000)
    args.update(kwargs)
    with pytest.raises(DesignError, match=match):
        ffgen.design("avgA", **args)


def test_cdm_refuses_more_than_three_derivatives():
    with pytest.raises(DesignError, match="up to the third"):
        ffgen.design("1/((s+1)*(s+2)*(s+3)*(s+4))", fs=1000, method="cdm")


def test_unstable_pole_is_a_warning():
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ff = ffgen.design("100/((s-3)*(s+20)*(s+30))", fs=1000)
    assert any(
        issubclass(w.category, FFGenWarning) and "unstable" in str(w.message) for w in caught
    )
    assert ff.n_taps == 5


def test_default_names_are_c_identifiers():
    assert ffgen.design("0.0A", fs=2000, method="cdm").name == "ff_0p0A_cdm"
    assert ffgen.design("avgA", fs=2000).name == "ff_avgA_bdm2"


def test_to_scipy_dlti_has_the_same_response():
    ff = ffgen.design("1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))", fs=2000)
    f = np.array([1.0, 10.0, 45.0])
    _, h = signal.dfreqresp(ff.to_scipy(), w=2 * np.pi * f / 2000)
    np.testing.assert_allclose(h, ff.freqresp(f), rtol=1e-12)


def test_matched_lowpass_with_irrational_butterworth_coefficients():
    """The Butterworth factor makes N irrational; matched needs its roots (at 50 digits)."""
    ff = ffgen.design(
        "avgA",
        fs=4096,
        method="lowpass",
        lowpass_order=3,
        lowpass_cutoff_hz=80,
        discretization="matched",
    )
    poles = np.sort_complex(np.roots(ff.a))
    _, p, _ = signal.butter(3, 2 * np.pi * 80, analog=True, output="zpk")
    np.testing.assert_allclose(poles, np.sort_complex(np.exp(p / 4096)), rtol=1e-12)
    assert ff.max_errors(40.0)["max_rel_error"] < 0.005


# -- exactness of the fast paths ---------------------------------------------------------------
FAST_PATH_DESIGNS = [
    ("avgA", dict(accuracy=3)),
    ("0.0A", dict(method="cdm")),
    (
        "1e20*(s+50)*(s+80)/((s+10)*(s+20)*(s+30)*(s+40)*(s+60)*(s+70)*(s+90)*(s+100)*(s+110)"
        "*(s+120))",
        dict(accuracy=6),
    ),
    ("(s+2)/((s+1)*(s+3))", dict(discretization="matched")),
    ("(s+2)/((s+1)*(s+3))", dict(prewarp_hz=20.0)),
    (
        "1e6*(s+15)*(s+40)/((s+10)*(s+20)*(s+30)*(s+50)*(s+60))",
        dict(accuracy=3, discretization="matched"),
    ),
    ("1e6*(s-15)/((s+10)*(s+20)*(s+30))", dict(zpetc=True, discretization="matched")),
    ("(s^2+2*s+10)/((s+2)^3*(s+4))", dict(accuracy=5, discretization="matched")),
    ("(s^2+3*s+1)/(s^2+s+7)", dict(method="proper", discretization="matched")),
    ("avgA", dict(method="lowpass", lowpass_cutoff_hz=100.0, lowpass_order=4)),
]


@pytest.mark.parametrize("model,kwargs", FAST_PATH_DESIGNS)
def test_closed_form_text_is_sympys_str(model, kwargs):
    """The fast printer gives SymPy's own str() for every closed form and exact value."""
    from ffgen.derive.printing import expr_str

    ff = ffgen.design(model, fs=2000, **kwargs)
    exprs = list(ff.b_closed) + list(ff.a_closed) + list(ff.b_exact) + list(ff.a_exact)
    exprs += [v for _, v in ff.symbols]
    assert [expr_str(e) for e in exprs] == [str(e) for e in exprs]


def test_fast_expand_is_sympys_expand(monkeypatch):
    """Every expansion of the closed forms equals sympy.expand, as an expression and as text."""
    from ffgen.derive import closedform

    fast, checked = closedform.expand, []

    def compare(expr, products=None):
        got = fast(expr, products)
        ref = sp.expand(expr)
        assert got == ref and str(got) == str(ref)
        checked.append(expr)
        return got

    monkeypatch.setattr(closedform, "expand", compare)
    for model, kwargs in FAST_PATH_DESIGNS:
        ffgen.design(model, fs=2000, **kwargs)
    assert len(checked) > 40


def test_lowpass_taps_against_scipy_bilinear():
    """The low-pass inverse (Butterworth at 50 digits) against scipy: butter, then Tustin."""
    plant = Plant.from_string("1e6/((s+10)*(s+20)*(s+30))")
    ff = ffgen.design(plant, fs=2000, method="lowpass", lowpass_cutoff_hz=100.0, lowpass_order=4)
    _, bw = signal.butter(4, 2 * np.pi * 100.0, analog=True)
    num = plant.den_float
    den = np.polymul(plant.num_float, bw / bw[-1])
    b, a = signal.bilinear(num, den, fs=2000)
    np.testing.assert_allclose(ff.b, b / a[0], rtol=1e-9)
    np.testing.assert_allclose(ff.a, a / a[0], rtol=1e-9, atol=1e-12)


# -- bad or useless results --------------------------------------------------------------------
def test_taps_beyond_double_range_are_a_design_error():
    plant = Plant.from_coeffs([1.0], [1e308, 1e308, 1e308])
    with pytest.raises(
        DesignError,
        match=r"b\[0\] is about 1e314, beyond the range of a "
        r"double.*rescale the model",
    ):
        ffgen.design(plant, fs=2000)


def test_taps_beyond_double_range_cli_exit_2(tmp_path, capsys):
    from ffgen.cli import main

    path = tmp_path / "big.toml"
    path.write_text("fs = 2000.0\n[plant]\nnum = [1.0]\nden = [1e308, 1e308, 1e308]\n")
    assert main(["design", str(path), "--format", "json"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1 and "beyond the range of a double" in err


@pytest.mark.parametrize("discretization", ["tustin", "matched"])
def test_repeated_zeros_and_poles(discretization):
    """(s+1)^3 in N: the roots behind the check for right-half-plane zeros and behind matched
    pole-zero are found factor by factor (mpmath alone does not converge on them)."""
    ff = ffgen.design("(s+1)^3/((s+2)^3*(s+4))", fs=2000, discretization=discretization)
    if discretization == "matched":
        np.testing.assert_allclose(np.roots(ff.a), [math.exp(-1 / 2000)] * 3, rtol=1e-4)
    assert ff.max_errors(20.0)["max_rel_error"] < 0.01


def test_max_errors_magnitude_and_complex_error():
    """The complex error |H/Hd - 1| and the magnitude error ||H/Hd| - 1|, from scipy.freqz and
    numpy's polyval (avgA, BDM2: 4.988 % and 2.164 %)."""
    ff = ffgen.design("avgA", fs=2000)
    f = np.linspace(0.0, 50.0, 501)
    _, h = signal.freqz(ff.b, ff.a, worN=2 * np.pi * f / 2000)
    s = 2j * np.pi * f
    target = np.polyval(ff.plant.den_float, s) / np.polyval(ff.plant.num_float, s)
    ratio = h / target
    errors = ff.max_errors(50.0)
    assert errors["max_rel_error"] == pytest.approx(np.max(np.abs(ratio - 1)), rel=1e-9)
    assert errors["max_mag_error"] == pytest.approx(np.max(np.abs(np.abs(ratio) - 1)), rel=1e-9)
    assert errors["max_mag_error_db"] == pytest.approx(
        np.max(np.abs(20 * np.log10(np.abs(ratio)))), rel=1e-9
    )
    assert round(100 * errors["max_rel_error"], 3) == 4.988
    assert round(100 * errors["max_mag_error"], 3) == 2.164


def test_design_text_labels_both_errors(capsys):
    from ffgen.cli import main

    assert main(["design", "avgA"]) == 0
    out = capsys.readouterr().out
    assert "largest complex error |H/Hd - 1| 4.988%" in out
    assert "largest magnitude error 2.164% (0.186 dB)" in out


def test_integrator_plant_errors_without_warnings():
    """D/N = s (s + 10) is zero at 0 Hz: that point has no relative error, and no warning."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", FFGenWarning)  # the pole at s = 0 is cancelled
        ff = ffgen.design("1/(s*(s+10))", fs=2000)
        warnings.simplefilter("error")
        errors = ff.max_errors(50.0)
    assert all(math.isfinite(v) for v in errors.values())
    assert errors["max_rel_error"] < 0.05


def test_target_beyond_double_range_is_a_design_error():
    """A cut-off of 1e-300 Hz makes the Butterworth coefficients 1e3600: refused (before: an
    OverflowError when the responses evaluated the target)."""
    with pytest.raises(DesignError, match=r"continuous target is about 1e3597.*low-pass cut-off"):
        ffgen.design("avgA", fs=2000, method="lowpass", lowpass_cutoff_hz=1e-300, lowpass_order=12)


def test_error_band_must_end_at_nyquist_at_most():
    ff = ffgen.design("avgA", fs=2000)
    assert ff.max_errors(1000.0)["band_hz"] == 1000.0
    for band in (1000.5, 1e308, 0.0, float("nan")):
        with pytest.raises(DesignError, match="Nyquist frequency 1000 Hz"):
            ff.max_errors(band)


def test_tiny_fs_is_not_a_prewarp_error():
    """No prewarp given: fs = 5e-324 (Nyquist 0 in double) is not refused for a prewarp."""
    ff = ffgen.design("avgA", fs=5e-324)
    assert ff.b[0] == pytest.approx(float(ff.plant.den[-1] / ff.plant.num[-1]))


@pytest.mark.parametrize(
    "name, words", [("int", "C keyword"), ("\u00fcml", "not a C identifier"), ("_x", "reserved")]
)
def test_design_names_are_c_identifiers(name, words):
    with pytest.raises(DesignError, match=words):
        ffgen.design("avgA", fs=2000, name=name)
    assert ffgen.design("avgA", fs=2000, name="ff_lab").name == "ff_lab"
