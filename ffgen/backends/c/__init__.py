"""Standalone C core: ``<name>.h`` and ``<name>.c`` (C89 and C99, no libc, no statics).

The controller ``u_i = sum_k b_k x_{i-k} - sum_{k>=1} a_k u_{i-k}`` is emitted with its taps
as literals in a fully unrolled step: no loops, no arrays of coefficients, no library calls,
so the object file has no undefined symbols and the evaluation order (left to right, as
written) is fixed; built without FMA contraction it gives the same bits on every IEEE 754
machine. The state lives in a caller-owned struct (one per controller instance).
"""

from __future__ import annotations

from ffgen.analysis.precision import precision_report
from ffgen.backends.base import (
    Backend,
    banner_lines,
    c_double,
    c_float,
    check_precision,
    coefficient_rows,
    comment_safe,
    dc_gain,
    exact_symbol_lines,
    render_template,
)
from ffgen.derive.naming import check_name, macro_prefix

__all__ = ["render", "context", "BACKEND"]

TEMPLATES = ("c/controller.h.j2", "c/controller.c.j2")


def context(ff, precision: str = "double", report=None) -> dict:
    """Everything the C templates print, formatted here (templates only loop)."""
    check_precision(precision)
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
        "symbols": exact_symbol_lines(ff),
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
    header, source = TEMPLATES
    return {f"{ctx['name']}.h": render_template(header, **ctx),
            f"{ctx['name']}.c": render_template(source, **ctx)}


BACKEND = Backend(name="c", render=render, templates=TEMPLATES)
