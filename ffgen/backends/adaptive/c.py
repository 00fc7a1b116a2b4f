"""The C of an adaptive feedforward: ``<name>.h`` / ``<name>.c`` (double, no library calls).

The numbers are macros (scalars) and ``static const`` tables (read-only data: nothing
writable, so the code stays reentrant); the step loops over the small dimensions in the order
of :meth:`ffgen.analysis.adaptive_step.AdaptiveRunner.step`; shifts of the histories are written
out, since a copy loop may be compiled into a ``memmove`` call.
"""

from __future__ import annotations

from ffgen.analysis import adaptive_step
from ffgen.backends.adaptive.python import argument_names
from ffgen.backends.banner import banner_lines
from ffgen.backends.c.build import BUILD_TEMPLATE, build_file
from ffgen.backends.c.kernel import through_view
from ffgen.backends.c.printer import CPrinter, c_double
from ffgen.backends.guard import REG_LIMIT, CGuard, input_limits, status_doc
from ffgen.backends.layout import rewrap_comments, wrap
from ffgen.backends.matlab import MatlabPrinter
from ffgen.backends.templating import render_template
from ffgen.derive.naming import macro_prefix
from ffgen.version import __version__

__all__ = ["render_c", "render_build", "c_signature", "TEMPLATES"]

TEMPLATES = ("c/adaptive.h.j2", "c/adaptive.c.j2")

_INPUT_DOCS = {
    "x": "the desired displacement of this sample",
    "x_d1": "its first derivative (from the integrator)",
    "x_d2": "its second derivative (from the integrator)",
    "xm": "the displacement measured at this sample (before its command is sent)",
}


def c_signature(adf) -> tuple[list, str, str, str]:
    """``(arguments, step parameters, process parameters, process call)`` of the C API.

    Parameters
    ----------
    adf : AdaptiveFeedforward
        The adaptive design (its tuning included).
    """
    args = argument_names(adf)
    step = _params([f"double {a}" for a in args])
    process = _params([f"const double *{a}" for a in args] + ["double *u", "size_t n"])
    call = ", ".join(f"{a}[i]" for a in args)
    return args, step, process, call


def _params(params: list) -> str:
    """Parameters after ``state,``: on continuation lines indented by 4, within 100 columns."""
    lines, line = [], "   "
    for p in params:
        if len(line) + len(p) + 2 > 100:
            lines.append(line + ",")
            line = "   "
        line += (" " if line == "   " else ", ") + p
    return "\n".join(lines + [line])


def _rows(values) -> list[str]:
    """Literals, four per line, each followed by a comma."""
    items = [c_double(v) for v in values]
    return [", ".join(items[i : i + 4]) + "," for i in range(0, len(items), 4)]


def _table(name, ctype, values, doc) -> dict:
    return {
        "name": name,
        "type": ctype,
        "dims": f"[{len(values)}]",
        "doc": doc,
        "lines": _rows(values) if ctype == "double" else [", ".join(str(v) for v in values) + ","],
    }


def _matrix(name, rows, width, doc) -> dict:
    lines = []
    for row in rows:
        padded = list(row) + [0.0] * (width - len(row))
        body = _rows(padded)
        lines += ["{"] + ["    " + line for line in body] + ["},"]
    return {
        "name": name,
        "type": "double",
        "dims": f"[{len(rows)}][{width}]",
        "doc": doc,
        "lines": lines,
    }


def _tables(adf) -> list[dict]:
    m = len(adf.orders)
    tables = [
        _table("THETA0", "double", adf.theta0, "design coefficients a_k / b_0 (theta at reset)"),
        _table("SCALE", "double", adf.scale, "scale_k = |theta0_k|: theta_k = rel_k scale_k"),
        _table("LOWER", "double", adf.lower, "lower bounds of rel_k"),
        _table("UPPER", "double", adf.upper, "upper bounds of rel_k"),
        _table("ADAPTED", "int", adf.adapted, "indices of the adapted terms"),
        _matrix(
            "FF_DIRECT",
            adf.ff_direct,
            adf.given + 1,
            "per term: weights on the inputs (the lead's Taylor shift)",
        ),
        _matrix(
            "FF_WEIGHTS",
            adf.ff_weights,
            len(adf.ff_weights[0]),
            "per term: weights on the history of the highest input (dt included)",
        ),
        _table(
            "FILTER_A",
            "double",
            adf.filter_a,
            "F = FILTER_A(1) / FILTER_A(z^-1), ascending powers of z^-1",
        ),
    ]
    if m > 1:
        depth = max(len(w) for w in adf.reg_weights)
        tables.append(
            _matrix(
                "REG_WEIGHTS",
                adf.reg_weights,
                depth,
                "per term k >= 1: BDM weights on F(x_m)_i, F(x_m)_i-1, ...",
            )
        )
        tables.append(
            _table(
                "REG_LEN",
                "int",
                [len(w) for w in adf.reg_weights],
                "the number of weights of each REG_WEIGHTS row",
            )
        )
    return tables


