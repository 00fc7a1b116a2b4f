"""The S-function and MEX gateway of an adaptive feedforward (they call its C, target ``c``).

``<name>_sfun.c``: a Simulink Level-2 S-function with one input port per input (x, x', x''
up to ``given``, then the measured x_m, without direct feedthrough), a freeze input (nonzero:
no adaptation in that step), one output u, the state in DWork (no static data);
``<name>_mex.c``: ``u = <name>_mex(x, ..., xm)`` over vectors, ``[u, theta] = ...`` with
theta after each sample. Each comes with its ``build_<name>_<kind>.m``.
"""

from __future__ import annotations

from ffgen.backends.adaptive.python import argument_names
from ffgen.backends.matlab import MatlabPrinter, matlab_context, matlab_files

__all__ = ["render_matlab", "TEMPLATES"]

TEMPLATES = (
    "matlab/adaptive_sfun.c.j2",
    "matlab/adaptive_mex.c.j2",
    "matlab/adaptive_build.m.j2",
    "matlab/build_body.m.j2",
)

_PORT_DOCS = {
    "x": "desired displacement x",
    "x_d1": "x' (from the integrator)",
    "x_d2": "x'' (from the integrator)",
    "xm": "measured displacement x_m",
}
_FREEZE_DOC = "freeze (nonzero: no adaptation)"


def render_matlab(adf, kinds) -> dict:
    """``{file: text}`` for ``kinds`` among "sfunction" and "mex".

    Parameters
    ----------
    adf : AdaptiveFeedforward
        The adaptive design.
    kinds : iterable of str
        The MATLAB targets to render: "sfunction", "mex" or both.
    """
    args = argument_names(adf)
    files = {}
    for kind, template, what in (
        ("sfun", "matlab/adaptive_sfun.c.j2", "the Simulink Level-2 C MEX S-function"),
        ("mex", "matlab/adaptive_mex.c.j2", "the MEX gateway"),
    ):
        if ("sfunction" if kind == "sfun" else "mex") not in kinds:
            continue
        ctx = matlab_context(adf, "double", template)
        ctx.update(
            dt=MatlabPrinter().double(adf.dt),
            # the S-function's ports: the step's inputs, then the freeze input
            ports=[{"doc": _PORT_DOCS[a]} for a in args] + [{"doc": _FREEZE_DOC}],
            args=", ".join(args),
            n_args=len(args),
            call=", ".join(f"in[{i}]" for i in range(len(args)))
            if kind == "sfun"
            else ", ".join(f"in[{i}][i]" for i in range(len(args))),
            kind=kind,
            what=what,
        )
        files.update(matlab_files(adf, ctx, kind, template, "matlab/adaptive_build.m.j2"))
    return files
