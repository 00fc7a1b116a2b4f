"""Python module ``<name>.py``: standard library only, one class ``Controller``.

The step is unrolled with the coefficients as literals and evaluated in the same order as the
C core, in either realization (``direct``: taps b_k on past samples; ``difference``: weights
w_k on backward differences, see :mod:`ffgen.backends.c`), so in double (Python floats) it
returns the same bits as the C build without FMA contraction. ``filter`` runs a block through
``step`` and returns a numpy array when it is given one (numpy is then already imported; the
module never imports it).
"""

from __future__ import annotations

import keyword

from ffgen.backends.base import (
    Backend,
    banner_lines,
    coefficients,
    dc_gain,
    render_template,
    resolve_realization,
    wrap,
)
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError

__all__ = ["render", "py_float", "BACKEND"]

TEMPLATE = "python/module.py.j2"


def py_float(value) -> str:
    """A Python float literal that round-trips exactly."""
    text = repr(float(value))
    return text if ("." in text or "e" in text or "n" in text) else text + ".0"


def _term(sign: int, value, variable: str) -> str:
    value = sign * float(value)
    op = "-" if value < 0 or (value == 0 and str(value).startswith("-")) else "+"
    return f"{op} {py_float(abs(value))} * {variable}"


def _tuple(name: str, values) -> list[str]:
    """``NAME = (v0, v1, ...,)`` within 100 columns."""
    text = ", ".join(py_float(v) for v in values) + ",)"
    return wrap(text, f"{name} = (", " " * (len(name) + 4))


def _comment_rows(coeffs) -> list[str]:
    """``#   b[0] = literal = closed form = exact value`` lines, wrapped at 100 columns."""
    lines = []
    for row in coeffs.rows:
        text = f"{row['label']} = {row['literal']}"
        text += f" = {row['closed']}" if row["closed"] else ""
        text += f" = {row['exact']}" if row["exact"] else ""
        lines += wrap(text, "#   ", "#       ")
    return lines


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict:
    """``{"<name>.py": text}``. Python floats are IEEE double: ``precision`` is accepted for a
    uniform interface and only "double" is meaningful (float is recorded in the docstring);
    ``report`` is not printed in the module; ``realization`` as for the C core (default: the
    report's choice for ``precision``)."""
    report, realization = resolve_realization(ff, precision, report, realization)
    name = check_name(ff.name)
    if keyword.iskeyword(name):
        raise CodegenError(
            f"design name {name!r} is a Python keyword; the module could not "
            "be imported; choose another name"
        )
    coeffs = coefficients(ff, py_float, realization)
    diff = realization == "difference"
    num = [float(r["literal"]) for r in coeffs.of("w" if diff else "b")]
    nb, na = len(num), len(ff.a) - 1
    hist = [f"d{k}" for k in range(nb - 1)] if diff else [f"x{k + 1}" for k in range(nb - 1)]
    values = ["x_desired"] + ([f"n{k}" for k in range(1, nb)] if diff else hist)
    differences = (
        [f"n{k} = {'x_desired' if k == 1 else f'n{k - 1}'} - d{k - 1}" for k in range(1, nb)]
        if diff
        else []
    )
    ctx = {
        "name": name,
        "realization": realization,
        "banner": banner_lines(ff, TEMPLATE),
        "precision_note": precision != "double",
        "nb": nb,
        "na": na,
        "fs": py_float(ff.fs),
        "comment_rows": _comment_rows(coeffs),
        "definitions": [
            w for n, t in coeffs.definitions for w in wrap(t, f"#   {n} = ", "#       ")
        ],
        "b_tuple": _tuple("B", ff.b),
        "a_tuple": _tuple("A", ff.a),
        "w_tuple": _tuple("W", num) if diff else None,
        "dc_gain": py_float(dc_gain(ff)),
        "x_hist": hist,
        "x_rest": ["x0"] + ["0.0"] * (nb - 2) if diff else ["x0"] * (nb - 1),
        "x_next": values[: nb - 1],
        "u_hist": [f"u{k + 1}" for k in range(na)],
        "differences": differences,
        "first_term": f"{py_float(num[0])} * x_desired",
        # a + (-c)*v == a - c*v exactly in IEEE arithmetic, so the signs may be split off
        "terms": [_term(+1, v, values[k]) for k, v in enumerate(num) if k]
        + [_term(-1, v, f"u{k}") for k, v in enumerate(ff.a) if k],
    }
    return {f"{name}.py": render_template(TEMPLATE, **ctx)}


BACKEND = Backend(name="python", render=render, templates=(TEMPLATE,), accepts=("realization",))
