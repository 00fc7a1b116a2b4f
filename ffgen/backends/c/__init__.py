"""Standalone C core: ``<name>.h``, ``<name>.c`` (C89 and C99, no libc, no statics) and the
build file ``<name>.mk``.

One kernel (:func:`ffgen.backends.c.kernel.kernel`) serves a single design, a bank of designs
and a controller on x and its derivatives (a SourcedFeedforward, one filter per input summed
in one step, :mod:`ffgen.backends.c.sources`):

* **direct** realization: ``u_i = sum_k b_k x_{i-k} - sum_{k>=1} a_k u_{i-k}``, the history
  x_{i-1}, x_{i-2}, ... in the state;
* **difference** realization: ``u_i = sum_k w_k nabla^k x_i - sum_{k>=1} a_k u_{i-k}`` with
  ``nabla x_i = x_i - x_{i-1}``, the weights w_k of B in powers of ``nabla = 1 - z^-1``; the
  state holds ``nabla^k x_{i-1}`` and each step differences once per order. The numerator is
  in differences for every design; the recursion over A is the direct form's.

The step is fully unrolled: no loops, no library calls, so the object has no undefined symbols
and the evaluation order (left to right, as written) is fixed; built without FMA contraction it
gives the same bits on every IEEE 754 machine. The state lives in a caller-owned struct (one
per controller instance). A single design has its coefficients as literal macros; a bank
(:func:`render_bank`) has one const table per design, selected by ``<name>_select``.
"""

from __future__ import annotations

import re

from ffgen.backends.bank import make_bank
from ffgen.backends.banner import banner_lines as _banner_lines
from ffgen.backends.banner import generated_line
from ffgen.backends.c import sources as _sources
from ffgen.backends.c.build import build_file
from ffgen.backends.c.kernel import TEMPLATES, design_block, kernel, signature, through_view
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import resolve_realization
from ffgen.backends.guard import CGuard, input_limits, status_doc
from ffgen.backends.layout import wrap
from ffgen.backends.protocol import Generator, Target
from ffgen.backends.templating import render_template
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.errors import CodegenError
from ffgen.version import __version__

__all__ = ["render", "render_bank", "context", "kernel", "signature", "REGISTRY", "TEMPLATES"]


def _docs(name: str, bank: bool, reset_doc: str) -> dict:
    """The Doxygen block of every function of the core."""
    doxygen = CPrinter().doxygen
    state = ("state", "the caller-owned state of one controller instance (written)", "out")
    updated = ("state", "the caller-owned state of one controller instance (updated)", "in,out")
    out = {
        "init": doxygen(
            "Zero the history: at rest at x = 0" + (", design 0 selected." if bank else "."),
            [state],
        ),
        "reset": doxygen(
            f"Put the controller at rest at x0 ({reset_doc}), so that the first "
            "command after a start at x0 is not a derivative spike"
            + (
                f"; for the selected design (call {name}_init once before: it selects design 0)."
                if bank
                else "."
            ),
            [updated, ("x0", "the rest position (the desired displacement held before the start)")],
        ),
        "step": doxygen(
            "One sample: the command for the desired displacement at this step.",
            [updated, ("x_desired", "the desired displacement x_i at this sample")],
            "the command u_i",
        ),
        "process": doxygen(
            f"A block of samples: u[k] = {name}_step(state, x[k]) for k = 0 .. n-1, in order.",
            [
                updated,
                ("x", "n desired displacements"),
                ("u", "n commands (may be the same array as x)", "out"),
                ("n", "the number of samples"),
            ],
        ),
    }
    if bank:
        out["select"] = doxygen(
            "Switch to another design of the bank between two samples. The history (the past "
            "samples or their differences, and the past commands) is kept, so the new design "
            "continues from the same past: no start-up transient. At rest at x the command "
            "moves from DC_old x to DC_new x (a FIR design at once, an IIR design through its "
            "recursion from the old commands); moving slowly, by the difference of the two "
            "designs' responses to the same past.",
            [
                updated,
                (
                    "design",
                    f"the index of the design, 0 .. {macro_prefix(name)}_N_DESIGNS "
                    "- 1 (the index macros of this header)",
                ),
            ],
            "0 on success, -1 for an index out of range (the state is then unchanged)",
        )
    return out


