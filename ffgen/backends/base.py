"""What every backend shares: the protocol, the Jinja2 environment and the formatting.

A backend (one package under ``ffgen/backends/``) is a :class:`Backend`: a target name, the
templates it renders, the targets whose files its own include, and a ``render`` function
``render(ff, *, precision, report) -> {file name: text}`` that formats every number and
expression here, in Python, and leaves the templates only loops and conditionals.

Templates live in the top-level ``templates/<target>/`` folder of the repository; the wheel
ships the same folder as ``ffgen/templates`` (see :func:`template_root`). The
environment is strict (StrictUndefined) and whitespace-tidy; templates hold only loops and
conditionals, every number or expression is formatted here in Python (SymPy printers).
"""

from __future__ import annotations

import re
from collections.abc import Callable
from dataclasses import dataclass
from fractions import Fraction
from functools import cache
from math import comb
from pathlib import Path

import jinja2
import sympy

from ffgen.analysis.precision import REALIZATIONS, difference_weights, precision_report
from ffgen.backends.inputs import part_reports, source_inputs
from ffgen.derive.exact import to_float
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.derive.sources import SourcedFeedforward
from ffgen.errors import CodegenError
from ffgen.version import __version__

__all__ = [
    "Backend",
    "PRECISIONS",
    "REALIZATIONS",
    "check_precision",
    "check_realization",
    "resolve_realization",
    "template_root",
    "environment",
    "render_template",
    "banner_lines",
    "comment_lines",
    "comment_safe",
    "c_double",
    "c_float",
    "wrap",
    "math_text",
    "plant_symbol",
    "doxygen",
    "rewrap_comments",
    "Coefficients",
    "coefficients",
    "numerator_values",
    "coefficient_rows",
    "dc_gain",
    "exact_symbol_lines",
    "matlab_context",
    "COMMENT_WIDTH",
]

PRECISIONS = ("double", "float")
"""Arithmetic of the emitted code (the type of ``<name>_real``)."""


@dataclass(frozen=True)
class Backend:
    """One code-generation target.

    Attributes
    ----------
    name : str
        The target's name on the command line (``--target NAME``).
    render : callable
        ``render(ff, *, precision="double", report=None) -> {file name: text}`` for a
        :class:`~ffgen.derive.feedforward.DiscreteFeedforward` or a
        :class:`~ffgen.derive.sources.SourcedFeedforward` (one controller, one input per
        derivative: see :func:`source_inputs`); ``report`` is the design's
        :class:`~ffgen.analysis.precision.PrecisionReport`, computed once for all targets
        (for a SourcedFeedforward only its default realization is used: the backends print
        the report of each input's part, :func:`part_reports`).
    templates : tuple of str
        The templates it renders, relative to the templates folder.
    requires : tuple of str
        Targets whose files this target's files include (generated with it).
    accepts : tuple of str
        Further keywords ``render`` takes, passed by ``ffgen.backends.generate`` when given:
        ``"realization"`` (``"direct"`` or ``"difference"``, see
        :data:`ffgen.analysis.precision.REALIZATIONS`; None: the report's default).
    binary : bool
        Whether its output is bytes built by a compiler (the FMU): not reproducible across
        toolchains, so it is not kept in the repository's generated/ folder.
    """

    name: str
    render: Callable[..., dict]
    templates: tuple[str, ...]
    requires: tuple[str, ...] = ()
    accepts: tuple[str, ...] = ()
    binary: bool = False


def check_precision(precision: str) -> str:
    """Return ``precision`` if it is one of :data:`PRECISIONS`, else raise CodegenError."""
    if precision not in PRECISIONS:
        raise CodegenError(f"unknown precision {precision!r}; choose double or float")
    return precision


def check_realization(realization: str) -> str:
    """Return ``realization`` if it is one of :data:`REALIZATIONS`, else raise CodegenError."""
    if realization not in REALIZATIONS:
        raise CodegenError(f"unknown realization {realization!r}; choose direct or difference")
    return realization


