"""Derivation tables for papers: Table 1 (BDM stencils), a design's coefficient table and the
multi-input table of a controller on x, x', x'' (derivative sources, one row group per input).

Formats: LaTeX (booktabs), Markdown and plain data (JSON-ready dicts). The paper's printed
Table 1 ships as data (:data:`PRINTED_TABLE_1`, transcribed from the extracted text) with
:func:`table1_errata`, which compares every printed cell with the derivation.
"""

from __future__ import annotations

from fractions import Fraction
from functools import reduce
from math import gcd

import sympy as sp

from ffgen.derive.printing import expr_str
from ffgen.derive.stencils import bdm_stencil
from ffgen.errors import StencilError

__all__ = [
    "stencil_table",
    "coefficient_table",
    "sources_table",
    "table1_errata",
    "PRINTED_TABLE_1",
    "format_stencil",
    "format_stencil_weights",
    "parse_range",
]

_DT = sp.Symbol("dt", positive=True)
_LATEX_SYMBOLS = {_DT: r"\Delta t"}
_ORDINAL = {1: "First", 2: "Second", 3: "Third", 4: "Fourth", 5: "Fifth", 6: "Sixth"}

# Table 1 as printed: (derivative, accuracy) -> (integer numerators on x_i, x_{i-1}, ...,
# common denominator of the dt^k factor). Transcribed cell by cell from the paper text; the
# cell (2, 3) prints "104_{i-1}" without its x, read as -104 x_{i-1}.
PRINTED_TABLE_1 = {
    (1, 1): ((1, -1), 1),
    (1, 2): ((3, -4, 1), 2),
    (1, 3): ((11, -18, 9, -2), 6),
    (2, 1): ((1, -2, 1), 1),
    (2, 2): ((2, -5, 4, -1), 1),
    (2, 3): ((32, -104, 114, -56, 11), 12),
    (3, 1): ((1, -3, 3, -1), 2),
    (3, 2): ((5, -18, 24, -14, 3), 2),
    (3, 3): ((17, -71, 118, -98, 41, -7), 4),
    (4, 1): ((1, -4, 6, -4, 1), 1),
    (4, 2): ((3, -14, 26, -24, 11, -2), 1),
    (4, 3): ((35, -186, 411, -484, 321, -114, 17), 6),
}


_PRINT_NOTES = {(2, 3): "the print also drops the x of -104 x_{i-1}"}


def _den(den: int, k: int) -> str:
    return (f"{den} " if den != 1 else "") + f"dt^{k}"


def parse_range(text: str, what: str) -> list[int]:
    """'1-4' -> [1, 2, 3, 4]; '2' -> [2]; '1,3' -> [1, 3].

    Parameters
    ----------
    text : str
        The range: ``"1-4"``, ``"2"`` or ``"1,3"``.
    what : str
        What the numbers are, for the message.
    """
    out = []
    try:
        for part in str(text).split(","):
            lo, _, hi = part.strip().partition("-")
            lo_i, hi_i = int(lo), int(hi) if hi else int(lo)
            if hi_i < lo_i:
                raise ValueError
            out.extend(range(lo_i, hi_i + 1))
    except ValueError:
        raise StencilError(f"{what} must look like 1-4 or 1,2,3, got {text!r}") from None
    if not out or min(out) < 1 or max(out) > 20:
        raise StencilError(f"{what} must lie in 1..20, got {text!r}")
    return sorted(set(out))


