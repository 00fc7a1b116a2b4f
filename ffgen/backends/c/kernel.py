"""Primitives of the C code: the unrolled kernel of one filter, signatures, coefficient blocks.

Shared by a single design, a bank (:mod:`ffgen.backends.c`) and a controller on several inputs
(:mod:`ffgen.backends.c.sources`): one implementation of each.
"""

from __future__ import annotations

from ffgen.backends.banner import banner_lines as _banner_lines
from ffgen.backends.c.build import BUILD_TEMPLATE
from ffgen.backends.coefficients import coefficients, dc_gain
from ffgen.backends.layout import COMMENT_WIDTH, wrap

__all__ = ["TEMPLATES", "signature", "kernel", "design_block", "through_view"]

TEMPLATES = ("c/controller.h.j2", "c/controller.c.j2", BUILD_TEMPLATE)


def signature(ret: str, function: str, params) -> str:
    """``ret function(p, q)``: on one line, or broken after commas within 100 columns.

    Parameters
    ----------
    ret : str
        The return type.
    function : str
        The function's name.
    params : sequence of str
        The parameter declarations.
    """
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


def kernel(
    name: str,
    nb: int,
    na: int,
    realization: str,
    coef,
    zero: str,
    *,
    x: str = "x_desired",
    tag: str = "",
    rest: str = "x0",
    what: str = "desired displacements",
) -> dict:
    """The kernel's C statements of one filter (a single design, a bank, or one input of a
    controller on several inputs).

    ``coef(kind, k)`` is the C expression of a coefficient (kind "b"/"w" numerator, "a"
    denominator, "dc" the DC gain); ``nb`` numerator coefficients, ``na`` denominator taps
    a_1..a_na. ``x`` is the input variable, ``tag`` prefixes the state fields and locals (and
    names the output ``<tag>u``), ``rest`` is the input's value at rest (``x0``, or the zero
    literal for a derivative: reset then leaves that filter at 0), ``what`` names its samples.
    Returns the state fields and the bodies of init, reset (its declarations apart, so
    statements can go before its body) and step.

    Parameters
    ----------
    name : str
        The unit's name (symbol prefix).
    nb, na : int
        Numerator coefficients, and denominator taps a_1..a_na.
    realization : {"direct", "difference"}
        How the step is evaluated.
    coef : callable
        ``coef(kind, k)``: the C expression of a coefficient.
    zero : str
        The zero literal of the arithmetic (``0.0`` or ``0.0f``).
    x : str
        The input variable.
    tag : str
        Prefix of the state fields and locals.
    rest : str
        The input's value at rest.
    what : str
        What the input's samples are, for the comments.
    """
    k_hist = nb - 1
    diff = realization == "difference"
    num = "w" if diff else "b"
    hist = tag + ("nabla" if diff else "x")
    u = tag + "u"
    if not tag:  # a single design: the wording of the one-input core
        hist_doc = (
            "nabla[k] = nabla^k x_{i-1}: differences of the last sample"
            if diff
            else "x[k] = x_{i-1-k}: past desired displacements, newest first"
        )
        u_doc = "u[k] = u_{i-1-k}: past commands, newest first"
    else:
        hist_doc = (
            f"{hist}[k] = nabla^k {x}_{{i-1}}: differences of the last sample of {x}"
            if diff
            else f"{hist}[k] = {x}_{{i-1-k}}: past {what}, newest first"
        )
        u_doc = f"{u}[k]: past outputs of the filter on {x}, newest first"
    fields = []
    if k_hist:
        fields.append({"decl": f"{name}_real {hist}[{k_hist}]", "doc": hist_doc})
    if na:
        fields.append({"decl": f"{name}_real {u}[{na}]", "doc": u_doc})
    # init and reset write the state through the volatile view s (declared by the template):
    # stores of a constant in a row would otherwise become a memset call (no libc)
    init = [f"s->{hist}[{k}] = {zero};" for k in range(k_hist)]
    init += [f"s->{u}[{k}] = {zero};" for k in range(na)]
    moving = rest != zero
    reset_decls = [f"{name}_real {u}0;"] if na and moving else []
    reset = [f"{u}0 = {coef('dc', 0)} * {rest};"] if na and moving else []
    if diff:
        reset += [f"s->{hist}[{k}] = {rest if k == 0 else zero};" for k in range(k_hist)]
    else:
        reset += [f"s->{hist}[{k}] = {rest};" for k in range(k_hist)]
    reset += [f"s->{u}[{k}] = {u + '0' if moving else zero};" for k in range(na)]
    decls = [f"{name}_real {u};"]
    pre, values = [], [x]
    if diff:
        values += [f"{hist}{k}" for k in range(1, nb)]
        if k_hist:
            decls += wrap(", ".join(values[1:]) + ";", f"{name}_real ", " " * 4, 96)
        previous = x
        for k in range(1, nb):
            pre.append(f"{hist}{k} = {previous} - state->{hist}[{k - 1}];")
            previous = f"{hist}{k}"
    else:
        values += [f"state->{hist}[{k - 1}]" for k in range(1, nb)]
    terms = [f"{coef(num, k)} * {v}" for k, v in enumerate(values)]
    terms += [f"{coef('a', k)} * state->{u}[{k - 1}]" for k in range(1, na + 1)]
    total = [f"{u} = {terms[0]}"] + [
        ("    - " if i >= nb else "    + ") + t for i, t in enumerate(terms) if i
    ]
    total[-1] += ";"
    post = []
    if diff:
        post += [f"state->{hist}[{k}] = {values[k]};" for k in range(k_hist)]
    else:
        post += [f"state->{hist}[{k}] = state->{hist}[{k - 1}];" for k in range(k_hist - 1, 0, -1)]
        post += [f"state->{hist}[0] = {x};"] if k_hist else []
    post += [f"state->{u}[{k}] = state->{u}[{k - 1}];" for k in range(na - 1, 0, -1)]
    post += [f"state->{u}[0] = {u};"] if na else []
    return {
        "fields": fields,
        "init": init,
        "reset_decls": reset_decls,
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


def design_block(ff, prefix, printer, realization, label=None, index=None, heading=()) -> dict:
    """Comments, macros and table row of one design (a bank's ``label`` and ``index``, or the
    ``heading`` lines of one input of a controller on several inputs, head its comment).

    Parameters
    ----------
    ff : DiscreteFeedforward
    prefix : str
        Prefix of its macros.
    printer : CPrinter
        Literals and comments in the unit's precision.
    realization : {"direct", "difference"}
    label : str, optional
        A bank's label of the design.
    index : int, optional
        Its index in the bank.
    heading : sequence of str
        Lines that head the comment (one input of a derivative-sourced controller).
    """
    coeffs = coefficients(ff, printer, realization)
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
    if heading:
        intro = [*heading, ""] + intro
    intro = [
        w for line in intro for w in (wrap(line, "", "  ", COMMENT_WIDTH - 3) if line else [""])
    ]
    dc = dc_gain(ff)
    num = coeffs.of("b" if realization == "direct" else "w")
    den = coeffs.of("a")
    exact_dc = _dc_exact_text(ff, printer)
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
        "dc_gain": printer.literal(dc),
        "dc_comment": printer.block(
            f"DC gain B(1)/A(1) (rounded once from its exact value {exact_dc}), for reset"
        ),
        "num_macros": [f"{prefix}_{r['macro']}" for r in num],
        "den_macros": [f"{prefix}_{r['macro']}" for r in den],
        "n_num": len(num),
        "n_den": len(den),
    }


def _dc_exact_text(ff, printer) -> str:
    if ff.b_exact is None:
        return "B(1)/A(1) of the fitted taps"
    import sympy  # already loaded: the design's exact values are SymPy numbers

    value = sympy.Add(*ff.b_exact) / sympy.Add(*ff.a_exact)
    text = str(value) if value.is_Rational else f"{sympy.N(value, 20)}"
    return printer.comment_safe(text if len(text) <= 40 else f"{sympy.N(value, 20)}")


def through_view(lines, view: str = "s") -> list:
    """init/reset statements written through the template's volatile view of the state:
    constant stores in a row would otherwise become a memset call (no libc on the board).

    Parameters
    ----------
    lines : sequence of str
        C statements on ``state->``.
    view : str
        The name of the template's ``volatile *const`` pointer to the state.
    """
    return [line.replace("state->", f"{view}->") for line in lines]