def resolve_realization(ff, precision: str, report=None, realization=None, options=None):
    """``(report, realization)``: the precision report (computed when not given) and the
    realization (the report's default for ``precision`` when None).

    For a :class:`~ffgen.derive.sources.SourcedFeedforward` without a report, the report is
    None and the default is "difference" when any input's part asks for it (one realization
    for the whole controller, as for a bank)."""
    check_precision(precision)
    if isinstance(ff, SourcedFeedforward) and report is None:
        if realization is None:
            wanted = [r.default_realization(precision) for r in part_reports(ff, options)]
            realization = "difference" if "difference" in wanted else "direct"
        return None, check_realization(realization)
    report = report if report is not None else precision_report(ff, options)
    realization = realization if realization is not None else report.default_realization(precision)
    return report, check_realization(realization)


def template_root() -> Path:
    """The templates folder: ``ffgen/templates`` in a wheel, ``templates/`` in a checkout."""
    package = Path(__file__).resolve().parents[1]
    installed, checkout = package / "templates", package.parent / "templates"
    if installed.is_dir():
        return installed
    if checkout.is_dir() and (package.parent / "pyproject.toml").is_file():
        return checkout
    raise RuntimeError(f"ffgen's templates are missing (looked in {installed} and {checkout})")


@cache
def environment():
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_root())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render_template(path: str, **context) -> str:
    """Render ``templates/<path>`` (e.g. ``"c/controller.c.j2"``) with the given context."""
    return environment().get_template(path).render(**context)


def banner_lines(ff, template: str) -> list[str]:
    """The 'generated, do not edit' banner: version, design, template; no timestamp."""
    plant = ff.plant.describe() if ff.plant is not None else "(no plant)"
    method = ff.method + (f", accuracy {ff.accuracy}" if ff.accuracy else "")
    if getattr(ff, "discretization", None):
        method += f", proper parts by {ff.discretization}"
    lines = [
        f"Generated by ffgen {__version__} from template {template}; do not edit.",
        f"Design: {ff.name}",
        f"Plant: {plant}",
        f"Sampling: fs = {ff.fs:g} Hz (dt = {ff.dt!r} s); method: {method}",
    ]
    if isinstance(ff, SourcedFeedforward):
        lines.append(
            "Inputs: "
            + ", ".join(i.text for i in source_inputs(ff))
            + " (derivatives from the integrator)"
        )
    return lines


def c_double(value) -> str:
    """A double literal that round-trips exactly (17 significant digits)."""
    x = float(value)
    text = repr(x)
    if "e" not in text and "." not in text and "inf" not in text and "nan" not in text:
        text += ".0"
    return text


def c_float(value) -> str:
    """A float literal (9 significant digits, 'f' suffix)."""
    text = f"{float(value):.9g}"
    if "e" not in text and "." not in text:
        text += ".0"
    return text + "f"


def comment_safe(text: str) -> str:
    """Text that cannot end or nest a C comment."""
    return str(text).replace("*/", "* /").replace("/*", "/ *")


def comment_lines(ff, template: str) -> list[str]:
    """The banner, safe inside a C block comment and on MATLAB '%' comment lines."""
    return [" ".join(comment_safe(line).split()) for line in banner_lines(ff, template)]


def matlab_context(ff, precision: str, template: str) -> dict:
    """Template variables shared by the MEX gateway and the S-function.

    The design name passes :func:`ffgen.derive.naming.check_name` (a C identifier, no
    keyword, no leading underscore, at most 48 characters), so ``<name>_mex`` and
    ``<name>_sfun`` are valid MATLAB function names (a letter first, at most 63 characters).
    """
    name = check_name(ff.name)
    check_precision(precision)
    return {
        "name": name,
        "NAME": macro_prefix(name),
        "precision": precision,
        "banner": comment_lines(ff, template),
    }


def matlab_files(ff, ctx: dict, suffix: str, source_template: str, build_template: str) -> dict:
    """``<name>_<suffix>.c`` and its MATLAB build script ``build_<name>_<suffix>.m`` (compiling
    it with the C core ``<name>.c``): the files of the MEX gateway and of the S-function."""
    name = ctx["name"]
    build = dict(
        ctx, banner=comment_lines(ff, build_template), sources=[f"{name}_{suffix}.c", f"{name}.c"]
    )
    return {
        f"{name}_{suffix}.c": rewrap_comments(render_template(source_template, **ctx)),
        f"build_{name}_{suffix}.m": rewrap_comments(render_template(build_template, **build)),
    }


# -- closed forms and exact values as an engineer reads them -----------------------------------

COMMENT_WIDTH = 100
"""Generated lines stay within 100 columns (comments are wrapped)."""

_PLANT_SYMBOL = re.compile(r"([ab])_(\d+)\Z")