def _integer_form(weights) -> tuple[tuple[int, ...], int]:
    """Weights as integer numerators over their least common denominator."""
    fr = [Fraction(int(w.p), int(w.q)) for w in weights]
    den = reduce(lambda x, y: x * y // gcd(x, y), (f.denominator for f in fr), 1)
    return tuple(int(f * den) for f in fr), den


def _x(j: int, latex: bool) -> str:
    if j == 0:
        return "x_{i}" if latex else "x_i"
    return f"x_{{i-{j}}}" if latex else f"x_(i-{j})"


def format_stencil(derivative: int, accuracy: int, latex: bool = False) -> str:
    """One cell: (3 x_i - 4 x_{i-1} + x_{i-2}) / (2 dt).

    Parameters
    ----------
    derivative : int
        The derivative order k.
    accuracy : int
        The BDM accuracy order p.
    latex : bool
        LaTeX instead of plain text.
    """
    return format_stencil_weights(bdm_stencil(derivative, accuracy), latex)


def format_stencil_weights(st, latex: bool = False) -> str:
    """A Stencil as text: integer numerators over their common denominator times dt^k.

    Parameters
    ----------
    st : Stencil
        The stencil.
    latex : bool
        LaTeX instead of plain text.
    """
    derivative = st.derivative
    nums, den = _integer_form(st.weights)
    terms = []
    for j, c in enumerate(nums):
        if c == 0:
            continue
        sign = "-" if c < 0 else "+"
        mag = "" if abs(c) == 1 else f"{abs(c)}"
        terms.append(f"{sign} {mag}{' ' if mag and not latex else ''}{_x(j, latex)}")
    body = " ".join(terms).lstrip("+ ")
    if body.startswith("- "):
        body = "-" + body[2:]
    dt = r"\Delta t" if latex else "dt"
    power = f"^{{{derivative}}}" if latex else f"^{derivative}"
    dt_term = dt + (power if derivative > 1 else "")
    den_text = f"{den} {dt_term}" if den != 1 else dt_term
    if latex:
        return rf"\frac{{{body}}}{{{den_text}}}"
    return f"({body}) / ({den_text})" if den != 1 else f"({body}) / {dt_term}"


def _derivative_label(k: int, latex: bool) -> str:
    if latex:
        return {1: r"$\dot{x}_i$", 2: r"$\ddot{x}_i$", 3: r"$\dddot{x}_i$"}.get(
            k, f"$x_i^{{({k})}}$"
        )
    return {1: "x'_i", 2: "x''_i", 3: "x'''_i"}.get(k, f"x_i^({k})")


def _accuracy_label(p: int) -> str:
    return f"{_ORDINAL.get(p, f'Order-{p}')} order BDM"


def stencil_table(derivatives, accuracies, fmt: str = "markdown"):
    """Table 1 for any ranges of derivative and accuracy orders.

    Parameters
    ----------
    derivatives, accuracies : iterable of int
        The derivative orders (rows) and accuracy orders (columns).
    fmt : {"markdown", "latex", "json"}
        The output format.
    """
    if fmt == "json":
        return [bdm_stencil(k, p).as_dict() for k in derivatives for p in accuracies]
    latex = fmt == "latex"
    header = ["Derivative"] + [_accuracy_label(p) for p in accuracies]
    rows = [
        [_derivative_label(k, latex)]
        + [
            ("$" + format_stencil(k, p, True) + "$") if latex else format_stencil(k, p)
            for p in accuracies
        ]
        for k in derivatives
    ]
    return _render(
        header,
        rows,
        fmt,
        "BDM approximations of derivatives (weights times x_{i-j}, divided by dt^k)",
    )


def coefficient_table(ff, fmt: str = "markdown"):
    """A design's coefficients like Eq. 34: closed form, exact value and double.

    The discrete coefficients are labelled b[k], a[k] (LaTeX: beta_k, alpha_k) so they are not
    confused with the continuous a_k, b_k of the closed forms; for an FIR the paper's letters
    (A, B, C, ... of Eqs. 31 and 34) are given too.

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design.
    fmt : {"markdown", "latex", "json"}
        The output format.
    """
    rows_data = _coefficient_rows(ff)
    if fmt == "json":
        return [
            {
                "coefficient": label,
                "power": k,
                "paper": letter,
                "closed_form": expr_str(c) if c is not None else None,
                "exact": expr_str(e) if e is not None else None,
                "value": v,
            }
            for label, k, letter, c, e, v in rows_data
        ]
    header = ["Coefficient", "Closed form", "Value"]
    rows = _format_rows(rows_data, fmt == "latex")
    title = (
        f"Coefficients of {ff.name} (fs = {ff.fs:g} Hz, method {ff.method}): "
        "G_FF(z) = sum b[k] z^-k / (1 + sum a[k] z^-k)"
    )
    return _render(header, rows, fmt, title)


_INPUT_LATEX = {0: "$x$", 1: r"$\dot{x}$", 2: r"$\ddot{x}$", 3: r"$\dddot{x}$"}


def sources_table(src, fmt: str = "markdown"):
    """The closed forms of a controller on x, x', x'', ... (a SourcedFeedforward).

    One row group per input: the taps b[k] of G_i(z) (ascending powers of z^-1) on that
    input, u = sum_i G_i(z) x^(i); closed forms in the plant's a_k, b_0 and dt.

    Parameters
    ----------
    src : SourcedFeedforward
        The controller.
    fmt : {"markdown", "latex", "json"}
        The output format.
    """
    groups = [
        (k, name, _coefficient_rows(part, letters=False))
        for k, name, part in zip(src.derivatives, src.inputs, src.parts)
    ]
    if fmt == "json":
        return [
            {
                "input": name,
                "derivative": k,
                "coefficient": label,
                "power": power,
                "closed_form": expr_str(c) if c is not None else None,
                "exact": expr_str(e) if e is not None else None,
                "value": v,
            }
            for k, name, rows in groups
            for label, power, _letter, c, e, v in rows
        ]
    latex = fmt == "latex"
    header = ["Input", "Coefficient", "Closed form", "Value"]
    rows, rules = [], []
    for k, name, data in groups:
        if rows:
            rules.append(len(rows))
        for i, row in enumerate(_format_rows(data, latex)):
            label = (_INPUT_LATEX.get(k, f"$x^{{({k})}}$") if latex else name) if i == 0 else ""
            rows.append([label] + row)
    title = (
        f"Coefficients of {src.name} (fs = {src.fs:g} Hz, {src.method}): "
        "u = sum_i G_i(z) x^(i), G_i(z) = sum b[k] z^-k"
    )
    return _render(header, rows, fmt, title, rules)


def _format_rows(rows_data, latex: bool) -> list:
    rows = []
    for label, k, letter, closed, _exact, value in rows_data:
        name = f"{label} ({letter})" if letter else label
        if latex:
            greek = (r"\beta" if label.startswith("b") else r"\alpha") + f"_{{{k}}}"
            name = f"${greek}$" + (f" ({letter})" if letter else "")
            form = (
                "$" + sp.latex(closed, symbol_names=_LATEX_SYMBOLS) + "$"
                if closed is not None
                else "--"
            )
            rows.append([name, form, "$" + sp.latex(sp.Float(value, 10)) + "$"])
        else:
            rows.append([name, expr_str(closed) if closed is not None else "-", repr(value)])
    return rows


def _coefficient_rows(ff, letters: bool = True):
    """(label, power, paper letter, closed form, exact, value) per coefficient; the paper's
    letters A, B, C, ... of an FIR with ``letters``."""
    names = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
    rows = []
    for k, v in enumerate(ff.b):
        letter = names[k] if letters and ff.is_fir and k < len(names) else None
        rows.append(
            (
                f"b[{k}]",
                k,
                letter,
                ff.b_closed[k] if ff.b_closed else None,
                ff.b_exact[k] if ff.b_exact else None,
                v,
            )
        )
    for k, v in enumerate(ff.a[1:], start=1):
        rows.append(
            (
                f"a[{k}]",
                k,
                None,
                ff.a_closed[k] if ff.a_closed else None,
                ff.a_exact[k] if ff.a_exact else None,
                v,
            )
        )
    return rows


def _render(header, rows, fmt, title, rules=()):
    """The table as LaTeX (booktabs; a midrule before each row index in ``rules``) or
    Markdown."""
    if fmt == "latex":
        cols = "l" * len(header)
        lines = [
            r"\begin{table}",
            r"\centering",
            rf"\caption{{{title}}}",
            rf"\begin{{tabular}}{{{cols}}}",
            r"\toprule",
            " & ".join(header) + r" \\",
            r"\midrule",
        ]
        for i, r in enumerate(rows):
            if i in rules:
                lines.append(r"\midrule")
            lines.append(" & ".join(r) + r" \\")
        lines += [r"\bottomrule", r"\end{tabular}", r"\end{table}"]
        return "\n".join(lines) + "\n"
    if fmt == "markdown":
        esc = [[c.replace("|", r"\|") for c in r] for r in rows]
        lines = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in esc]
        return "\n".join(lines) + "\n"
    raise ValueError(f"unknown table format {fmt!r}")


