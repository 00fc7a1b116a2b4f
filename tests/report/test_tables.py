"""Tables: the errata check against an independent float derivation, table formats."""

import math
from fractions import Fraction

import numpy as np
import pytest

import ffgen
from ffgen.errors import StencilError
from ffgen.report.tables import (
    PRINTED_TABLE_1,
    coefficient_table,
    format_stencil,
    parse_range,
    stencil_table,
    table1_errata,
)


def float_weights(k, p):
    n = k + p
    lag = np.arange(n)
    V = np.array([(-lag) ** j / math.factorial(j) for j in range(n)], float)
    rhs = np.zeros(n)
    rhs[k] = 1
    return [Fraction(w).limit_denominator(1000) for w in np.linalg.solve(V, rhs)]


def test_errata_lists_exactly_the_wrong_cells():
    wrong = {
        key
        for key, (nums, den) in PRINTED_TABLE_1.items()
        if [Fraction(n, den) for n in nums] != float_weights(*key)
    }
    reported = {(e["derivative"], e["accuracy"]) for e in table1_errata()}
    assert reported == wrong
    # by hand: 32 should read 35 (Table 1, x''_i, third order), and the first-order jerk
    # has no factor 2 in its denominator
    assert wrong == {(2, 3), (3, 1)}
    by_cell = {(e["derivative"], e["accuracy"]): e for e in table1_errata()}
    assert by_cell[(2, 3)]["derived"]["numerators"][0] == 35
    assert by_cell[(3, 1)]["derived"]["denominator"] == 1


def test_stencil_cell_text():
    assert format_stencil(1, 2) == "(3 x_i - 4 x_(i-1) + x_(i-2)) / (2 dt)"
    assert format_stencil(2, 1, latex=True) == r"\frac{x_{i} - 2x_{i-1} + x_{i-2}}{\Delta t^{2}}"


def test_stencil_table_shapes():
    md = stencil_table([1, 2, 3, 4], [1, 2, 3], "markdown").splitlines()
    assert len(md) == 2 + 4 and md[0].count("|") == 5
    tex = stencil_table([1, 2], [1, 2, 3, 4], "latex")
    for marker in (r"\toprule", r"\midrule", r"\bottomrule", r"\begin{tabular}{lllll}"):
        assert marker in tex
    assert len(stencil_table(range(1, 3), range(1, 3), "json")) == 4


def test_coefficient_table_has_every_tap():
    ff = ffgen.design("avgA", fs=2000)
    md = coefficient_table(ff, "markdown")
    assert md.count("\n") == 2 + ff.n_taps
    assert "3*a_3/(2*b_0*dt**3)" in md
    rows = coefficient_table(ff, "json")
    assert [r["value"] for r in rows] == list(ff.b)
    assert r"\frac{3 a_{3}}{2 b_{0} \Delta t^{3}}" in coefficient_table(ff, "latex")


@pytest.mark.parametrize("text,expected", [("1-4", [1, 2, 3, 4]), ("2", [2]), ("1,3-4", [1, 3, 4])])
def test_parse_range(text, expected):
    assert parse_range(text, "x") == expected


@pytest.mark.parametrize("text", ["", "a", "4-1", "0-2", "1-99"])
def test_parse_range_rejects(text):
    with pytest.raises(StencilError):
        parse_range(text, "--derivatives")


def test_coefficient_table_cells_are_sympys_text():
    """Markdown and JSON cells carry str() of the closed forms and exact values."""
    ff = ffgen.design(
        "1e6*(s+15)/((s+10)*(s+20)*(s+30))", fs=2000, accuracy=3, discretization="matched"
    )
    rows = coefficient_table(ff, "json")
    closed = list(ff.b_closed) + list(ff.a_closed[1:])
    exact = list(ff.b_exact) + list(ff.a_exact[1:])
    assert [r["closed_form"] for r in rows] == [str(c) for c in closed]
    assert [r["exact"] for r in rows] == [str(e) for e in exact]
    md = coefficient_table(ff, "markdown")
    for c in closed:
        assert str(c).replace("|", r"\|") in md


