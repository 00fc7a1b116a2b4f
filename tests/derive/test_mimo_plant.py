"""MIMO plants: exact entries from strings, coefficients, zpk, state space; the maRTHS plant."""

import math
from fractions import Fraction

import control
import numpy as np
import pytest
from scipy import signal

from ffgen.derive.mimo_plant import MARTHS_SOURCE, MimoPlant, as_mimo_plant
from ffgen.errors import ModelError, ModelSyntaxError, UnknownModelError

TWO_PI = 2 * math.pi


def marths_response(f_hz):
    """The maRTHS plant evaluated in floating point from its zpk data (fcn_build_uncert_plant.m,
    lines 9-23), independently of the exact expansion."""
    s = 2j * np.pi * np.asarray(f_hz, float)
    fp = complex(-50, -63) * TWO_PI
    frame = (s - fp) * (s - fp.conjugate())
    d1 = (s + 2.65 * TWO_PI) * (s + 40 * TWO_PI) * frame
    d2 = (s + 3.5 * TWO_PI) * (s + 18.5 * TWO_PI) * frame
    col1 = (s + 120 * TWO_PI) * (s + 90 * TWO_PI) / d1
    out = np.empty((len(s), 2, 2), complex)
    out[:, 0, 0] = 2165.2 * col1
    out[:, 1, 0] = 349.95 * col1
    out[:, 0, 1] = 4.5394e6 * (s + 3 * TWO_PI) / d2
    out[:, 1, 1] = 1.9238e7 * (s + 5 * TWO_PI) / d2
    return out


def test_strings_are_exact_and_in_lowest_terms():
    g = MimoPlant.from_strings([["(s+1)/((s+1)*(s+2))", "0"], ["1.061e5/(2*s+4)", "3"]])
    assert g.entry(0, 0).num == (Fraction(1),) and g.entry(0, 0).den == (1, 2)
    assert g.is_zero(0, 1) and not g.is_zero(1, 1)
    assert g.entry(1, 0).num == (Fraction(53050),)  # 1.061e5 / 2, exactly; monic den
    assert g.entry(1, 0).den == (1, 2)


def test_coefficients_zpk_and_strings_agree():
    by_string = MimoPlant.from_strings([["2/((s+1)*(s+3))", "1/(s+2)"], ["0", "(s+5)/(s+4)"]])
    by_coeffs = MimoPlant.from_coeffs(
        [[([2], [1, 4, 3]), ([1], [1, 2])], [([0], [1]), ([1, 5], [1, 4])]]
    )
    by_zpk = MimoPlant.from_zpk(
        [[([], [-1, -3], 2), ([], [-2], 1)], [([], [], 0), ([-5], [-4], 1)]]
    )
    for other in (by_coeffs, by_zpk):
        for i in range(2):
            for j in range(2):
                assert other.entry(i, j).num == by_string.entry(i, j).num
                assert other.entry(i, j).den == by_string.entry(i, j).den
    ascending = MimoPlant.from_coeffs(
        [[([2], [3, 4, 1]), ([1], [2, 1])], [([0], [1]), ([5, 1], [4, 1])]], order="ascending"
    )
    assert ascending.entry(0, 0).den == by_string.entry(0, 0).den


def test_complex_zpk_pair_is_expanded_exactly():
    g = MimoPlant.from_zpk([[([], [complex(-0.1, 0.3), complex(-0.1, -0.3)], 1)]])
    # (s + 0.1)^2 + 0.3^2 = s^2 + 0.2 s + 0.1, exactly (np.poly gives 0.10000000000000002)
    assert g.entry(0, 0).den == (1, Fraction(1, 5), Fraction(1, 10))
    with pytest.raises(ModelError, match="conjugate"):
        MimoPlant.from_zpk([[([], [complex(-1, 1)], 1)]])


def test_state_space_from_python_control_and_scipy():
    a = np.array([[-1.0, 2, 0], [0, -3, 1], [0.5, 0, -4]])
    b = np.array([[1.0, 0], [0, 1], [1, 1]])
    c = np.array([[1.0, 0, 0], [0, 1, 1]])
    d = np.array([[0.0, 0.5], [0, 0]])
    f = np.array([0.0, 0.3, 2.0, 11.0])
    expected = np.moveaxis(control.ss(a, b, c, d).frequency_response(TWO_PI * f).frdata, 2, 0)
    for obj in (control.ss(a, b, c, d), signal.StateSpace(a, b, c, d)):
        g = as_mimo_plant(obj)
        assert g.size == 2
        np.testing.assert_allclose(g.freqresp(f), expected, rtol=1e-13, atol=1e-15)
    # the denominator is det(sI - A) = s^3 + 8 s^2 + 19 s + 11 (hand-expanded) where nothing cancels
    assert as_mimo_plant(control.ss(a, b, c, d)).entry(0, 0).den == (1, 8, 19, 11)


def test_python_control_transfer_function_matrix():
    sys = control.tf([[[1], [0.5]], [[0], [2, 1]]], [[[1, 1], [1, 2]], [[1], [1, 3]]])
    g = as_mimo_plant(sys)
    assert g.source == "python-control"
    assert g.is_zero(1, 0)
    assert g.entry(0, 1).num == (Fraction(1, 2),) and g.entry(1, 1).num == (2, 1)


def test_marths_builtin_matches_the_benchmark_data():
    g = MimoPlant.builtin("maRTHS")
    assert "fcn_build_uncert_plant.m" in g.source and g.source == MARTHS_SOURCE
    f = np.array([0.0, 1.0, 10.0, 20.0, 100.0])
    np.testing.assert_allclose(g.freqresp(f), marths_response(f), rtol=1e-12)
    # the DC gains of the benchmark's README table
    np.testing.assert_allclose(g.dc_gain(), [[0.864, 0.131], [0.140, 0.926]], atol=6e-4)
    assert all(isinstance(c, Fraction) for row in g.entries for e in row for c in e.num + e.den)
    assert as_mimo_plant("marths") == g


@pytest.mark.parametrize(
    "matrix, error, message",
    [
        ([["1/(s+1)", "1/(s+2)", "1/(s+3)"], ["1", "2", "3"]], ModelError, "2 x 3"),
        ([["1/(s+1)", "1"], ["1"]], ModelError, "different lengths"),
        ([["1/(s+1)", "import os"], ["1", "1"]], ModelSyntaxError, r"entry \(1,2\)"),
        ([], ModelError, "nonempty"),
    ],
)
def test_bad_matrices_are_refused(matrix, error, message):
    with pytest.raises(error, match=message):
        MimoPlant.from_strings(matrix)


def test_non_square_state_space_and_unknown_builtin():
    with pytest.raises(ModelError, match="2 x 1"):
        MimoPlant.from_state_space([[-1.0]], [[1.0]], [[1.0], [2.0]], [[0.0], [0.0]])
    with pytest.raises(UnknownModelError, match="maRTHS"):
        MimoPlant.builtin("nope")


def test_coefficients_as_numbers_strings_and_arrays():
    g = MimoPlant.from_coeffs([[("12", np.array([1.0, 4.0])), (0, [1])], [(1, "2"), ([3], [1, 1])]])
    assert g.entry(0, 0).num == (Fraction(12),) and g.entry(0, 0).den == (1, 4)
    assert g.is_zero(0, 1)
    assert g.entry(1, 0).num == (Fraction(1, 2),) and g.entry(1, 0).den == (1,)
    with pytest.raises(ModelError, match="list of rows"):
        MimoPlant.from_coeffs([1, 2])
