"""Python module ``<name>.py``: standard library only, one class ``Controller``.

The step is unrolled with the taps as literals and evaluated in the same order as the C core,
so in double (Python floats) it returns the same bits as the C build without FMA contraction.
``filter`` runs a block through ``step`` and returns a numpy array when it is given one (numpy
is then already imported; the module never imports it).
"""

from __future__ import annotations

import keyword

from ffgen.backends.base import (
    Backend,
    banner_lines,
    check_precision,
    coefficient_rows,
    dc_gain,
    render_template,
)
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError

__all__ = ["render", "py_float", "BACKEND"]

TEMPLATE = "python/module.py.j2"


def py_float(value) -> str:
    """A Python float literal that round-trips exactly."""
    text = repr(float(value))
    return text if ("." in text or "e" in text or "n" in text) else text + ".0"


def _comment(text: str) -> str:
    return " ".join(str(text).split())


def _term(sign: int, value, variable: str) -> str:
    value = sign * float(value)
    op = "-" if value < 0 or (value == 0 and str(value).startswith("-")) else "+"
    return f"{op} {py_float(abs(value))} * {variable}"


def render(ff, *, precision: str = "double", report=None) -> dict:
    """``{"<name>.py": text}``. Python floats are IEEE double: ``precision`` is accepted for a
    uniform interface and only "double" is meaningful (float is recorded in the docstring);
    ``report`` is not printed in the module."""
    check_precision(precision)
    name = check_name(ff.name)
    if keyword.iskeyword(name):
        raise CodegenError(f"design name {name!r} is a Python keyword; the module could not "
                           "be imported; choose another name")
    rows = coefficient_rows(ff, py_float)
    for row in rows:
        row["closed"] = _comment(row["closed"]) if row["closed"] else None
        row["exact"] = _comment(row["exact"]) if row["exact"] else None
    nb, na = len(ff.b), len(ff.a) - 1
    ctx = {
        "name": name,
        "banner": banner_lines(ff, TEMPLATE),
        "precision_note": precision != "double",
        "nb": nb, "na": na, "fs": py_float(ff.fs),
        "b_rows": [r for r in rows if r["kind"] == "b"],
        "a_rows": [r for r in rows if r["kind"] == "a"],
        "b_literals": [py_float(v) for v in ff.b], "a_literals": [py_float(v) for v in ff.a],
        "dc_gain": py_float(dc_gain(ff)),
        "x_hist": [f"x{k + 1}" for k in range(nb - 1)],
        "u_hist": [f"u{k + 1}" for k in range(na)],
        "first_term": f"{py_float(ff.b[0])} * x_desired",
        # a + (-c)*v == a - c*v exactly in IEEE arithmetic, so the signs may be split off
        "terms": [_term(+1, v, f"x{k}") for k, v in enumerate(ff.b) if k]
                 + [_term(-1, v, f"u{k}") for k, v in enumerate(ff.a) if k],
    }
    return {f"{name}.py": render_template(TEMPLATE, **ctx)}


BACKEND = Backend(name="python", render=render, templates=(TEMPLATE,))
