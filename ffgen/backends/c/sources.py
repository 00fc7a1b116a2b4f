"""The C core of a controller on x and its derivatives (a SourcedFeedforward): one unit.

``u_i = sum_k (G_k x^(k))_i``: each input ``x``, ``x_d1`` (x'), ``x_d2`` (x'') has its own
filter G_k (one :func:`~ffgen.backends.c.kernel.kernel` each, its state fields and
coefficient macros prefixed ``d<k>_`` / ``<NAME>_D<k>_``), all in one caller-owned state and
one step ``<name>_step(state, x, x_d1, x_d2)``; the outputs of the filters are summed in the
order of the inputs. Reset puts the controller at rest at x0: the filter on x as a single
design's, the filters on the derivatives at rest at 0. One realization for every input
(each part with its own difference weights in the difference form).
"""

from __future__ import annotations

from ffgen.backends.banner import banner_lines as _banner_lines
from ffgen.backends.c.kernel import TEMPLATES, design_block, kernel, signature, through_view
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import resolve_realization
from ffgen.backends.guard import CGuard, input_limits, status_doc
from ffgen.backends.inputs import part_reports, provenance_lines, source_inputs
from ffgen.backends.layout import wrap
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.version import __version__

__all__ = ["context"]


def _heading(i) -> list[str]:
    part = i.part
    method = part.method + (f", accuracy {part.accuracy}" if part.accuracy else "")
    k = i.derivative
    shape = (
        f"FIR, {len(part.b)} tap" + ("s" if len(part.b) > 1 else "")
        if len(part.a) == 1
        else f"IIR, {len(part.b)} taps b, {len(part.a)} taps a"
    )
    return [
        f"Input {i.arg} = {i.label}: the filter G_{k}(z) = B_{k}(z^-1) / A_{k}(z^-1) on "
        f"{i.label} (part {part.name}, {method}; {shape}).",
    ]


def _docs(name: str, inputs, reset_doc: str) -> dict:
    doxygen = CPrinter().doxygen
    state = ("state", "the caller-owned state of one controller instance (written)", "out")
    updated = ("state", "the caller-owned state of one controller instance (updated)", "in,out")
    step_params = [updated] + [
        (
            i.arg,
            f"{i.label} at this sample"
            + (" (the desired displacement)" if not i.derivative else " (from the integrator)"),
        )
        for i in inputs
    ]
    sums = " + ".join(f"G_{i.derivative} {i.label}" for i in inputs)
    return {
        "init": doxygen("Zero the history of every input: at rest at x = 0.", [state]),
        "reset": doxygen(
            f"Put the controller at rest at x0 ({reset_doc}), so that the first command "
            "after a start at x0 is not a derivative spike.",
            [updated, ("x0", "the rest position (the desired displacement held before the start)")],
        ),
        "step": doxygen(
            f"One sample: the command u = {sums} for this step's inputs.",
            step_params,
            "the command u_i",
        ),
        "process": doxygen(
            f"A block of samples: u[k] = {name}_step(state, "
            + ", ".join(f"{i.arg}[k]" for i in inputs)
            + ") for k = 0 .. n-1, in order.",
            [updated]
            + [(i.arg, f"n samples of {i.label}") for i in inputs]
            + [
                ("u", "n commands (may be the same array as x)", "out"),
                ("n", "the number of samples"),
            ],
        ),
    }


def _summary(name: str, inputs, realization: str) -> list[str]:
    terms = " + ".join(f"(G_{i.derivative} {i.label})_i" for i in inputs)
    form = (
        "B_k(z^-1) = sum_j b_k[j] z^-j (taps)"
        if realization == "direct"
        else "B_k = sum_j w_k[j] nabla^j, nabla x_i = x_i - x_{i-1} (weights, difference form)"
    )
    text = [
        "Feedforward controller on the desired displacement x and the derivatives the "
        "numerical integrator provides: one filter G_k(z) = B_k(z^-1) / A_k(z^-1) per input, "
        f"the outputs summed in this order, each listed with closed forms and exact values "
        f"in {name}.c:",
        "",
        f"    u_i = {terms}",
        "",
        f"with {form}. Inputs: "
        + ", ".join(i.text for i in inputs)
        + ". u: command (units of the plant's input and output). "
        f"Call {name}_step once per sample at FS, or {name}_process on a block; no "
        "allocation, no library calls, reentrant.",
    ]
    return [
        w
        for line in text
        for w in ([line] if line.startswith("    ") else wrap(line, "", "", 96) if line else [""])
    ]