def _fields(NAME: str, top: str) -> list[dict]:
    """The members of the state with their ``/**<`` docs (wrapped by the C printer)."""
    printer = CPrinter()
    members = [
        (f"double rel[{NAME}_N_TERMS]", "theta_k / scale_k (1 at the design), per term"),
        (
            f"double P[{NAME}_N_ADAPT][{NAME}_N_ADAPT]",
            "covariance of the normalized RLS over the adapted terms (unused by the gradient law)",
        ),
        (f"double hx[{NAME}_N_HX]", f"{top}_i, {top}_i-1, ... (newest first)"),
        (f"double xf[{NAME}_N_FILTER]", "past outputs of F on x_m, newest first"),
        (
            f"double uf[{NAME}_N_FILTER]",
            "past outputs of F on u, newest first (uf[0] = F(u)_i-1 in the step)",
        ),
        (
            f"double hxf[{NAME}_N_HXF]",
            "F(x_m)_i, F(x_m)_i-1, ... for the regressors (newest first)",
        ),
        ("unsigned long count", "samples seen, up to WARMUP"),
        ("unsigned long updates", "updates made since the last reset (wraps around)"),
        ("unsigned long clipped", "commands clipped since the last reset (wraps around)"),
        ("int frozen", "nonzero: no adaptation"),
    ]
    return [{"lines": printer.member(decl, doc)} for decl, doc in members]


def render_c(adf) -> dict:
    """``{"<name>.h": text, "<name>.c": text}`` of an AdaptiveFeedforward (double).

    Parameters
    ----------
    adf : AdaptiveFeedforward
        The adaptive design (its tuning included).
    """
    name = adf.name
    args, step_sig, process_sig, process_call = c_signature(adf)
    inputs = args[:-1]
    order = len(adf.filter_a) - 1
    scalars = [
        ("FILTER_GAIN", c_double(sum(adf.filter_a)), "F(1): FILTER_A summed, as the reference"),
        ("P0", c_double(adf.p0), "RLS initial covariance and variance bound (normalized)"),
        ("FORGETTING", c_double(adf.forgetting), "RLS forgetting factor"),
        ("GAIN", c_double(adf.gain), "normalized-gradient gain"),
        ("EPS", c_double(adaptive_step.GRADIENT_EPS), "keeps the normalizations finite at rest"),
        ("DEAD_ZONE", c_double(adf.dead_zone), "no update for |e| <= DEAD_ZONE"),
    ]
    if adf.law == "rls":
        scalars += [
            ("SQRT_ITERATIONS", str(adaptive_step.SQRT_ITERATIONS), "Newton steps of the root"),
            ("BIG", c_double(2.0**64), "2^64"),
            ("SMALL", c_double(2.0**-64), "2^-64"),
            ("DBL_MAX", c_double(1.7976931348623157e308), "the largest double"),
        ]
    scalars.append(("REG_LIMIT", c_double(REG_LIMIT), "no update unless |e|, |phi_k| <= REG_LIMIT"))
    orders = [0 if a in ("x", "xm") else int(a[3:]) for a in args]
    guard = CGuard(
        name, macro_prefix(name), CPrinter(), zip(args, input_limits(orders, adf.fs)), True
    )
    rests = ["0.0" if k else "x0" for k in orders]
    check = guard.check()  # the status reset, then the same number of lines per port
    per_port = (len(check) - 1) // len(guard.ports)
    docs = [("state", "the caller-owned state of one controller instance (updated)", "in,out")]
    ctx = {
        "fields": _fields(macro_prefix(name), adf.inputs[-2])
        + [{"lines": CPrinter().member(f["decl"], f["doc"])} for f in guard.fields()],
        "limit_macros": guard.macros(),
        "status_macros": guard.status_macros(),
        "policy_lines": [
            w for line in status_doc(name, args, adaptive=True) for w in wrap(line, "", "", 96)
        ],
        "guard_reset": through_view(guard.reset(rests, "u0")),  # no memset from the stores
        # the check of x_m (the last port) apart: it does not hold the command
        "guard_check": check[: len(check) - per_port],
        "guard_check_xm": check[len(check) - per_port :],
        "guard_good": [f"state->x_good[{k}] = {a};" for k, a in enumerate(args)],
        "file": f"{name}.h",
        "brief": f"Adaptive feedforward {name} in derivative form: the C API of {name}.c.",
        "name": name,
        "NAME": macro_prefix(name),
        "version": __version__,
        "inputs": inputs,
        "inputs_text": ", ".join(adf.inputs[:-1]),
        "top": adf.inputs[-2],
        "given": adf.given,
        "law": adf.law,
        "law_text": "normalized RLS with forgetting" if adf.law == "rls" else "normalized gradient",
        "n_terms": len(adf.orders),
        "n_adapt": len(adf.adapt),
        "n_inputs": adf.given + 1,
        "n_hx": len(adf.ff_weights[0]),
        "n_filter": max(order, 1),
        "n_hxf": max((len(w) for w in adf.reg_weights), default=1),
        "warmup": adf.warmup,
        "u_max": c_double(adf.u_max),
        "fs": c_double(adf.fs),
        "dt": c_double(adf.dt),
        "scalars": scalars,
        "tables": _tables(adf),
        "step_sig": step_sig,
        "process_sig": process_sig,
        "process_call": process_call,
        "step_params": docs + [(a, _INPUT_DOCS[a], "in") for a in args],
        "process_params": docs
        + [(a, f"n values: {_INPUT_DOCS[a]}", "in") for a in args]
        + [("u", "n commands (written; may be one of the input arrays)", "out")],
    }
    files = {}
    for template, out in zip(TEMPLATES, (f"{name}.h", f"{name}.c")):
        # the banner on one line each, as the MATLAB files of the same unit print it
        banner = MatlabPrinter().banner(banner_lines(adf, template))
        text = render_template(template, banner=banner, **ctx)
        files[out] = rewrap_comments(text)
    return files


def render_build(adf) -> dict:
    """``{"<name>.mk": text}``: the build file of the C core (target ``c``).

    Parameters
    ----------
    adf : AdaptiveFeedforward
    """
    banner = banner_lines(adf, BUILD_TEMPLATE)
    return {f"{adf.name}.mk": build_file(adf.name, [adf.name], banner)}
