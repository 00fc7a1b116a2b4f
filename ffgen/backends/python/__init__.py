"""Python module ``<name>.py``: standard library only, one class ``Controller``.

The step is unrolled with the coefficients as literals and evaluated in the same order as the
C core, in either realization (``direct``: taps b_k on past samples; ``difference``: weights
w_k on backward differences, see :mod:`ffgen.backends.c`), so in double (Python floats) it
returns the same bits as the C build without FMA contraction. ``filter`` runs a block through
``step`` and returns a numpy array when it is given one (numpy is then already imported; the
module never imports it).

A :class:`~ffgen.derive.sources.SourcedFeedforward` gives the same API with one argument per
input: ``step(x, x_d1, x_d2)`` and ``filter(xs, xs_d1, xs_d2)``, one filter per input summed
in the order of the C core; the constants B, A, W, NB, NA, DC_GAIN then hold one entry per
input (in the order of ``DERIVATIVES``).
"""

from __future__ import annotations

import keyword

from ffgen.backends.banner import banner_lines
from ffgen.backends.checks import resolve_realization
from ffgen.backends.coefficients import coefficients, dc_gain
from ffgen.backends.guard import STATUS_BITS, PyGuard, input_limits, status_doc
from ffgen.backends.inputs import source_inputs
from ffgen.backends.layout import wrap
from ffgen.backends.protocol import Generator, Target
from ffgen.backends.python.printer import PythonPrinter, py_float
from ffgen.backends.templating import render_template
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError

__all__ = ["render", "py_float", "REGISTRY"]

TEMPLATE = "python/module.py.j2"
PRINTER = PythonPrinter()


def _term(sign: int, value, variable: str) -> str:
    value = sign * float(value)
    op = "-" if value < 0 or (value == 0 and str(value).startswith("-")) else "+"
    return f"{op} {py_float(abs(value))} * {variable}"


def _comment_rows(coeffs) -> list[str]:
    """``#   b[0] = literal = closed form = exact value`` lines, wrapped at 100 columns."""
    lines = []
    for row in coeffs.rows:
        text = f"{row['label']} = {row['literal']}"
        text += f" = {row['closed']}" if row["closed"] else ""
        text += f" = {row['exact']}" if row["exact"] else ""
        lines += wrap(text, "#   ", "#       ")
    return lines


def _part(ff, num, realization, *, x="x_desired", tag="", rest="x0", dc="DC_GAIN") -> dict:
    """The statements of one filter's step, init and reset (the names prefixed by ``tag``)."""
    diff = realization == "difference"
    nb, na = len(num), len(ff.a) - 1
    hist = (
        [f"{tag}d{k}" for k in range(nb - 1)] if diff else [f"{tag}x{k + 1}" for k in range(nb - 1)]
    )
    values = [x] + ([f"{tag}n{k}" for k in range(1, nb)] if diff else hist)
    differences = [
        f"{tag}n{k} = {x if k == 1 else f'{tag}n{k - 1}'} - {tag}d{k - 1}" for k in range(1, nb)
    ]
    out = f"{tag}u"
    pad = " " * (8 + len(out) + 4)  # under the first term: "        u = ("
    zero = rest != "x0"
    return {
        "x_slot": f"_{tag}x",
        "u_slot": f"_{tag}u",
        "x_hist": hist,
        "x_rest": ([rest] + ["0.0"] * (nb - 2) if diff else [rest] * (nb - 1)),
        "x_next": values[: nb - 1],
        "u_hist": [f"{tag}u{k + 1}" for k in range(na)],
        "u_rest": "0.0" if zero else f"{tag}u0",
        "reset_lines": [] if zero or (tag and not na) else [f"{tag}u0 = {dc} * x0"],
        "differences": differences if diff else [],
        "out": out,
        "first_term": f"{py_float(num[0])} * {x}",
        # a + (-c)*v == a - c*v exactly in IEEE arithmetic, so the signs may be split off
        "terms": [pad + _term(+1, v, values[k]) for k, v in enumerate(num) if k]
        + [pad + _term(-1, v, f"{tag}u{k}") for k, v in enumerate(ff.a) if k],
    }


def _check(name: str) -> str:
    name = check_name(name)
    if keyword.iskeyword(name):
        raise CodegenError(
            f"design name {name!r} is a Python keyword; the module could not "
            "be imported; choose another name"
        )
    return name


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict:
    """``{"<name>.py": text}``. Python floats are IEEE double: ``precision`` is accepted for a
    uniform interface and only "double" is meaningful (float is recorded in the docstring);
    ``report`` is not printed in the module; ``realization`` as for the C core (default: the
    report's choice for ``precision``). ``ff`` is a DiscreteFeedforward or a
    SourcedFeedforward (one argument per input).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design.
    precision : {"double", "float"}
        The C core's arithmetic (recorded; Python computes in double).
    report : PrecisionReport, optional
        The design's precision report.
    realization : {"direct", "difference"}, optional
        How the step is evaluated.
    """
    report, realization = resolve_realization(ff, precision, report, realization)
    name = _check(ff.name)
    ctx = _CONTEXTS[ff.kind](ff, realization)
    ctx.update(_guard_context(ff, ctx))
    ctx.update(
        first_block=ctx["blocks"][0],
        name=name,
        realization=realization,
        banner=PRINTER.banner(banner_lines(ff, TEMPLATE)),
        precision_note=precision != "double",
        fs=py_float(ff.fs),
    )
    return {f"{name}.py": render_template(TEMPLATE, **ctx)}


