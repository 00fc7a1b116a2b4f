"""Plant models: the parser against independent expansions, constructors, interop, bad input."""

import os
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy import signal

import ffgen
from ffgen.derive.builtins import builtin_names
from ffgen.derive.parser import parse_model
from ffgen.derive.plant import Plant, as_plant
from ffgen.errors import ModelError, UnknownModelError


def test_avga_string_expands_like_numpy():
    g = Plant.from_string("1.600e7/((s+151.7)*(s^2+250.4*s+1.061e5))")
    den = np.polymul([1, 151.7], [1, 250.4, 1.061e5])
    np.testing.assert_allclose(g.den_float, den, rtol=1e-15)
    assert g.num == (Fraction(16000000),)
    # exact decimal coefficients, not binary doubles
    assert g.den[1] == Fraction(4021, 10)


def test_parser_agrees_with_sympy_on_our_own_expressions():
    """SymPy checks trusted strings we wrote; the parser never hands user text to SymPy."""
    s = sp.Symbol("s")
    cases = [
        "-(s+2)^2/(3*s**3 - s + 0.5)",
        "2/(s*(s+1)) + 1",
        "(s^2-4)/(s-2)",
        "1e-3*s^-2*(s+1)^3",
        "+s - -s",
        "((((s))))/(.5*s+4.)",
    ]
    for text in cases:
        num, den = parse_model(text)
        ref = sp.cancel(sp.sympify(text.replace("^", "**"), rational=True))
        rn, rd = sp.fraction(ref)
        rn, rd = sp.Poly(rn, s), sp.Poly(rd, s)
        lead = rd.LC()
        assert [sp.Rational(c.numerator, c.denominator) for c in num] == [
            c / lead for c in rn.all_coeffs()
        ]
        assert [sp.Rational(c.numerator, c.denominator) for c in den] == [
            c / lead for c in rd.all_coeffs()
        ]