def test_design_json_builds_no_markdown_table(monkeypatch, capsys):
    """--format json prints no table, so it builds none (a 40-pole design spent 0.5 s on it)."""
    import json

    from ffgen.cli import design as design_cli
    from ffgen.cli import main

    def no_table(*args, **kwargs):
        raise AssertionError("a Markdown table was built for JSON output")

    monkeypatch.setattr(design_cli, "coefficient_table", no_table)
    assert main(["design", "avgA", "--format", "json"]) == 0
    assert json.loads(capsys.readouterr().out)["closed_forms"]["b"][4] == "3*a_3/(2*b_0*dt**3)"


def _taylor_stencil(k, p):
    """Weights w_i of x_{i}..x_{i-k-p+1} with sum_i w_i x(t - i dt) = dt^k x^(k)(t) + O(dt^(k+p)),
    from the Taylor expansion solved in SymPy (independent of ffgen's stencils)."""
    import sympy as sp

    n = k + p
    w = sp.symbols(f"w0:{n}")
    eqs = [
        sum(w[i] * sp.Integer(-i) ** m for i in range(n)) - (sp.factorial(k) if m == k else 0)
        for m in range(n)
    ]
    sol = sp.solve(eqs, w, dict=True)[0]
    return [sol[v] for v in w]


@pytest.mark.parametrize("given,accuracy", [(1, 2), (2, 1), (2, 3)])
def test_sources_table_matches_a_hand_derivation(given, accuracy):
    import sympy as sp

    from ffgen.derive.plant import Plant
    from ffgen.derive.sources import design_sources
    from ffgen.report.tables import sources_table

    plant = Plant.from_string("7/(s^4 + 2*s^3 + 3*s^2 + 5*s + 11)")
    n = 4
    a = sp.symbols(f"a_0:{n + 1}")
    b0, dt = sp.Symbol("b_0"), sp.Symbol("dt", positive=True)
    # u = sum_{j<=g} a_j/b_0 x^(j) + sum_{j>g} a_j/b_0 BDM_{j-g}(x^(g)) / dt^(j-g)
    want = {k: [a[k] / b0] for k in range(given)}
    top = [a[given] / b0] + [0] * (n - given + accuracy)
    for j in range(1, n - given + 1):
        for i, wi in enumerate(_taylor_stencil(j, accuracy)):
            top[i] += a[given + j] / b0 * wi / dt**j
    while top and top[-1] == 0:
        top.pop()
    want[given] = top
    rows = sources_table(design_sources(plant, 200.0, given=given, accuracy=accuracy), "json")
    names = {str(s): s for s in (*a, b0, dt)}
    got = {}
    for r in rows:
        got.setdefault(r["derivative"], []).append(sp.sympify(r["closed_form"], locals=names))
    assert sorted(got) == list(range(given + 1))
    for k, forms in got.items():
        assert len(forms) == len(want[k])
        assert all(sp.simplify(f - e) == 0 for f, e in zip(forms, want[k])), k
    # values: the plant's numbers in the closed forms (a_0 = 11, ..., a_4 = 1, b_0 = 7)
    values = {a[i]: c for i, c in enumerate((11, 5, 3, 2, 1))} | {b0: 7, dt: sp.Rational(1, 200)}
    for r, form in zip(rows, (f for k in sorted(got) for f in want[k])):
        assert math.isclose(r["value"], float(form.subs(values)), rel_tol=1e-15)


def test_sources_table_groups_rows_per_input():
    from ffgen.derive.plant import Plant
    from ffgen.derive.sources import design_sources
    from ffgen.report.tables import sources_table

    src = design_sources(Plant.from_string("1/(s^3 + 2*s^2 + 3*s + 1)"), 100.0, given=1)
    md = sources_table(src, "markdown").splitlines()
    assert md[0] == "| Input | Coefficient | Closed form | Value |"
    assert [line.split("|")[1].strip() for line in md[2:]] == ["x", "x'", "", "", ""]
    tex = sources_table(src, "latex")
    assert tex.count(r"\midrule") == 2 and r"$\dot{x}$ & $\beta_{0}$" in tex
