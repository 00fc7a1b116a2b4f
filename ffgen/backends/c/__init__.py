"""Standalone C core: ``<name>.h`` and ``<name>.c`` (C89 and C99, no libc, no statics).

The controller ``u_i = sum_k b_k x_{i-k} - sum_{k>=1} a_k u_{i-k}`` is emitted with its taps
as literals in a fully unrolled step: no loops, no arrays of coefficients, no library calls,
so the object file has no undefined symbols and the evaluation order (left to right, as
written) is fixed; built without FMA contraction it gives the same bits on every IEEE 754
machine. The state lives in a caller-owned struct (one per controller instance).
"""

from __future__ import annotations

from ffgen.derive.naming import check_name, macro_prefix
from ffgen.backends.base import banner_lines, c_double, c_float, render_template

__all__ = ["render", "coefficient_rows", "comment_safe", "PRECISIONS"]

PRECISIONS = ("double", "float")


def comment_safe(text: str) -> str:
    """Text that cannot end or nest a C comment."""
    return str(text).replace("*/", "* /").replace("/*", "/ *")


def _closed_text(expr) -> str:
    import sympy
    return comment_safe(sympy.ccode(expr, standard="C99"))


def _exact_text(value) -> str:
    import sympy
    value = sympy.sympify(value)
    text = str(value)
    if not (value.is_Integer or value.is_Float):
        text += f" = {sympy.N(value, 25)}"
    return comment_safe(text)


def coefficient_rows(ff, literal) -> list[dict]:
    """One row per tap: label, macro suffix, literal, closed form and exact value (or None)."""
    rows = []
    for kind, values, closed, exact, start in (
            ("b", ff.b, ff.b_closed, ff.b_exact, 0),
            ("a", ff.a, ff.a_closed, ff.a_exact, 1)):
        for k in range(start, len(values)):
            rows.append({
                "kind": kind, "index": k, "label": f"{kind}[{k}]",
                "macro": f"{kind.upper()}{k}", "literal": literal(values[k]),
                "closed": _closed_text(closed[k]) if closed is not None else None,
                "exact": _exact_text(exact[k]) if exact is not None else None})
    return rows


def dc_gain(ff) -> float:
    """B(1)/A(1), from the exact values when the design has them (rounded once)."""
    from fractions import Fraction
    if ff.b_exact is not None and ff.a_exact is not None:
        import sympy
        return float(sympy.N(sympy.Add(*ff.b_exact) / sympy.Add(*ff.a_exact), 40))
    return float(sum(map(Fraction, ff.b)) / sum(map(Fraction, ff.a)))


def context(ff, precision: str = "double", report=None) -> dict:
    """Everything the C templates print, formatted here (templates only loop)."""
    from ffgen.errors import CodegenError
    if precision not in PRECISIONS:
        raise CodegenError(f"unknown precision {precision!r}; choose double or float")
    from ffgen.analysis.precision import precision_report
    name = check_name(ff.name)
    literal = c_double if precision == "double" else c_float
    report = report if report is not None else precision_report(ff)
    rows = coefficient_rows(ff, literal)
    nb, na = len(ff.b), len(ff.a) - 1
    return {
        "name": name, "NAME": macro_prefix(name), "real": precision,
        "banner": [comment_safe(line) for line in banner_lines(ff, "c/controller.h.j2")],
        "banner_c": [comment_safe(line) for line in banner_lines(ff, "c/controller.c.j2")],
        "report": [comment_safe(line) for line in report.lines(precision)],
        "nb": nb, "na": na, "fs": c_double(ff.fs), "dt": c_double(ff.dt),
        "b_rows": [r for r in rows if r["kind"] == "b"],
        "a_rows": [r for r in rows if r["kind"] == "a"],
        "symbols": [f"{comment_safe(k)} = {_exact_text(v)}" for k, v in ff.symbols],
        "dc_gain": literal(dc_gain(ff)), "zero": literal(0.0),
        "x_hist": [f"x[{k}]" for k in range(nb - 1)],
        "u_hist": [f"u[{k}]" for k in range(na)],
    }


def render(ff, *, precision: str = "double", report=None) -> dict:
    """``{"<name>.h": text, "<name>.c": text}`` for a DiscreteFeedforward.

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; ``ff.name`` must be a C identifier (see :func:`naming.check_name`).
    precision : {"double", "float"}
        Type of ``<name>_real``. This function does not refuse float; ``generate`` does.
    report : PrecisionReport, optional
        Printed in the header; computed with default assumptions when omitted.
    """
    ctx = context(ff, precision, report)
    return {f"{ctx['name']}.h": render_template("c/controller.h.j2", **ctx),
            f"{ctx['name']}.c": render_template("c/controller.c.j2", **ctx)}
