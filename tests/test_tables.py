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
