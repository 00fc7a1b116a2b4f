"""The adaptive controller's tables (feedforward operators with lead, regressor stencils) are
the exact values rounded once to double, as every coefficient ffgen emits: summed in double
they came out as 115999999.99999999 for 116000000."""

import math
from fractions import Fraction

import pytest
import sympy as sp

from ffgen.designers.adaptive import LEAD_TERMS, design_adaptive

FS = 2000.0


def bdm(j: int, accuracy: int) -> list[Fraction]:
    """Backward-difference weights of the j-th derivative on x_i, x_i-1, ... (j + accuracy
    points), from SymPy's Fornberg recursion (not ffgen's stencils)."""
    points = [sp.Integer(-i) for i in range(j + accuracy)]
    weights = sp.finite_diff_weights(j, points, 0)[j][-1]
    return [Fraction(int(w.p), int(w.q)) for w in weights]


def expected_tables(terms, given, accuracy, fs, lead):
    """psi_k = sum_l tau^l / l! D^(k+l) x in exact arithmetic (tau = lead / fs), D^j an input
    for j <= given, else BDM_(j-given) of x^(given) times fs^(j-given); each entry rounded
    once (float of a Fraction is correctly rounded)."""
    rate, tau = Fraction(fs), Fraction(lead) / Fraction(fs)
    shifts = LEAD_TERMS if lead else 0
    direct, weights = [], []
    for k in range(terms):
        d, w = [Fraction(0)] * (given + 1), {}
        for shift in range(shifts + 1):
            c = tau**shift / math.factorial(shift)
            j = k + shift
            if j <= given:
                d[j] += c
            else:
                for i, v in enumerate(bdm(j - given, accuracy)):
                    w[i] = w.get(i, Fraction(0)) + c * v * rate ** (j - given)
        direct.append([float(v) for v in d])
        weights.append([float(w.get(i, 0)) for i in range(max(w, default=-1) + 1)])
    regressors = [[float(v * rate**k) for v in bdm(k, accuracy)] for k in range(1, terms)]
    return direct, weights, regressors


@pytest.mark.parametrize(
    "kwargs",
    [{}, {"lead": 0.0}, {"lead": 0.5, "accuracy": 3}, {"given": 1}, {"given": 2, "lead": 1.5}],
)
def test_tables_are_the_exact_values_rounded_once(kwargs):
    adf = design_adaptive("avgA", FS, **kwargs)
    direct, weights, regressors = expected_tables(
        len(adf.orders), adf.given, adf.accuracy, FS, adf.lead
    )
    assert [list(d) for d in adf.ff_direct] == direct
    for got, want in zip(adf.ff_weights, weights):
        assert list(got[: len(want)]) == want and not any(got[len(want) :])
    assert [list(r) for r in adf.reg_weights] == regressors


def test_the_generated_table_has_the_round_numbers():
    adf = design_adaptive("avgA", FS)
    assert 116000000.0 in adf.ff_weights[2] and -488000000000.0 in adf.ff_weights[3]