def _signatures(name: str, bank: bool) -> dict:
    real, state = f"{name}_real", f"{name}_state *state"
    out = {
        "init": signature("void", f"{name}_init", [state]),
        "reset": signature("void", f"{name}_reset", [state, f"{real} x0"]),
        "step": signature(real, f"{name}_step", [state, f"{real} x_desired"]),
        "process": signature(
            "void", f"{name}_process", [state, f"const {real} *x", f"{real} *u", "size_t n"]
        ),
    }
    if bank:
        out["select"] = signature("int", f"{name}_select", [state, "unsigned int design"])
    return out


def _summary(name: str, realization: str, bank: bool) -> list[str]:
    """The header's description: paragraphs wrapped at 96 columns, formulas kept as they are."""
    if realization == "direct":
        text = [
            f"Feedforward controller G_FF(z) = B(z^-1) / A(z^-1), taps b[k], a[k] in "
            f"ascending powers of z^-1 (a[0] = 1), listed with closed forms and exact "
            f"values in {name}.c:",
            "",
            "    u_i = sum_{k=0}^{NB-1} b[k] x_{i-k} - sum_{k=1}^{NA} a[k] u_{i-k}",
            "",
        ]
    else:
        text = [
            "Feedforward controller G_FF(z) = B(z^-1) / A(z^-1) with B in backward "
            "differences, B = sum_k w[k] nabla^k, nabla x_i = x_i - x_{i-1}; weights w[k] "
            "and taps a[k] (ascending powers of z^-1, a[0] = 1) with closed forms and "
            f"exact values in {name}.c:",
            "",
            "    u_i = sum_{k=0}^{NB-1} w[k] nabla^k x_i - sum_{k=1}^{NA} a[k] u_{i-k}",
            "",
            "nabla^k x_i comes from repeated differencing (exact for nearby samples), so "
            "every term is well scaled; for a FIR design a constant input x gives exactly "
            "w[0] x (the DC gain rounded once, times x).",
            "",
        ]
    text += [
        "x: desired displacement, u: command (units of the plant's input and output). "
        f"Call {name}_step once per sample at FS, or {name}_process on a block; no "
        "allocation, no library calls, reentrant."
    ]
    if bank:
        text += [
            "",
            f"A bank of designs: one const coefficient table each, one kernel, one "
            f"state; {name}_select switches design between two samples.",
        ]
    return [
        w
        for line in text
        for w in ([line] if line.startswith("    ") else wrap(line, "", "", 96) if line else [""])
    ]