def plant_symbol(name: str) -> str:
    """The comment name of a design symbol: ``a_k`` (coefficient of s^k in the plant's D(s))
    is ``d_k``, ``b_k`` (of N(s)) is ``n_k``, so they never read like the taps b[k], a[k]."""
    m = _PLANT_SYMBOL.match(str(name))
    if not m:
        return str(name)
    return ("d_" if m.group(1) == "a" else "n_") + m.group(2)


def _renamed(expr):
    expr = sympy.sympify(expr)
    return expr.xreplace(
        {
            s: sympy.Symbol(plant_symbol(s.name), **s.assumptions0)
            for s in expr.free_symbols
            if plant_symbol(s.name) != s.name
        }
    )


def math_text(expr) -> str:
    """An expression as mathematics: ``3*d_3/(2*n_0*dt^3)`` (SymPy's str with ^, plant
    symbols renamed by :func:`plant_symbol`), safe inside a C comment."""
    return comment_safe(str(_renamed(expr)).replace("**", "^"))


def wrap(text: str, first: str, rest: str, width: int = COMMENT_WIDTH) -> list[str]:
    """``text`` wrapped at spaces into lines of at most ``width`` columns (when its words
    allow): the first line starts with ``first``, the others with ``rest``."""
    words, lines, line = str(text).split(), [], first
    for word in words:
        if line not in (first, rest) and len(line) + 1 + len(word) > width:
            lines.append(line)
            line = rest
        line += ("" if line in (first, rest) else " ") + word
    lines.append(line)
    return lines


_COMMENT_LINE = re.compile(r"(\s*(?:\*|%|#)\s+)(.*)")


def rewrap_comments(text: str, width: int = COMMENT_WIDTH) -> str:
    """Comment lines (`` * ...``, ``% ...``, ``# ...``) longer than ``width`` broken at spaces,
    the continuation aligned with the text (long design names lengthen template lines)."""
    out = []
    for line in text.split("\n"):
        m = _COMMENT_LINE.match(line)
        if len(line) <= width or not m or " " not in m.group(2):
            out.append(line)
            continue
        out += wrap(m.group(2), m.group(1), m.group(1), width)
    return "\n".join(out)


def doxygen(brief: str, params=(), returns: str | None = None, indent: str = "") -> str:
    """A Doxygen block ``/** @brief ... @param ... @return ... */`` wrapped at 100 columns."""
    lines = [indent + "/**"]
    lines += wrap(brief, indent + " * @brief ", indent + " *        ")
    for pname, text in params:
        lines += wrap(text, f"{indent} * @param {pname} ", indent + " *        ")
    if returns:
        lines += wrap(returns, indent + " * @return ", indent + " *        ")
    return "\n".join(lines + [indent + " */"])


def _common_sums(exprs):
    """Common subexpressions an engineer would name: sums and exponentials that occur two
    or more times in ``exprs`` (``r_1 = n_0 dt^3 + 2 n_1 dt^2 + ...``, ``r_2 = exp(dt p_1)``).

    Returns ``([(r_k, definition)], expressions in terms of r_k)``; a definition uses the
    smaller ones.
    """
    counts = {}
    for x in exprs:
        for e in sympy.preorder_traversal(x):
            if (e.is_Add or isinstance(e, sympy.exp)) and e is not x:
                counts[e] = counts.get(e, 0) + 1
    candidates = sorted(
        (e for e, n in counts.items() if n >= 2),
        key=lambda e: (sympy.count_ops(e), sympy.default_sort_key(e)),
    )
    names = [sympy.Symbol(f"r_{k}") for k in range(1, len(candidates) + 1)]
    defs = [e.xreplace(dict(zip(candidates[:k], names[:k]))) for k, e in enumerate(candidates)]
    table = dict(zip(candidates, names))
    return list(zip(names, defs)), [x.xreplace(table) for x in exprs]


def _exact_text(value) -> str:
    """An exact value: ``p/q = 25 digits`` (rationals longer than 60 characters as their
    first 40 digits only)."""
    value = sympy.sympify(value)
    if value.is_Integer:
        return str(value)
    if value.is_Float:
        return str(sympy.N(value, 25))
    text = str(value).replace("**", "^")
    if value.is_Rational and len(text) > 60:  # a ratio of long integers: its 40 digits
        return str(sympy.N(value, 40))
    return comment_safe(f"{text} = {sympy.N(value, 25)}")