@pytest.mark.parametrize(
    "text,match",
    [
        ("__import__('os').system('touch PWNED')", "unknown token '__import__'"),
        ("exec('1')", "unknown token 'exec'"),
        ("(s+1", "expected '\\)'"),
        ("s+1)", "unbalanced"),
        ("", "empty"),
        ("s^100", "too large"),
        ("s^1.5", "integer"),
        ("1e999*s", "out of range"),
        ("2s", "unexpected 's'"),
        ("s ++", "unexpected end"),
        ("1/(s-s)", "division by zero"),
        ("nan", "unknown model"),
        ("inf*s", "unknown token 'inf'"),
        ("s $ 2", "unknown token '\\$'"),
    ],
)
def test_bad_model_strings(text, match, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(ModelError, match=match):
        as_plant(text)
    assert not os.listdir(tmp_path)  # nothing was executed


def test_zero_numerator_and_zero_leading_coefficient():
    with pytest.raises(ModelError, match="zero"):
        parse_model("0*s")
    with pytest.raises(ModelError, match="zero leading"):
        Plant.from_coeffs([1], [0, 1, 2])
    with pytest.raises(ModelError, match="zero"):
        Plant.from_coeffs([0, 0], [1, 2])
    with pytest.raises(ModelError, match="empty"):
        Plant.from_coeffs([], [1, 2])
    with pytest.raises(ModelError, match="finite"):
        Plant.from_coeffs([float("nan")], [1, 2])
    with pytest.raises(ModelError, match="finite"):
        Plant.from_coeffs([1], [1, float("inf")])


def test_unknown_builtin_lists_the_known_ones():
    with pytest.raises(UnknownModelError, match="avgA"):
        Plant.builtin("bogus")
    assert set(builtin_names()) == {"0.0A", "2.5A", "avgA", "fig5"}


def test_builtins_are_eqs_38_to_40_and_fig5():
    g = Plant.builtin("2.5A")
    den = np.polymul([1, 134.2], [1, 324.6, 1.211e5])
    np.testing.assert_allclose(g.den_float / g.num_float[0], den / 1.613e7, rtol=1e-15)
    fig5 = Plant.builtin("FIG5")  # case-insensitive
    inv = fig5.den_float / fig5.num_float[0]
    np.testing.assert_allclose(inv[::-1], [1.0, 8.950e-3, 2.497e-5, 6.210e-8], rtol=1e-15)


def test_from_physical_is_eq_7():
    p = dict(K_p=2.0, K_q=0.3, K_c=1e-10, A=0.027, V_t=2e-3, beta_e=7e8, m=500.0, c=2e4, k=1e7)
    g = Plant.from_physical(**p)
    tau = p["V_t"] / (4 * p["beta_e"] * p["K_c"])
    gain = p["K_p"] * p["K_q"] * p["A"] / p["K_c"]
    den = [
        tau * p["m"],
        p["m"] + tau * p["c"],
        p["c"] + tau * p["k"] + p["A"] ** 2 / p["K_c"],
        p["k"] + gain,
    ]
    np.testing.assert_allclose(g.den_float, den, rtol=1e-14)
    np.testing.assert_allclose(g.num_float, [gain], rtol=1e-14)


def test_zpk_and_scipy_round_trip():
    g = Plant.from_zpk([-3.0], [-1.0, -2 + 5j, -2 - 5j], 7.0)
    ref = signal.ZerosPolesGain([-3.0], [-1.0, -2 + 5j, -2 - 5j], 7.0).to_tf()
    np.testing.assert_allclose(g.num_float, ref.num, rtol=1e-14)
    np.testing.assert_allclose(g.den_float, ref.den, rtol=1e-14)
    back = as_plant(g.to_scipy())
    assert back.num == g.num and back.den == g.den
    assert as_plant(signal.ZerosPolesGain([-3.0], [-1.0, -2 + 5j, -2 - 5j], 7.0)).n_poles == 3
    with pytest.raises(ModelError, match="conjugate"):
        Plant.from_zpk([], [-1 + 1j], 1.0)


def test_python_control_duck_typed_without_importing_it():
    class TransferFunction:  # shaped like control.TransferFunction
        num = [[np.array([2.0, 1.0])]]
        den = [[np.array([1.0, 3.0, 2.0])]]
        dt = 0
        ninputs = noutputs = 1

    TransferFunction.__module__ = "control.xferfcn"
    g = as_plant(TransferFunction())
    assert g.num == (2, 1) and g.den == (1, 3, 2)
    import subprocess
    import sys

    probe = (
        "import sys, ffgen, ffgen.derive.plant as m; m.as_plant('avgA'); "
        "print('control' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"  # python-control is never imported by us
    TransferFunction.dt = 0.01
    with pytest.raises(ModelError, match="discrete"):
        as_plant(TransferFunction())


def test_freqresp_matches_scipy():
    g = Plant.builtin("avgA")
    f = np.array([0.0, 1.0, 10.0, 40.0])
    _, h = signal.freqs(g.num_float, g.den_float, worN=2 * np.pi * f)
    np.testing.assert_allclose(g.freqresp(f), h, rtol=1e-13)


coeff = st.fractions(min_value=-1000, max_value=1000, max_denominator=50)


@settings(max_examples=40, deadline=None)
@given(num=st.lists(coeff, min_size=1, max_size=4), den=st.lists(coeff, min_size=1, max_size=5))
def test_to_string_round_trips(num, den):
    if num[0] == 0 or den[0] == 0:
        return
    g = Plant.from_coeffs(num, den)
    back = Plant.from_string(g.to_string())
    # parse_model makes the denominator monic and cancels common factors: compare as functions
    for s in (Fraction(1, 3), Fraction(7, 2), Fraction(-5, 7)):
        lhs_den = sum(c * s ** (len(g.den) - 1 - i) for i, c in enumerate(g.den))
        rhs_den = sum(c * s ** (len(back.den) - 1 - i) for i, c in enumerate(back.den))
        if lhs_den == 0 or rhs_den == 0:
            continue
        lhs = sum(c * s ** (len(g.num) - 1 - i) for i, c in enumerate(g.num)) / lhs_den
        rhs = sum(c * s ** (len(back.num) - 1 - i) for i, c in enumerate(back.num)) / rhs_den
        assert lhs == rhs


def test_ascending_order_option():
    asc = Plant.from_coeffs([2, 1], [3, 2, 1], order="ascending")
    assert asc.num == (1, 2) and asc.den == (1, 2, 3)
    with pytest.raises(ModelError, match="order"):
        Plant.from_coeffs([1], [1, 2], order="upward")


def test_exact_rationals_stay_exact():
    """SymPy Rationals and NumPy integers are exact numbers: no detour through a double."""
    g = Plant.from_coeffs([sp.Rational(1, 3)], [np.int64(2**60 + 1), sp.Integer(7)])
    assert g.num == (Fraction(1, 3),)
    assert g.den == (Fraction(2**60 + 1), Fraction(7))


@pytest.mark.parametrize(
    "text",
    [
        "\uff11/(s+1)",  # fullwidth digit one
        "1/(s+\u0661)",  # Arabic-Indic digit one
        "1/(s+1\u0660)",  # Arabic-Indic zero after an ASCII digit
        "1/(s^\u00b2+1)",  # superscript two as an exponent
        "1/(s+1)\u00a0*s",  # no-break space between tokens
        "1/(s\u2212 1)",  # minus sign
    ],
)
def test_model_strings_are_ascii_only(text):
    """Python's \\d, str.isdigit and Fraction accept non-ASCII digits; the grammar does not."""
    with pytest.raises(ModelError, match="unknown token"):
        parse_model(text)
    assert parse_model("1/(s+1)") == ((Fraction(1),), (Fraction(1), Fraction(1)))


# -- state space (issue: a scipy StateSpace of avgA got a zero at +7.5e9 rad/s) ---------------
def _avga_state_space():
    g = Plant.builtin("avgA")
    return g, signal.tf2ss([float(c) for c in g.num], [float(c) for c in g.den])


def test_scipy_state_space_converts_exactly_without_spurious_zeros():
    g, (A, B, C, D) = _avga_state_space()
    p = as_plant(signal.StateSpace(A, B, C, D))
    assert p.num == g.num and p.den == g.den  # controllable form: exactly the model
    assert len(p.zeros()) == 0
    assert ffgen.design(p, fs=2000).b == ffgen.design(g, fs=2000).b


def test_rotated_state_space_keeps_the_model_within_rounding():
    """An orthogonal change of coordinates rounds the entries; the numerator's spurious
    leading terms (beyond 1e8 x the pole frequency) are dropped, the rest agrees with
    scipy's frequency response of the same matrices."""
    g, (A, B, C, D) = _avga_state_space()
    Q, _ = np.linalg.qr(np.random.default_rng(0).normal(size=(3, 3)))
    ss = signal.StateSpace(Q.T @ A @ Q, Q.T @ B, C @ Q, D)
    p = as_plant(ss)
    assert len(p.num) == 1 and len(p.den) == 4
    w = np.linspace(1.0, 2000.0, 50)
    _, h = signal.freqresp(ss, w)
    assert np.max(np.abs(p.freqresp(w / (2 * np.pi)) / h - 1)) < 1e-6


def test_python_control_state_space_is_a_plant_too():
    control = pytest.importorskip("control")
    g, (A, B, C, D) = _avga_state_space()
    p = as_plant(control.ss(A, B, C, D))
    assert p.num == g.num and p.den == g.den


@pytest.mark.parametrize(
    "mats, match",
    [
        ((np.eye(2), np.ones((2, 2)), np.ones((1, 2)), np.zeros((1, 1))), "single-input"),
        ((np.eye(21), np.ones((21, 1)), np.ones((1, 21)), np.zeros((1, 1))), "limit 20"),
        ((np.array([[np.nan]]), [[1.0]], [[1.0]], [[0.0]]), "non-finite"),
    ],
)
def test_bad_state_space_is_refused(mats, match):
    from ffgen.derive.plant import state_space_polynomials

    with pytest.raises(ModelError, match=match):
        state_space_polynomials(*mats)
