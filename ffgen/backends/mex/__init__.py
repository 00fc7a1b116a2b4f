"""MEX gateway for MATLAB and GNU Octave (target ``mex``): offline filtering of a vector.

``u = <name>_mex(x)`` runs the standalone C core (``<name>.h``/``<name>.c``, target ``c``)
over the vector ``x`` from rest at 0, through ``<name>_process``; ``u = <name>_mex(x, x0)``
starts from rest at ``x0`` (``<name>_reset``), so a record that does not start at 0 gives no
derivative spike. ``u`` has the shape of ``x``. ``build_<name>_mex.m`` compiles it with
``mex`` (MATLAB, or Octave's ``mex``, which runs ``mkoctfile --mex``), passing
``-std=c99 -ffp-contract=off`` to gcc and clang so the gateway keeps the core's bits.

The S-function target is a MEX file too: both take their names and banner from
:func:`ffgen.backends.matlab.matlab_context` and share the build script's body.
"""

from __future__ import annotations

from ffgen.backends.checks import resolve_realization
from ffgen.backends.inputs import source_inputs
from ffgen.backends.matlab import MatlabPrinter, matlab_context, matlab_files
from ffgen.backends.protocol import Generator, Target

__all__ = ["render", "REGISTRY"]

TEMPLATE_GATEWAY = "matlab/mex.c.j2"
TEMPLATE_BUILD = "matlab/build_mex.m.j2"
TEMPLATE_BUILD_BODY = "matlab/build_body.m.j2"


def _args(ff) -> list[dict]:
    """The vector arguments: their names (as the core's) and the float core's block buffers."""
    return [{"name": i.arg, "block": "xb" + i.arg[1:]} for i in source_inputs(ff)]


def _usage(ff, name: str, call: str) -> list[str]:
    """The gateway's head comment: its calls and what u is."""
    if len(ff.input_ports) == 1:
        return [
            f"  u = {name}_mex(x)       filter the real vector x offline, from rest at 0",
            f"  u = {name}_mex(x, x0)   from rest at x0 (history filled with x0: no start-up "
            "spike)",
            "",
            f"u is a double array of the shape of x: u(i) = {name}_step(x(i)) in order (through",
            f"{name}_process), so it equals the standalone C driven sample by sample (and",
            "scipy.signal.lfilter for x0 = 0).",
            f"[u, counts] = {name}_mex(...) also gives the bad-data counts of the run (a struct:",
            "bad_inputs, bad_commands, clips, status of the last step; docs/safety.md).",
        ]
    inputs = source_inputs(ff)
    names = ", ".join(i.arg for i in inputs)
    return [
        f"  u = {call})       filter offline, from rest at 0",
        f"  u = {call}, x0)   from rest at x0 (x history x0, derivatives 0)",
        "",
        "with " + ", ".join(f"{i.arg} the vector of {i.label}" for i in inputs) + " (of one "
        f"length). u is a double array of the shape of x: u(i) = {name}_step({names} at i) in "
        f"order (through {name}_process), so it equals the standalone C driven sample by "
        "sample. [u, counts] = ... also gives the bad-data counts of the run (a struct: "
        "bad_inputs, bad_commands, clips, status of the last step; docs/safety.md).",
    ]


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict[str, str]:
    """Render the MEX gateway of a design (``report`` is printed by the C core, not here).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design; ``ff.name`` names the files and the MATLAB function ``<name>_mex``. A
        SourcedFeedforward takes one vector argument per input: ``u = <name>_mex(x, x_d1,
        x_d2)`` or ``<name>_mex(x, x_d1, x_d2, x0)``.
    precision : {"double", "float"}
        Arithmetic of the C core the gateway is compiled with (a float core gets its samples
        converted block by block).
    report : PrecisionReport, optional
        Accepted for the one generator signature; the C core prints it.
    realization : {"direct", "difference"}, optional
        The C core's realization (recorded in the comment).

    Returns
    -------
    dict of str to str
        ``{"<name>_mex.c": ..., "build_<name>_mex.m": ...}``; compile together with the
        files of target ``c``.

    Raises
    ------
    CodegenError
        For a design name refused by ``naming.check_name``, or an unknown precision.
    """
    ctx = matlab_context(ff, precision, TEMPLATE_GATEWAY)
    doxygen = MatlabPrinter(precision).doxygen
    _, realization = resolve_realization(ff, precision, report, realization)
    name = ctx["name"]
    args = _args(ff)
    names = [a["name"] for a in args]
    call = f"{name}_mex(" + ", ".join(a["name"] for a in args)
    ctx.update(
        args=args,
        usage=_usage(ff, name, call),
        # one C string literal for one input (as ever), two for several (100 columns)
        usage_pieces=[f"usage: u = {call}) or {call}, x0)"]
        if len(args) == 1
        else [f"usage: u = {call}) or ", f"{call}, x0)"],
        core_note=", difference form" if realization == "difference" else "",
        doc={
            "is_real_double": doxygen(
                "Whether an argument is a real, full double array.",
                [("p", "the argument")],
                "1 if it is, else 0",
            ),
            "gateway": doxygen(
                f"u = {call}) or {call}, x0): the controller over the "
                + ("vector x" if len(args) == 1 else "vectors " + ", ".join(names))
                + " from rest at 0 (or at x0); u has the shape of x. Bad arguments raise "
                f"errors with identifiers ffgen:{name}_mex:<what>.",
                [
                    ("nlhs", "number of outputs (1 or 2)"),
                    ("plhs", "the output u, and the bad-data counts (a struct)"),
                    ("nrhs", f"number of inputs ({len(args)} or {len(args) + 1})"),
                    ("prhs", ", ".join(names) + ", and optionally x0"),
                ],
            ),
        },
    )
    return matlab_files(ff, ctx, "mex", TEMPLATE_GATEWAY, TEMPLATE_BUILD)


TEMPLATES = (TEMPLATE_GATEWAY, TEMPLATE_BUILD, TEMPLATE_BUILD_BODY)

REGISTRY = (
    Target("mex", MatlabPrinter, requires=("c",)),
    Generator("feedforward", "mex", render, TEMPLATES),
    Generator("sourced", "mex", render, TEMPLATES),
)
