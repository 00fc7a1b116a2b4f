"""Stencils against independent computations: numpy's float solve of the Taylor system,
findiff, exactness on polynomials (exact Fractions), and the paper's Eqs. 26-31."""

import math
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from ffgen.derive.stencils import bdm_stencil, cdm_stencil, stencil
from ffgen.errors import StencilError

ORDERS = [(k, p) for k in range(1, 7) for p in range(1, 7)]


def taylor_solve(k, p):
    """Weights w_l on x_{i-l}: sum_l w_l (-l)^j / j! = delta_jk, solved in floating point."""
    n = k + p
    l = np.arange(n)
    V = np.array([(-l) ** j / float(np.prod(np.arange(1, j + 1))) for j in range(n)], float)
    rhs = np.zeros(n)
    rhs[k] = 1.0
    return np.linalg.solve(V, rhs)


@pytest.mark.parametrize("k,p", ORDERS)
def test_bdm_matches_float_taylor_solve(k, p):
    st = bdm_stencil(k, p)
    assert st.offsets == tuple(range(0, -(k + p), -1))
    assert all(isinstance(w, sp.Rational) for w in st.weights)
    got = np.array([float(w) for w in st.weights])
    ref = taylor_solve(k, p)
    np.testing.assert_allclose(got, ref, rtol=1e-7, atol=1e-7 * np.max(np.abs(ref)))


@pytest.mark.parametrize("k,p", ORDERS)
def test_bdm_matches_findiff_exactly(k, p):
    findiff = pytest.importorskip("findiff")
    ref = findiff.coefficients(deriv=k, offsets=list(range(0, -(k + p), -1)), symbolic=True)
    assert [sp.Rational(c) for c in ref["coefficients"]] == list(bdm_stencil(k, p).weights)


@pytest.mark.parametrize("k,p", [(1, 1), (2, 3), (3, 2), (4, 4), (5, 1)])
def test_bdm_exact_on_polynomials_and_not_beyond(k, p):
    """Accuracy p: exact for x(t) = t^d, d <= k+p-1, and wrong for d = k+p (t_i = 0, dt = 1)."""
    st = bdm_stencil(k, p)
    w = [Fraction(int(x.p), int(x.q)) for x in st.weights]

    def apply(d):
        return sum(wj * Fraction(o) ** d for wj, o in zip(w, st.offsets))

    for d in range(k + p):
        exact = Fraction(1) * (np.prod(range(1, k + 1)) if d == k else 0)
        assert apply(d) == exact
    assert apply(k + p) != 0


def test_cdm_reproduces_eqs_26_to_30_on_cubics():
    """Acceleration (Eq. 28) and jerk (Eq. 30) are exact for cubics; the velocity (Eq. 29)
    inherits the O(dt^2) error x'''/6 of the central difference of Eq. 26."""
    rng = np.random.default_rng(1)
    for _ in range(5):
        c = [Fraction(int(v)) for v in rng.integers(-9, 10, 4)]
        x = lambda t: c[0] + c[1] * t + c[2] * t**2 + c[3] * t**3  # noqa: E731
        derivs = [c[0], c[1], 2 * c[2], 6 * c[3]]  # at t = 0, dt = 1
        for k in range(4):
            st = cdm_stencil(k)
            got = sum(Fraction(int(w.p), int(w.q)) * x(o) for w, o in zip(st.weights, st.offsets))
            assert got == derivs[k] + (derivs[3] / 6 if k == 1 else 0)


def test_cdm_weights_against_eq_31():
    """Eq. 31 read coefficient by coefficient (a_1, a_2, a_3 rows of A..D)."""
    R = sp.Rational
    assert cdm_stencil(1).weights == (2, R(-7, 2), 2, R(-1, 2))
    assert cdm_stencil(2).weights == (2, -5, 4, -1)
    assert cdm_stencil(3).weights == (1, -3, 3, -1)


def test_cdm_has_no_fourth_derivative():
    with pytest.raises(StencilError, match="no derivative of order 4"):
        cdm_stencil(4)


@pytest.mark.parametrize("k,p", [(0, 2), (-1, 2), (1.5, 2), (True, 2), (1, 41), (2, 0)])
def test_bad_orders_raise(k, p):
    with pytest.raises(StencilError):
        bdm_stencil(k, p)


def test_accuracy_below_one_rejected():
    with pytest.raises(StencilError, match="accuracy"):
        stencil("bdm", 2, 0)


def test_bdm_weights_equal_sympy_fornberg_for_every_order_up_to_30_points():
    """The Fraction recursion (-ln(1 - nabla))^k gives exactly SymPy's Fornberg weights."""
    points = 30
    table = sp.finite_diff_weights(points - 1, [sp.Integer(-j) for j in range(points)], 0)
    for k in range(1, points):
        for p in range(1, points - k + 1):
            assert bdm_stencil(k, p).weights == tuple(table[k][k + p - 1][: k + p]), (k, p)


def test_bdm_highest_orders_are_exact_on_polynomials():
    """k = p = 40 (80 points): exact on t^d for d < 80 at a few degrees, exactly."""
    st = bdm_stencil(40, 40)
    w = [Fraction(int(x.p), int(x.q)) for x in st.weights]
    for d in (0, 39, 40, 41, 79):
        got = sum(wj * Fraction(o) ** d for wj, o in zip(w, st.offsets))
        assert got == (math.factorial(40) if d == 40 else 0)
