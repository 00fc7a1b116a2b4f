"""Standalone C core: ``<name>.h``, ``<name>.c`` (C89 and C99, no libc, no statics) and the
build file ``<name>.mk``.

One kernel, written out by :func:`kernel`, serves a single design and a bank of designs:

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

from ffgen.backends.base import (
    COMMENT_WIDTH,
    Backend,
    c_double,
    c_float,
    coefficients,
    comment_safe,
    dc_gain,
    doxygen,
    plant_symbol,
    render_template,
    resolve_realization,
    rewrap_comments,
    wrap,
)
from ffgen.backends.base import banner_lines as _banner_lines
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.errors import CodegenError
from ffgen.version import __version__

__all__ = ["render", "render_bank", "context", "kernel", "signature", "BACKEND", "TEMPLATES"]

TEMPLATES = ("c/controller.h.j2", "c/controller.c.j2", "c/build.mk.j2")


def signature(ret: str, function: str, params) -> str:
    """``ret function(p, q)``: on one line, or broken after commas within 100 columns."""
    head = f"{ret} {function}("
    one = head + ", ".join(params) + ")"
    if len(one) < COMMENT_WIDTH:
        return one
    lines, line = [], head
    for i, p in enumerate(params):
        piece = p + ("," if i < len(params) - 1 else ")")
        if line.strip() and line != head and len(line) + 1 + len(piece) >= COMMENT_WIDTH:
            lines.append(line)
            line = " " * len(head) + piece
        else:
            line += ("" if line == head or not line.strip() else " ") + piece
    return "\n".join(lines + [line])


def _docs(name: str, bank: bool, reset_doc: str) -> dict:
    """The Doxygen block of every function of the core."""
    state = ("state", "the caller-owned state of one controller instance")
    updated = ("state", "the caller-owned state of one controller instance (updated)")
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
            [state, ("x0", "the rest position (the desired displacement held before the start)")],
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
                ("u", "n commands (may be the same array as x)"),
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
                state,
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


def kernel(name: str, nb: int, na: int, realization: str, coef, zero: str) -> dict:
    """The kernel's C statements (shared by single designs and banks).

    ``coef(kind, k)`` is the C expression of a coefficient (kind "b"/"w" numerator, "a"
    denominator); ``nb`` numerator coefficients, ``na`` denominator taps a_1..a_na.
    Returns the state fields and the bodies of init, reset and step.
    """
    k_hist = nb - 1
    diff = realization == "difference"
    num = "w" if diff else "b"
    hist = "nabla" if diff else "x"
    fields = []
    if k_hist:
        fields.append(
            {
                "decl": f"{name}_real {hist}[{k_hist}]",
                "doc": "nabla[k] = nabla^k x_{i-1}: differences of the last sample"
                if diff
                else "x[k] = x_{i-1-k}: past desired displacements, newest first",
            }
        )
    if na:
        fields.append(
            {"decl": f"{name}_real u[{na}]", "doc": "u[k] = u_{i-1-k}: past commands, newest first"}
        )
    init = [f"state->{hist}[{k}] = {zero};" for k in range(k_hist)]
    init += [f"state->u[{k}] = {zero};" for k in range(na)]
    reset = [f"{name}_real u0 = {coef('dc', 0)} * x0;"] if na else []
    if diff:
        reset += [f"state->nabla[{k}] = {'x0' if k == 0 else zero};" for k in range(k_hist)]
    else:
        reset += [f"state->x[{k}] = x0;" for k in range(k_hist)]
    reset += [f"state->u[{k}] = u0;" for k in range(na)]
    decls = [f"{name}_real u;"]
    pre, values = [], ["x_desired"]
    if diff:
        values += [f"nabla{k}" for k in range(1, nb)]
        if k_hist:
            decls += wrap(", ".join(values[1:]) + ";", f"{name}_real ", " " * 4, 96)
        previous = "x_desired"
        for k in range(1, nb):
            pre.append(f"nabla{k} = {previous} - state->nabla[{k - 1}];")
            previous = f"nabla{k}"
    else:
        values += [f"state->x[{k - 1}]" for k in range(1, nb)]
    terms = [f"{coef(num, k)} * {v}" for k, v in enumerate(values)]
    terms += [f"{coef('a', k)} * state->u[{k - 1}]" for k in range(1, na + 1)]
    total = [f"u = {terms[0]}"] + [
        ("    - " if i >= nb else "    + ") + t for i, t in enumerate(terms) if i
    ]
    total[-1] += ";"
    post = []
    if diff:
        post += [f"state->nabla[{k}] = {values[k]};" for k in range(k_hist)]
    else:
        post += [f"state->x[{k}] = state->x[{k - 1}];" for k in range(k_hist - 1, 0, -1)]
        post += ["state->x[0] = x_desired;"] if k_hist else []
    post += [f"state->u[{k}] = state->u[{k - 1}];" for k in range(na - 1, 0, -1)]
    post += ["state->u[0] = u;"] if na else []
    return {
        "fields": fields,
        "init": init,
        "reset": reset,
        "decls": decls,
        "pre": pre,
        "sum": total,
        "post": post,
    }


def _row_comment(row: dict, fitted_note: str) -> list[str]:
    label = row["label"]
    lines = []
    if row["closed"]:
        lines += wrap(row["closed"], f"/* {label} = ", " *" + " " * (len(label) + 4))
    if row["exact"]:
        exact_prefix = " *" + " " * (len(label) + 2) + "= "
        lines += wrap(
            row["exact"],
            f"/* {label} = " if not lines else exact_prefix,
            " *" + " " * (len(label) + 4),
        )
    if not lines:
        lines = [f"/* {label}: {fitted_note}"]
    return lines + [" */"]


def _design_block(ff, prefix, literal, realization, label=None, index=None) -> dict:
    """Comments, macros and table row of one design."""
    coeffs = coefficients(ff, literal, realization)
    fitted = (
        "a fitted value (no closed form)"
        if realization == "direct"
        else "from the fitted taps in exact arithmetic, rounded once (no closed form)"
    )
    rows = [dict(r, comment=_row_comment(r, fitted)) for r in coeffs.rows]
    if realization == "direct":
        intro = [
            "Taps b[k], a[k] in ascending powers of z^-1, each rounded once from its "
            "exact value (a ratio of long integers is shown by its first 40 digits)."
        ]
    else:
        intro = [
            "Weights w[k] of B(z^-1) = sum_k w[k] nabla^k, nabla = 1 - z^-1 (backward "
            "difference): w[k] = (-1)^k sum_{n>=k} C(n, k) b[n], w[0] = B(1), each "
            "rounded once from its exact value (a ratio of long integers is shown by its "
            "first 40 digits)"
            + ("; taps a[k] in ascending powers of z^-1." if len(ff.a) > 1 else ".")
        ]
    if label is not None:
        intro = [
            f"Design {label} (index {index}): {ff.name}",
            *_banner_lines(ff, "c/controller.c.j2")[2:],
            "",
        ] + intro
    intro = [
        w for line in intro for w in (wrap(line, "", "  ", COMMENT_WIDTH - 3) if line else [""])
    ]
    dc = dc_gain(ff)
    num = coeffs.of("b" if realization == "direct" else "w")
    den = coeffs.of("a")
    exact_dc = _dc_exact_text(ff)
    return {
        "prefix": prefix,
        "label": label,
        "rows": rows,
        "intro": intro,
        "table": [],
        "symbols": [w for line in coeffs.symbols for w in wrap(line, "", "      ", 96)],
        "definitions": [
            w for n, t in coeffs.definitions for w in wrap(t, f"{n} = ", " " * (len(n) + 5), 96)
        ],
        "dc_gain": literal(dc),
        "dc_comment": _block_comment(
            f"DC gain B(1)/A(1) (rounded once from its exact value {exact_dc}), for reset"
        ),
        "num_macros": [f"{prefix}_{r['macro']}" for r in num],
        "den_macros": [f"{prefix}_{r['macro']}" for r in den],
        "n_num": len(num),
        "n_den": len(den),
    }


def _block_comment(text: str) -> list[str]:
    """``/* text */`` on one line when it fits, else wrapped with `` */`` on its own line."""
    if len(text) + 6 <= COMMENT_WIDTH:
        return [f"/* {text} */"]
    return wrap(text, "/* ", " * ") + [" */"]


def _dc_exact_text(ff) -> str:
    if ff.b_exact is None:
        return "B(1)/A(1) of the fitted taps"
    import sympy  # already loaded: the design's exact values are SymPy numbers

    value = sympy.Add(*ff.b_exact) / sympy.Add(*ff.a_exact)
    text = str(value) if value.is_Rational else f"{sympy.N(value, 20)}"
    return comment_safe(text if len(text) <= 40 else f"{sympy.N(value, 20)}")


def _wrap_indented(line: str, width: int) -> list[str]:
    """A line wrapped within ``width``, continuation lines indented two more spaces."""
    if not line.strip():
        return [""]
    if len(line) <= width:  # as it is: the report aligns its columns
        return [line]
    indent = line[: len(line) - len(line.lstrip())]
    return wrap(line.strip(), indent, indent + "  ", width)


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
    """Everything the C templates print for one design, formatted here (templates loop)."""
    report, realization = resolve_realization(ff, precision, report, realization)
    name = check_name(ff.name)
    return _unit_context(name, [ff], [report], precision, realization, bank=False, banner_for=ff)


def _unit_context(
    name, designs, reports, precision, realization, *, bank, labels=(), banner_for=None
) -> dict:
    NAME = macro_prefix(name)
    literal = c_double if precision == "double" else c_float
    zero = literal(0.0)
    if bank:
        blocks = [
            _design_block(
                ff, f"{NAME}_{macro_prefix(lab)}", literal, realization, label=lab, index=i
            )
            for i, (ff, lab) in enumerate(zip(designs, labels))
        ]
    else:
        blocks = [_design_block(designs[0], NAME, literal, realization)]
    nb = max(b["n_num"] for b in blocks)
    na = max(b["n_den"] for b in blocks)
    num = "b" if realization == "direct" else "w"
    if bank:
        for b in blocks:  # zero padding: a zero term adds exactly 0
            rows = [b["num_macros"] + [zero] * (nb - b["n_num"])]
            if na:
                rows.append(b["den_macros"] + [zero] * (na - b["n_den"]))
            b["table"] = [line for r in rows for line in wrap(", ".join(r) + " },", "{ ", "  ", 92)]
            if na:  # the DC gain is for reset's u history
                b["table"].append(f"{b['prefix']}_DC_GAIN")
            else:
                b["table"][-1] = b["table"][-1][:-1]

        def coef(kind, k):
            if kind == "dc":
                return f"{name}_designs[state->design].dc_gain"
            return f"c->a[{k - 1}]" if kind == "a" else f"c->{kind}[{k}]"
    else:

        def coef(kind, k):
            return f"{NAME}_DC_GAIN" if kind == "dc" else f"{NAME}_{kind.upper()}{k}"

    kern = kernel(name, nb, na, realization, coef, zero)
    fields = list(kern["fields"])
    init, reset = list(kern["init"]), list(kern["reset"])
    decls = list(kern["decls"])
    if bank:
        fields.append(
            {
                "decl": "unsigned int design",
                "doc": f"the selected design: set by {name}_select, 0 by init",
            }
        )
        init.append("state->design = 0;")
        decls.insert(0, f"const {name}_coeffs *c = &{name}_designs[state->design];")
    if not fields:
        fields = [
            {"decl": f"{name}_real unused", "doc": "a pure gain has no history; C needs one member"}
        ]
        init, reset = [f"state->unused = {zero};"], ["state->unused = x0;"]
        kern["post"] = ["(void)state;"]
    if banner_for is not None:
        banner = _banner_lines(banner_for, TEMPLATES[0])
        banner_c = _banner_lines(banner_for, TEMPLATES[1])
        report_blocks = [reports[0].lines(precision, realization)]
    else:
        head = [
            f"Bank {name}: " + ", ".join(f"{lab} = {ff.name}" for lab, ff in zip(labels, designs)),
            f"Sampling: fs = {designs[0].fs:g} Hz (dt = {designs[0].dt!r} s)",
        ]
        banner = [
            f"Generated by ffgen {__version__} from template {TEMPLATES[0]}; do not edit.",
            *head,
        ]
        banner_c = [banner[0].replace(TEMPLATES[0], TEMPLATES[1]), *head]
        report_blocks = [
            [f"Design {lab} ({ff.name}):"] + r.lines(precision, realization)
            for lab, ff, r in zip(labels, designs, reports)
        ]

    def comment(lines):
        return [w for line in lines for w in _wrap_indented(comment_safe(line), 97)]

    table_fields = [f"{name}_real {num}[{nb}]"] + (
        [f"{name}_real a[{na}]", f"{name}_real dc_gain"] if na else []
    )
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
        "banner": comment(banner),
        "banner_c": comment(banner_c),
        "reports": [comment(block) for block in report_blocks],
        "summary": _summary(name, realization, bank),
        "nb": nb,
        "na": na,
        "fs": c_double(designs[0].fs),
        "dt": c_double(designs[0].dt),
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
        "init_body": init,
        "reset_body": reset,
        "reset_doc": reset_doc,
        "step_decls": decls,
        "step_pre": kern["pre"],
        "step_sum": kern["sum"],
        "step_post": kern["post"],
    }


def _files(ctx) -> dict:
    header, source, build = TEMPLATES
    name = ctx["name"]
    return {
        f"{name}.h": render_template(header, **ctx),
        f"{name}.c": render_template(source, **ctx),
        f"{name}.mk": rewrap_comments(
            render_template(
                build,
                name=name,
                banner=[line.replace(TEMPLATES[0], build) for line in ctx["banner"]],
            )
        ),
    }


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict:
    """``{"<name>.h": text, "<name>.c": text, "<name>.mk": text}`` for a DiscreteFeedforward.

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; ``ff.name`` must be a C identifier (see :func:`naming.check_name`).
    precision : {"double", "float"}
        Type of ``<name>_real``. This function does not refuse float; ``generate`` does.
    report : PrecisionReport, optional
        Printed in the header; computed with default assumptions when omitted.
    realization : {"direct", "difference"}, optional
        How the step is evaluated; by default the report's choice for ``precision``.
    """
    return _files(context(ff, precision, report, realization))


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
    reports : sequence of PrecisionReport, optional
        One per design (computed when omitted).
    realization : {"direct", "difference"}, optional
        One for the whole bank; by default "difference" when any design's report asks for it.
    """
    name = check_name(name)
    designs, labels = list(designs), [str(label) for label in labels]
    if not designs or len(designs) != len(labels):
        raise CodegenError("a bank needs one label per design and at least one design")
    for label in labels:
        check_name(label)
    upper = [macro_prefix(label) for label in labels]
    if len(set(upper)) != len(upper):
        raise CodegenError("bank labels must differ (upper-cased): " + ", ".join(labels))
    if len({ff.fs for ff in designs}) != 1:
        raise CodegenError("the designs of a bank must share one sampling rate")
    resolved = [
        resolve_realization(ff, precision, r, realization)
        for ff, r in zip(designs, reports or [None] * len(designs))
    ]
    reports = [r for r, _ in resolved]
    if realization is None:
        realization = "difference" if any(x == "difference" for _, x in resolved) else "direct"
    ctx = _unit_context(name, designs, reports, precision, realization, bank=True, labels=labels)
    return _files(ctx)


BACKEND = Backend(name="c", render=render, templates=TEMPLATES, accepts=("realization",))

_ = plant_symbol  # re-exported name used by the templates' documentation