def _guard_context(ff, ctx) -> dict:
    """The bad-data policy's lines (docs/safety.md), the same order of operations as the C."""
    orders = [i.derivative for i in source_inputs(ff)] if ctx["sourced"] else [0]
    guard = PyGuard(list(zip(ctx["args"], input_limits(orders, ff.fs))))
    rests = ["x0" if k == 0 else "0.0" for k in orders]
    if 0 not in orders:
        held = "0.0"
    else:
        held = f"DC_GAIN[{orders.index(0)}] * x0" if ctx["sourced"] else "DC_GAIN * x0"
    limits = ["self.x_limit = X_LIMITS", "self.u_limit = U_LIMIT"]
    return {
        "x_limits": guard.limits(),
        "status_bits": STATUS_BITS,
        "guard_all": wrap(
            ", ".join(f'"{n}"' for n in ("X_LIMITS", "U_LIMIT", *(b[0] for b in STATUS_BITS)))
            + ",",
            "",
            "",
            92,
        ),
        "guard_slots": wrap(
            ", ".join(f'"{n}"' for n in PyGuard.SLOTS + ("status",)) + ",", "", "", 88
        ),
        "guard_init": limits + guard.reset(["0.0"] * len(orders), "0.0"),
        "guard_reset": limits + guard.reset(rests, held),
        "guard_check": guard.check(),
        "guard_command": guard.command(),
        "guard_finish": guard.finish(),
        "policy": [
            w for line in status_doc(ff.name, ctx["args"], "python") for w in wrap(line, "", "", 96)
        ],
    }


def _single_context(ff, realization) -> dict:
    coeffs = coefficients(ff, PRINTER, realization)
    diff = realization == "difference"
    num = [float(r["literal"]) for r in coeffs.of("w" if diff else "b")]
    return {
        "sourced": False,
        "nb": len(num),
        "na": len(ff.a) - 1,
        "comment_rows": _comment_rows(coeffs),
        "definitions": [
            w for n, t in coeffs.definitions for w in wrap(t, f"#   {n} = ", "#       ")
        ],
        "b_tuple": PRINTER.tuple("B", ff.b),
        "a_tuple": PRINTER.tuple("A", ff.a),
        "w_tuple": PRINTER.tuple("W", num) if diff else None,
        "dc_gain": py_float(dc_gain(ff)),
        "parts": [_part(ff, num, realization)],
        "total": None,
        "args": ["x_desired"],
        "blocks": ["xs"],
        "example": "[0.01, 0.0101, 0.0102]",
        "class_doc": "One controller instance with its own history ("
        + ("differences nabla^k x_{i-1}" if diff else "newest first")
        + ").",
        "reset_doc": "At rest at x0: x history = x0, u history = DC gain * x0 (no start-up spike).",
        "step_doc": "The command for the desired displacement at this sample.",
    }


def _sourced_context(ff, realization) -> dict:
    diff = realization == "difference"
    inputs = source_inputs(ff)
    parts, rows, definitions, nums = [], [], [], []
    for index, i in enumerate(inputs):
        coeffs = coefficients(i.part, PRINTER, realization)
        num = [float(r["literal"]) for r in coeffs.of("w" if diff else "b")]
        nums.append(num)
        rows += [f"# input {index}: {i.arg} = {i.label} ({i.part.name})"] + _comment_rows(coeffs)
        definitions += [
            w
            for n, t in coeffs.definitions
            for w in wrap(t, f"#   {n} (input {index}) = ", "#       ")
        ]
        parts.append(
            _part(
                i.part,
                num,
                realization,
                x=i.arg,
                tag=i.tag,
                rest="x0" if i.derivative == 0 else "0.0",
                dc=py_float(dc_gain(i.part)),
            )
        )
    args = [i.arg for i in inputs]
    sizes = [len(n) for n in nums]
    return {
        "sourced": True,
        "sum_formula": " + ".join(f"(G_{i.derivative} {i.label})_i" for i in inputs),
        "inputs_text": ", ".join(i.text for i in inputs),
        "derivatives": "(" + "".join(f"{k}, " for k in ff.derivatives).rstrip() + ")",
        "nb": "(" + "".join(f"{n}, " for n in sizes).rstrip() + ")",
        "na": "(" + "".join(f"{len(i.part.a) - 1}, " for i in inputs).rstrip() + ")",
        "comment_rows": rows,
        "definitions": definitions,
        "b_tuple": PRINTER.nested("B", [i.part.b for i in inputs]),
        "a_tuple": PRINTER.nested("A", [i.part.a for i in inputs]),
        "w_tuple": PRINTER.nested("W", nums) if diff else None,
        "dc_gain": "(" + ", ".join(py_float(dc_gain(i.part)) for i in inputs) + ",)",
        "parts": parts,
        "total": " + ".join(p["out"] for p in parts),
        "args": args,
        "blocks": ["xs" if a == "x" else f"xs_{a[2:]}" for a in args],
        "example": ", ".join(
            "[0.01, 0.0101, 0.0102]" if i.derivative == 0 else "[0.0, 0.0, 0.0]" for i in inputs
        ),
        "class_doc": "One controller instance: the history of each input's filter.",
        "reset_doc": "At rest at x0: x history = x0, derivative histories 0 (no start-up spike).",
        "step_doc": "The command for this sample's " + ", ".join(i.label for i in inputs) + ".",
    }


_CONTEXTS = {"feedforward": _single_context, "sourced": _sourced_context}
"""The template variables of each feedforward kind."""

REGISTRY = (
    Target("python", PythonPrinter),
    Generator("feedforward", "python", render, (TEMPLATE,)),
    Generator("sourced", "python", render, (TEMPLATE,)),
)