def context(ff, precision: str = "double", report=None, realization=None) -> dict:
    """Everything the C templates print for one design, formatted here (templates loop).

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
    name = check_name(ff.name)
    return _unit_context(name, [ff], [report], precision, realization, bank=False, banner_for=ff)


def _unit_context(
    name, designs, reports, precision, realization, *, bank, labels=(), banner_for=None
) -> dict:
    NAME = macro_prefix(name)
    printer = CPrinter(precision)
    zero = printer.literal(0.0)
    if bank:
        blocks = [
            design_block(
                ff, f"{NAME}_{macro_prefix(lab)}", printer, realization, label=lab, index=i
            )
            for i, (ff, lab) in enumerate(zip(designs, labels))
        ]
    else:
        blocks = [design_block(designs[0], NAME, printer, realization)]
    nb = max(b["n_num"] for b in blocks)
    na = max(b["n_den"] for b in blocks)
    num = "b" if realization == "direct" else "w"
    if bank:
        for b in blocks:  # zero padding: a zero term adds exactly 0
            rows = [b["num_macros"] + [zero] * (nb - b["n_num"])]
            if na:
                rows.append(b["den_macros"] + [zero] * (na - b["n_den"]))
            b["table"] = [line for r in rows for line in wrap(", ".join(r) + " },", "{ ", "  ", 92)]
            b["table"].append(f"{b['prefix']}_DC_GAIN")  # for reset: held command, u history

        def coef(kind, k):
            if kind == "dc":
                return f"{name}_designs[state->design].dc_gain"
            return f"c->a[{k - 1}]" if kind == "a" else f"c->{kind}[{k}]"
    else:

        def coef(kind, k):
            return f"{NAME}_DC_GAIN" if kind == "dc" else f"{NAME}_{kind.upper()}{k}"

    kern = kernel(name, nb, na, realization, coef, zero)
    guard_limit = input_limits([0], designs[0].fs, precision)[0]
    guard = CGuard(name, NAME, printer, [("x_desired", guard_limit)])
    fields = list(kern["fields"]) + guard.fields()
    init = list(kern["init"]) + guard.init()
    reset = guard.reset(["x0"], f"{coef('dc', 0)} * x0")
    reset = list(kern["reset_decls"]) + ["state->status = 0u;"] + list(kern["reset"]) + reset
    decls = list(kern["decls"])
    check = guard.check()
    if bank:
        fields.append(
            {
                "decl": "unsigned int design",
                "doc": f"the selected design: set by {name}_select, 0 by init; an index out "
                f"of range (a state not initialised) is replaced by 0 with {NAME}_BAD_DESIGN",
            }
        )
        init.append("s->design = 0;")
        design_check = [
            f"if (state->design >= {NAME}_N_DESIGNS) {{",
            "    state->design = 0; /* never index past the table */",
            f"    state->status |= {NAME}_BAD_DESIGN;",
            "}",
        ]
        # reset: the index checked before the DC gain of the design is read
        at = reset.index("state->status = 0u;") + 1
        reset[at:at] = design_check
        decls.insert(0, f"const {name}_coeffs *c;")
        check = check[:1] + design_check + [f"c = &{name}_designs[state->design];"] + check[1:]
    if banner_for is not None:
        banner = _banner_lines(banner_for, TEMPLATES[0])
        banner_c = _banner_lines(banner_for, TEMPLATES[1])
        report_blocks = [reports[0].lines(precision, realization)]
    else:
        head = [
            f"Bank {name}: " + ", ".join(f"{lab} = {ff.name}" for lab, ff in zip(labels, designs)),
            f"Sampling: fs = {designs[0].fs:g} Hz (dt = {designs[0].dt!r} s)",
        ]
        banner = [generated_line(TEMPLATES[0]), *head]
        banner_c = [generated_line(TEMPLATES[1]), *head]
        report_blocks = [
            [f"Design {lab} ({ff.name}):"] + r.lines(precision, realization)
            for lab, ff, r in zip(labels, designs, reports)
        ]

    table_fields = [f"{name}_real {num}[{nb}]"] + ([f"{name}_real a[{na}]"] if na else [])
    table_fields.append(f"{name}_real dc_gain")
    kinds = (
        "past differences nabla^k x_{i-1}"
        if realization == "difference"
        else "past desired displacements"
    )
    reset_doc = (
        "history nabla^0 = x0, higher differences 0"
        if realization == "difference"
        else "x history = x0"
    ) + (", u history = DC gain * x0" if na else "")
    return {
        "name": name,
        "NAME": NAME,
        "real": precision,
        "version": __version__,
        "realization": realization,
        "bank": bank,
        "banner": printer.header(banner),
        "banner_c": printer.header(banner_c),
        "reports": [printer.header(block) for block in report_blocks],
        "summary": _summary(name, realization, bank),
        "size_macros": [
            ("NB", nb, "Number of numerator coefficients (taps b[k] or weights w[k])."),
            ("NA", na, "Number of denominator taps a[1] .. a[NA] (0: a FIR design)."),
        ],
        "process_inputs": ["x"],
        "fs": printer.double(designs[0].fs),
        "dt": printer.double(designs[0].dt),
        "designs": [
            dict(b, LABEL=macro_prefix(b["label"]) if b["label"] else None, what=designs[i].name)
            for i, b in enumerate(blocks)
        ],
        "state_doc": wrap(
            f"Caller-owned state, one per controller instance: the {kinds}"
            + (" and past commands" if na else "")
            + "."
            + (
                f" The history is common to every design of the bank ({name}_select keeps it)."
                if bank
                else ""
            ),
            "",
            "",
            96,
        ),
        "fields": fields,
        "sig": _signatures(name, bank),
        "table_fields": table_fields,
        "doc": _docs(name, bank, reset_doc),
        "init_body": through_view(init),
        "reset_body": through_view(reset),
        "reset_doc": reset_doc,
        "step_decls": decls,
        "step_pre": kern["pre"],
        "step_sum": kern["sum"],
        "step_post": kern["post"],
        "step_check": check,
        "step_command": guard.command(),
        "step_finish": guard.finish(),
        "limit_macros": guard.macros(),
        "status_macros": guard.status_macros(),
        "policy": status_doc(name, ["x_desired"]),
    }


_FUNCTIONS = ("init", "reset", "step", "process", "select")


def _header_view(ctx) -> dict:
    """The header's Doxygen pieces: file, brief, members with ``/**<`` docs, declarations."""
    printer = CPrinter(ctx["real"])
    name = ctx["name"]
    return {
        "file": f"{name}.h",
        "brief": f"Feedforward controller {name}: the C API of {name}.c.",
        "fields": [dict(f, lines=printer.member(f["decl"], f["doc"])) for f in ctx["fields"]],
        "policy_lines": [w for line in ctx["policy"] for w in wrap(line, "", "", 96)],
        "functions": [(ctx["doc"][k], ctx["sig"][k]) for k in _FUNCTIONS if k in ctx["sig"]],
    }


