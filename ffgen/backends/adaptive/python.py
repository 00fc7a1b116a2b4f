"""The Python module of an adaptive feedforward: ``<name>.py``, standard library only.

Its ``Controller`` runs the step of :class:`ffgen.analysis.adaptive_step.AdaptiveRunner` with the
design's numbers as literals, in the same order of operations as the generated C (explicit
left-to-right sums from 0.0, the clips as Python's ``min``/``max`` evaluate them), so the
commands and coefficients agree with the reference and the C to rounding.
"""

from __future__ import annotations

from ffgen.analysis import adaptive_step
from ffgen.analysis.bad_data import REG_LIMIT, STATUS_BITS, input_limits
from ffgen.backends.banner import banner_lines
from ffgen.backends.guard import status_doc
from ffgen.backends.layout import wrap
from ffgen.backends.python.printer import PythonPrinter, py_float
from ffgen.backends.templating import render_template

__all__ = ["render_python", "TEMPLATE", "TEMPLATES", "argument_names"]

TEMPLATE = "python/adaptive.py.j2"
TEMPLATES = (TEMPLATE,)
PRINTER = PythonPrinter()


def argument_names(adf) -> list[str]:
    """The step's arguments: x, x_d1, x_d2 (up to ``given``) then xm.

    Parameters
    ----------
    adf : AdaptiveFeedforward
        The adaptive design (its tuning included).
    """
    return ["x"] + [f"x_d{k}" for k in range(1, adf.given + 1)] + ["xm"]


def _constants(adf) -> list[str]:
    py_tuple, py_nested = PRINTER.tuple, PRINTER.nested
    order = len(adf.filter_a) - 1
    lines = [
        f"N_TERMS = {len(adf.orders)}",
        f"N_ADAPT = {len(adf.adapt)}",
        f"N_HX = {len(adf.ff_weights[0])}  # history of x^(GIVEN), newest first",
        f"N_FILTER = {max(order, 1)}  # F's past outputs",
        f"N_HXF = {max((len(w) for w in adf.reg_weights), default=1)}  # F(x_m) history",
        f"WARMUP = {adf.warmup}",
    ]
    lines += py_tuple("THETA0", adf.theta0) + py_tuple("SCALE", adf.scale)
    lines += py_tuple("LOWER", adf.lower) + py_tuple("UPPER", adf.upper)
    lines += py_nested("FF_DIRECT", adf.ff_direct) + py_nested("FF_WEIGHTS", adf.ff_weights)
    lines += py_nested("REG_WEIGHTS", adf.reg_weights) + py_tuple("FILTER_A", adf.filter_a)
    scalars = [
        ("FILTER_GAIN", sum(adf.filter_a), "FILTER_A(1), summed as the reference does"),
        ("P0", adf.p0, "RLS initial covariance and variance bound (normalized)"),
        ("FORGETTING", adf.forgetting, "RLS forgetting factor"),
        ("GAIN", adf.gain, "normalized-gradient gain"),
        ("EPS", adaptive_step.GRADIENT_EPS, "keeps the normalizations finite at rest"),
        ("DEAD_ZONE", adf.dead_zone, "no update for |e| <= DEAD_ZONE"),
        ("U_MAX", adf.u_max, "command bound"),
    ]
    lines += [f"{n} = {py_float(v)}  # {doc}" for n, v, doc in scalars]
    lines += [
        f"SQRT_ITERATIONS = {adaptive_step.SQRT_ITERATIONS}",
        f"BIG = {py_float(2.0**64)}  # 2^64",
        f"SMALL = {py_float(2.0**-64)}  # 2^-64",
        f"DBL_MAX = {py_float(1.7976931348623157e308)}",
    ]
    # bad data (docs/safety.md): input limits (the step's arguments in order), the update's bound
    limits = "".join(f"{py_float(v)}, " for v in input_limits(orders_of(adf), adf.fs)).rstrip()
    lines += [f"X_LIMITS = ({limits})", f"REG_LIMIT = {py_float(REG_LIMIT)}"]
    lines += [f"{n} = {bit}  # {doc}" for n, bit, doc in STATUS_BITS]
    return lines


def orders_of(adf) -> list[int]:
    """The derivative order of each argument of the step (x, its given derivatives, x_m).

    Parameters
    ----------
    adf : AdaptiveFeedforward
    """
    return list(range(adf.given + 1)) + [0]


def render_python(adf) -> dict:
    """``{"<name>.py": text}`` of an :class:`~ffgen.designers.adaptive.AdaptiveFeedforward`.

    Parameters
    ----------
    adf : AdaptiveFeedforward
        The adaptive design (its tuning included).
    """
    args = argument_names(adf)
    inputs = args[:-1]
    ctx = {
        "banner": PRINTER.banner(banner_lines(adf, TEMPLATE)),
        "name": adf.name,
        "fs": py_float(adf.fs),
        "given": adf.given,
        "inputs": repr(tuple(adf.inputs)),
        "inputs_text": ", ".join(inputs),
        "top": inputs[-1],
        "law": adf.law,
        "orders": repr(tuple(adf.orders)),
        "adapted": repr(tuple(adf.adapted)),
        "constants": _constants(adf),
        "step_args": ", ".join(args),
        "given_list": ", ".join(f"float({a})" for a in inputs),
        "xm_doc": f"inputs {', '.join(inputs)}, measured displacement xm",
        "policy": [
            w
            for line in status_doc(adf.name, args, "python", adaptive=True)
            for w in wrap(line, "", "", 96)
        ],
        "rests": ", ".join("x0" if k == 0 else "0.0" for k in orders_of(adf)),
        "process_args": ", ".join(a + "s" for a in args),
        "example_args": ", ".join("0.0" for _ in args),
    }
    return {f"{adf.name}.py": render_template(TEMPLATE, **ctx)}
