"""The exact MIMO inverse adj(G)/det(G): against SymPy's matrix inverse and numpy's."""

import numpy as np
import pytest
import sympy as sp

from ffgen.derive.inverse import split_improper
from ffgen.derive.mimo_inverse import mimo_inverse
from ffgen.derive.mimo_plant import MimoPlant
from ffgen.errors import DesignError

SMALL = [
    ["2/((s+1)*(s+3))", "0.5/((s+2)*(s+7))"],
    ["1.5/((s+4)*(s+8))", "(s+5)/((s+4)*(s+6))"],
]


def sympy_inverse(strings):
    """The exact inverse by SymPy's own Matrix.inv, entries cancelled (independent path)."""
    s = sp.Symbol("s")
    m = sp.Matrix(
        [
            [sp.Rational(1) * sp.sympify(e.replace("^", "**"), rational=True) for e in r]
            for r in strings
        ]
    )
    return s, m.inv().applyfunc(sp.cancel)


def test_small_example_equals_sympy_matrix_inverse():
    inv = mimo_inverse(MimoPlant.from_strings(SMALL))
    s, expected = sympy_inverse(SMALL)
    q = sp.Poly(list(reversed(inv.denominator)), s).as_expr()
    for i in range(2):
        for j in range(2):
            p = sp.Poly(list(reversed(inv.numerators[i][j])), s).as_expr()
            assert sp.cancel(p / q - expected[i, j]) == 0
            t = inv.entry_target(i, j)
            num, den = (sp.Poly(list(reversed(c)), s) for c in (t.num, t.den))
            assert sp.cancel(num.as_expr() / den.as_expr() - expected[i, j]) == 0
            assert sp.gcd(num, den).degree() == 0  # lowest terms
    det = sp.cancel(expected.inv().det())
    order = lambda z: (z.real, z.imag)  # noqa: E731
    zeros = sorted((complex(z) for z in sp.Poly(sp.numer(det), s).nroots(n=30)), key=order)
    assert len(zeros) == 4
    assert sorted(inv.transmission_zeros, key=order) == pytest.approx(zeros, rel=1e-12)


def test_common_denominator_is_the_cancelled_one():
    # diag(1/(s+1), (s+2)/(s+3)): d adj(M)/det(M) has the factor (s+1) on both sides
    inv = mimo_inverse(MimoPlant.from_strings([["1/(s+1)", "0"], ["0", "(s+2)/(s+3)"]]))
    assert inv.denominator == (2, 1)  # s + 2: the only transmission zero
    assert inv.transmission_zeros == pytest.approx([-2])
    assert inv.relative_degrees == ((1, None), (None, 0))
    assert inv.row_relative_degrees == (1, 0)


def test_marths_inverse_against_numpy_and_its_orders():
    g = MimoPlant.builtin("maRTHS")
    inv = mimo_inverse(g)
    f = np.array([0.0, 0.5, 5.0, 10.0, 20.0, 60.0, 200.0])
    np.testing.assert_allclose(inv.freqresp(f), np.linalg.inv(g.freqresp(f)), rtol=1e-11)
    assert inv.row_relative_degrees == (2, 3)  # the 2 on row 1, 3 on row 2
    assert len(inv.denominator) - 1 == 3
    hz = sorted(z.real / (2 * np.pi) for z in inv.transmission_zeros)
    assert hz == pytest.approx([-120, -90, -5.0793], abs=1e-4)  # README: -120, -90, -5.08 Hz
    assert all(abs(z.imag) < 1e-9 for z in inv.transmission_zeros)


def test_split_of_an_entry_is_eq_12():
    inv = mimo_inverse(MimoPlant.builtin("maRTHS"))
    t = inv.entry_target(1, 0)
    split = inv.split(1, 0)
    assert split == split_improper(t.num, t.den)
    assert [j for j, _ in split.terms] == [1, 2, 3]
    assert inv.split(0, 0).terms[-1][0] == 2


@pytest.mark.parametrize(
    "strings, message",
    [
        ([["1/(s+1)", "2/(s+1)"], ["1/(s+2)", "2/(s+2)"]], "singular"),
        ([["(s-3)/(s+1)", "0"], ["0", "1/(s+2)"]], r"s = 3 "),
        ([["s/(s+1)", "0"], ["0", "1/(s+2)"]], "s = 0"),
        ([["(s^2+4)/(s+1)^2", "0"], ["0", "1/(s+2)"]], "imaginary axis"),
    ],
)
def test_unusable_inverses_are_refused(strings, message):
    with pytest.raises(DesignError, match=message):
        mimo_inverse(MimoPlant.from_strings(strings))


def test_coupled_right_half_plane_zero_is_found_through_the_determinant():
    # det G = (1 - 4) / ((s+1)(s+2)) = -3 / ((s+1)(s+2)): no transmission zeros
    inv = mimo_inverse(MimoPlant.from_strings([["1/(s+1)", "2/(s+1)"], ["2/(s+2)", "1/(s+2)"]]))
    assert inv.transmission_zeros == ()
    # every entry minimum phase, but det G = ((s+3)/(s+1) - 2) / (s+2)^2 = (1 - s)/((s+1)(s+2)^2)
    bad = [["1/(s+2)", "2/(s+2)"], ["1/(s+2)", "(s+3)/((s+1)*(s+2))"]]
    with pytest.raises(DesignError, match=r"s = 1 rad/s"):
        mimo_inverse(MimoPlant.from_strings(bad))