@dataclass(frozen=True)
class Coefficients:
    """The coefficients a realization multiplies by, for comments and literals.

    ``rows``: one dict per coefficient (kind "b", "w" or "a", index, label like ``b[2]``,
    macro suffix like ``B2``, literal, closed form text or None, exact text or None);
    ``definitions``: ``(r_k, text)`` of the common subexpressions the closed forms use;
    ``symbols``: ``d_0 = ...`` lines of the model values they are evaluated at.
    """

    realization: str
    rows: tuple
    definitions: tuple
    symbols: tuple

    def of(self, kind: str) -> list:
        return [r for r in self.rows if r["kind"] == kind]


def numerator_values(ff, realization: str):
    """(floats, exact values or None, closed forms or None) of the numerator coefficients the
    realization multiplies by: the taps b_k, or the weights w_k of B in powers of nabla."""
    if realization == "direct":
        return tuple(ff.b), ff.b_exact, ff.b_closed
    exact = closed = None
    if ff.b_exact is not None:
        exact = tuple(
            sympy.sympify(w) if sympy.sympify(w).is_Rational else sympy.together(w)
            for w in difference_weights(list(ff.b_exact))
        )
        floats = tuple(to_float(w) for w in exact)
    else:  # a fitted design is its floats: their weights, rounded once from exact arithmetic
        floats = tuple(float(w) for w in difference_weights([Fraction(v) for v in ff.b]))
    if ff.b_closed is not None:
        closed = tuple(_combine(t) for t in _weight_terms(ff.b_closed))
    return floats, exact, closed


def _weight_terms(b):
    n = len(b)
    return [[((-1) ** k * comb(j, k), b[j]) for j in range(k, n)] for k in range(n)]


def _combine(terms):
    """sum c * expr, tidy: over a shared denominator when the expressions have one."""
    parts = [sympy.fraction(sympy.sympify(e)) for _, e in terms]
    dens = {d for _, d in parts}
    if len(dens) == 1:
        (den,) = dens
        return sympy.expand(sum(c * n for (c, _), (n, _) in zip(terms, parts))) / den
    return sympy.expand(sum(c * e for c, e in terms))


def coefficients(ff, literal, realization: str = "direct") -> Coefficients:
    """The rows of :class:`Coefficients` of a design in a realization (literals by
    ``literal``, e.g. :func:`c_double`)."""
    check_realization(realization)
    floats, exact, closed = numerator_values(ff, realization)
    kind = "b" if realization == "direct" else "w"
    groups = [(kind, floats, closed, exact, 0), ("a", ff.a, ff.a_closed, ff.a_exact, 1)]
    flat = [e for _, v, c, _, start in groups if c is not None for e in c[start:]]
    definitions, reduced = _common_sums([sympy.sympify(e) for e in flat])
    reduced = iter(reduced)
    rows = []
    for kind_, values, closed_, exact_, start in groups:
        for k in range(start, len(values)):
            rows.append(
                {
                    "kind": kind_,
                    "index": k,
                    "label": f"{kind_}[{k}]",
                    "macro": f"{kind_.upper()}{k}",
                    "literal": literal(values[k]),
                    "closed": math_text(next(reduced)) if closed_ is not None else None,
                    "exact": _exact_text(exact_[k]) if exact_ is not None else None,
                }
            )
    return Coefficients(
        realization,
        tuple(rows),
        tuple((str(n), math_text(d)) for n, d in definitions),
        tuple(exact_symbol_lines(ff)),
    )


def coefficient_rows(ff, literal) -> list[dict]:
    """One row per tap of the direct form (see :func:`coefficients`)."""
    return list(coefficients(ff, literal, "direct").rows)


def exact_symbol_lines(ff) -> list[str]:
    """``d_0 = 16095370`` lines of the model values the closed forms are evaluated at."""
    return [f"{comment_safe(plant_symbol(k))} = {_exact_text(v)}" for k, v in ff.symbols]


def dc_gain(ff) -> float:
    """B(1)/A(1), from the exact values when the design has them (rounded once)."""
    if ff.b_exact is not None and ff.a_exact is not None:
        return float(sympy.N(sympy.Add(*ff.b_exact) / sympy.Add(*ff.a_exact), 40))
    return float(sum(map(Fraction, ff.b)) / sum(map(Fraction, ff.a)))