def context(ff, precision: str = "double", report=None, realization=None) -> dict:
    """Everything the C templates print for a SourcedFeedforward (templates only loop).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design.
    precision : {"double", "float"}
        Arithmetic of the emitted code.
    report : PrecisionReport, optional
        The design's precision report (computed when omitted).
    realization : {"direct", "difference"}, optional
        How the step is evaluated (default: the report's choice).
    """
    report, realization = resolve_realization(ff, precision, report, realization)
    reports = part_reports(ff, getattr(report, "options", None))
    name = check_name(ff.name)
    NAME = macro_prefix(name)
    printer = CPrinter(precision)
    zero = printer.literal(0.0)
    inputs = source_inputs(ff)
    sizes = [("N_INPUTS", len(inputs), "Number of inputs: x and the derivatives it is given.")]
    blocks, kernels = [], []
    for i in inputs:
        prefix = f"{NAME}_{macro_prefix(i.tag[:-1])}"
        block = design_block(i.part, prefix, printer, realization, heading=_heading(i))

        def coef(kind, k, prefix=prefix):
            return f"{prefix}_DC_GAIN" if kind == "dc" else f"{prefix}_{kind.upper()}{k}"

        kern = kernel(
            name,
            block["n_num"],
            block["n_den"],
            realization,
            coef,
            zero,
            x=i.arg,
            tag=i.tag,
            rest="x0" if i.derivative == 0 else zero,
            what=i.what,
        )
        blocks.append(dict(block, LABEL=None, what=i.part.name))
        kernels.append(kern)
        sizes += [
            (
                f"{macro_prefix(i.tag)}NB",
                block["n_num"],
                f"Number of numerator coefficients of the filter on {i.label}.",
            ),
            (
                f"{macro_prefix(i.tag)}NA",
                block["n_den"],
                f"Number of denominator taps of the filter on {i.label} (0: FIR).",
            ),
        ]
    limits = input_limits([i.derivative for i in inputs], ff.fs, precision)
    guard = CGuard(name, NAME, printer, [(i.arg, lim) for i, lim in zip(inputs, limits)])
    x_prefix = [f"{NAME}_{macro_prefix(i.tag[:-1])}" for i in inputs if i.derivative == 0]
    held = f"{x_prefix[0]}_DC_GAIN * x0" if x_prefix else zero
    fields = [f for k in kernels for f in k["fields"]] + guard.fields()
    init = [s for k in kernels for s in k["init"]] + guard.init()
    reset = [s for k in kernels for s in k["reset_decls"]] + ["state->status = 0u;"]
    reset += [s for k in kernels for s in k["reset"]]
    reset += guard.reset(["x0" if i.derivative == 0 else zero for i in inputs], held)
    if not x_prefix:
        reset.append("(void)x0; /* no input on x: nothing rests at x0 */")
    post = [s for k in kernels for s in k["post"]]
    total = " + ".join(f"{i.tag}u" for i in inputs)
    real = f"{name}_real"
    reset_doc = "the filter on x at rest at x0, the filters on the derivatives at rest at 0"
    head = ["Provenance (info of the design):"] + ["  " + line for line in provenance_lines(ff)]
    report_blocks = [head] + [
        [f"Input {i.arg} = {i.label} ({i.part.name}):"] + r.lines(precision, realization)
        for i, r in zip(inputs, reports)
    ]
    return {
        "name": name,
        "NAME": NAME,
        "real": precision,
        "version": __version__,
        "realization": realization,
        "bank": False,
        "banner": printer.header(_banner_lines(ff, TEMPLATES[0])),
        "banner_c": printer.header(_banner_lines(ff, TEMPLATES[1])),
        "reports": [printer.header(block) for block in report_blocks],
        "summary": _summary(name, inputs, realization),
        "size_macros": sizes,
        "process_inputs": [i.arg for i in inputs],
        "fs": printer.double(ff.fs),
        "dt": printer.double(ff.dt),
        "designs": blocks,
        "state_doc": wrap(
            "Caller-owned state, one per controller instance: for each input the history of "
            "its filter (past samples or their differences, and past outputs of an IIR part).",
            "",
            "",
            96,
        ),
        "fields": fields,
        "sig": {
            "init": signature("void", f"{name}_init", [f"{name}_state *state"]),
            "reset": signature("void", f"{name}_reset", [f"{name}_state *state", f"{real} x0"]),
            "step": signature(
                real, f"{name}_step", [f"{name}_state *state"] + [f"{real} {i.arg}" for i in inputs]
            ),
            "process": signature(
                "void",
                f"{name}_process",
                [f"{name}_state *state"]
                + [f"const {real} *{i.arg}" for i in inputs]
                + [f"{real} *u", "size_t n"],
            ),
        },
        "table_fields": [],
        "doc": _docs(name, inputs, reset_doc),
        "init_body": through_view(init),
        "reset_body": through_view(reset),
        "reset_doc": reset_doc,
        "step_decls": [f"{real} u;"] + [d for k in kernels for d in k["decls"]],
        "step_pre": [s for k in kernels for s in k["pre"]],
        "step_sum": [s for k in kernels for s in k["sum"]] + [f"u = {total};"],
        "step_post": post,
        "step_check": guard.check(),
        "step_command": guard.command(),
        "step_finish": guard.finish(),
        "limit_macros": guard.macros(),
        "status_macros": guard.status_macros(),
        "policy": status_doc(name, [i.arg for i in inputs]),
    }