def table1_errata() -> list[dict]:
    """Every cell of the printed Table 1 that disagrees with the derivation.

    Each entry has the derivative and accuracy orders, the printed and the derived cell
    (integer numerators over a common denominator) and a sentence saying what is wrong.
    """
    out = []
    for (k, p), (nums, den) in sorted(PRINTED_TABLE_1.items()):
        right_nums, right_den = _integer_form(bdm_stencil(k, p).weights)
        printed = [Fraction(n, den) for n in nums]
        right = [Fraction(n, right_den) for n in right_nums]
        if printed == right:
            continue
        diffs = []
        if len(printed) != len(right):
            diffs.append(f"{len(printed)} points printed, {len(right)} needed")
        else:
            diffs += [
                f"{_x(j, False)}: printed {n}, derived {r}"
                for j, (n, r) in enumerate(zip(nums, right_nums))
                if n != r
            ]
            if den != right_den:
                diffs.append(f"denominator: printed {_den(den, k)}, derived {_den(right_den, k)}")
        if (k, p) in _PRINT_NOTES:
            diffs.append(_PRINT_NOTES[(k, p)])
        out.append(
            {
                "derivative": k,
                "accuracy": p,
                "printed": {"numerators": list(nums), "denominator": den},
                "derived": {"numerators": list(right_nums), "denominator": right_den},
                "correct": format_stencil(k, p),
                "problem": "; ".join(diffs),
            }
        )
    return out