def _files(ctx) -> dict:
    header, source, build = TEMPLATES
    name = ctx["name"]
    ctx = dict(ctx, **_header_view(ctx))
    return {
        f"{name}.h": render_template(header, **ctx),
        f"{name}.c": render_template(source, **ctx),
        f"{name}.mk": build_file(
            name, [name], [line.replace(TEMPLATES[0], build) for line in ctx["banner"]]
        ),
    }


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict:
    """``{"<name>.h": text, "<name>.c": text, "<name>.mk": text}`` for a design.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design; ``ff.name`` must be a C identifier (see :func:`naming.check_name`). A
        SourcedFeedforward gives one controller with one input per derivative
        (:mod:`ffgen.backends.c.sources`).
    precision : {"double", "float"}
        Type of ``<name>_real``. This function does not refuse float; ``generate`` does.
    report : PrecisionReport, optional
        Printed in the header; computed with default assumptions when omitted.
    realization : {"direct", "difference"}, optional
        How the step is evaluated; by default the report's choice for ``precision``.
    """
    return _files(_CONTEXTS[ff.kind](ff, precision, report, realization))


def render_bank(
    name: str, designs, labels, *, precision: str = "double", reports=None, realization=None
) -> dict:
    """One C unit for several designs: a const table each, one kernel, ``<name>_select``.

    Parameters
    ----------
    name : str
        Name of the unit (files and symbols).
    designs : sequence of DiscreteFeedforward
        The designs, all at one sampling rate; index i is ``labels[i]``.
    labels : sequence of str
        One short C identifier per design (its index macro is ``<NAME>_<LABEL>``).
    precision : {"double", "float"}
        Arithmetic of the emitted code.
    reports : sequence of PrecisionReport, optional
        One per design (computed when omitted).
    realization : {"direct", "difference"}, optional
        One for the whole bank; by default "difference" when any design's report asks for it.
    """
    bank = make_bank(name, designs, labels)
    name, designs, labels = bank.name, list(bank.designs), list(bank.labels)
    resolved = [
        resolve_realization(ff, precision, r, realization)
        for ff, r in zip(designs, reports or [None] * len(designs))
    ]
    reports = [r for r, _ in resolved]
    if realization is None:
        realization = "difference" if any(x == "difference" for _, x in resolved) else "direct"
    ctx = _unit_context(name, designs, reports, precision, realization, bank=True, labels=labels)
    files = _files(ctx)
    _refuse_colliding_labels(files[f"{name}.h"], name, labels)
    return files


def _refuse_colliding_labels(header: str, name: str, labels) -> None:
    """A label whose index macro ``<NAME>_<LABEL>`` is also a macro of the unit (``fs``,
    ``nb``, ``dt``, ...) would redefine it: refused, read from the header itself so that no
    list of the unit's macros is kept by hand."""
    defined = re.findall(r"^#define (\w+)", header, flags=re.MULTILINE)
    twice = {m for m in defined if defined.count(m) > 1}
    bad = [lab for lab in labels if f"{macro_prefix(name)}_{macro_prefix(lab)}" in twice]
    if bad:
        raise CodegenError(
            f"bank label {bad[0]!r} names a macro the unit {name} defines "
            f"({macro_prefix(name)}_{macro_prefix(bad[0])}); choose another label"
        )


def render_bank_unit(bank, *, precision="double", report=None, realization=None) -> dict:
    """The generator of a :class:`~ffgen.backends.bank.Bank`: :func:`render_bank` of its
    designs (``report``: one precision report per design).

    Parameters
    ----------
    bank : Bank
    precision : {"double", "float"}
    report : sequence of PrecisionReport, optional
    realization : {"direct", "difference"}, optional
    """
    return render_bank(
        bank.name,
        bank.designs,
        bank.labels,
        precision=precision,
        reports=report,
        realization=realization,
    )


_CONTEXTS = {"feedforward": context, "sourced": _sources.context}
"""The template variables of each feedforward kind."""

REGISTRY = (
    Target("c", CPrinter),
    Generator("feedforward", "c", render, TEMPLATES),
    Generator("sourced", "c", render, TEMPLATES),
    Generator("bank", "c", render_bank_unit, TEMPLATES),
)
