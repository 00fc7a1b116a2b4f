"""Simulink Level-2 C MEX S-function (target ``sfunction``) wrapping the standalone C core.

The S-function ``<name>_sfun`` has one input (desired displacement; for a controller on x and
its derivatives, a SourcedFeedforward, one input port per derivative), one output (command),
direct feedthrough and one discrete sample time: the design's ``dt``. Dialog parameter 1 may
state it (``[]`` or the same value) or ask for Simulink's inherited sample time (``-1``), for a
triggered or function-call subsystem (a dSPACE RTI interrupt task) that must run at the
design's rate; an inherited rate that is known and differs (another discrete rate, continuous,
constant) is refused in mdlStart, any other parameter value in mdlCheckParameters and
mdlInitializeSampleTimes, each with one message through ``ssSetErrorStatus``, since the
coefficients hold at the design's rate only. The block declares the default operating point
(the DWork is the whole state) and run-time thread safety. The core's
caller-owned ``<name>_state`` lives in DWork 0 of each block instance (no static data, so any
number of blocks and code reuse work). The command is computed in mdlOutputs from a copy of the
state, and the history is advanced in mdlUpdate with the same input (both through
``<name>_process``), so the output sequence equals ``<name>_step`` called once per sample.

Dialog parameter 2 is the rest position ``x0`` the history is reset to in
mdlInitializeConditions; absent or ``[]`` means the first input sample (reset at the first
mdlOutputs, when the input is known), so a block that starts away from 0 gives no derivative
spike. ``build_<name>_sfun.m`` compiles with ``-std=c99 -ffp-contract=off`` for gcc and clang
(MATLAB's MinGW and Linux/macOS compilers, Octave's mkoctfile). See docs/sfunction-mex.md.
"""

from __future__ import annotations

from ffgen.backends.checks import resolve_realization
from ffgen.backends.inputs import source_inputs
from ffgen.backends.matlab import MatlabPrinter, matlab_context, matlab_files
from ffgen.backends.protocol import Generator, Target

__all__ = ["render", "REGISTRY"]

TEMPLATE_SOURCE = "matlab/sfun.c.j2"
TEMPLATE_BUILD = "matlab/build_sfun.m.j2"


def _docs(name: str, dt: str) -> dict:
    doxygen = MatlabPrinter().doxygen
    s = [("S", "the SimStruct of this block instance")]
    return {
        "state": doxygen(
            f"The block's {name}_state, kept in DWork 0.",
            s,
            "a pointer into the DWork of this block",
        ),
        "pending": doxygen(
            "The flag of a reset that waits for the first input, in DWork 1.",
            s,
            "a pointer into the DWork of this block",
        ),
        "sample_time": doxygen(
            "Block parameter 1 (-1: inherited), or the design's sample time when it is "
            "absent or [].",
            s,
            "the sample time in s",
        ),
        "is_design_sample_time": doxygen(
            f"Whether ts is the design's sample time {dt} s (to a relative 1e-9).",
            [("ts", "a sample time in s")],
            "1 if it is, else 0",
        ),
        "has_rest": doxygen(
            "Whether block parameter 2 gives a rest position.", s, "1 if it does, else 0"
        ),
        "settle": doxygen(
            "Do the reset that waits for the first input (no parameter x0), once.",
            s + [("x", "the first input sample: the rest position")],
        ),
        "is_real_scalar": doxygen(
            "Whether a parameter is one finite real double (x - x == 0 "
            "holds for finite x only: no libm needed).",
            [("p", "the parameter")],
            "1 if it is, else 0",
        ),
        "check": doxygen(
            "Check the dialog parameters (simulation builds): at most 2; Ts [], "
            "-1 or the design's sample time; x0 [] or a finite real scalar. Sets "
            "the error status with a one-line message on a bad value.",
            s,
        ),
        "sizes": doxygen("Ports, parameters, sample times and DWork of the block.", s),
        "sample_times": doxygen(
            "The design's sample time or the inherited one (-1), offset 0; another Ts sets "
            "the error status.",
            s,
        ),
        "start": doxygen(
            "After sample-time propagation: an inherited rate must be the design's; -1 "
            "(triggered or function-call subsystem: the rate is the trigger's) is accepted, "
            "any other sets the error status.",
            s,
        ),
        "conditions": doxygen(
            "Called at the start and whenever Simulink resets the block's "
            "states (enabled subsystems): init, then rest at x0 or at the "
            "first input.",
            s,
        ),
        "outputs": doxygen(
            "The command for this step, from a copy of the state (calling it "
            "twice in a step is harmless).",
            s + [("tid", "the task id (unused: one sample time)")],
        ),
        "mdl_update": doxygen(
            "Advance the state with this step's input.",
            s + [("tid", "the task id (unused: one sample time)")],
        ),
        "terminate": doxygen("Nothing to free: the state is DWork, owned by Simulink.", s),
    }


def _ports(ff) -> list[dict]:
    """The input ports: the signal pointer and the core-typed value of each."""
    return [{"ptr": i.arg, "value": "xin" + i.arg[1:]} for i in source_inputs(ff)]


def _port_doc(ff) -> list[str]:
    head, rest = "Ports:      ", " " * 12
    if len(ff.input_ports) == 1:
        lines = ["input 0, width 1: desired displacement x (direct feedthrough);"]
    else:
        lines = [
            f"input {n}, width 1: {i.label} ("
            + ("desired displacement" if not i.derivative else "from the integrator")
            + ", direct feedthrough);"
            for n, i in enumerate(source_inputs(ff))
        ]
    lines.append("output 0, width 1: command u;")
    lines.append("output 1, width 4: bad-data counts bad_inputs, bad_commands, clips and")
    lines.append("the status of the step (docs/safety.md).")
    return [(rest if n else head) + line for n, line in enumerate(lines)]


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict[str, str]:
    """Render the S-function of a design (``report`` is printed by the C core, not here).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design; its ``dt`` is the block's sample time. A SourcedFeedforward has one input
        port per input (x, x', x'', in this order; all with direct feedthrough).
    precision : {"double", "float"}
        Arithmetic of the C core the S-function is compiled with (the block's ports are
        double either way; the S-function converts through ``<name>_real``).
    report : PrecisionReport, optional
        Accepted for the one generator signature; the C core prints it.
    realization : {"direct", "difference"}, optional
        The C core's realization (recorded in the comment; the S-function calls the core's
        API either way).

    Returns
    -------
    dict of str to str
        ``{"<name>_sfun.c": ..., "build_<name>_sfun.m": ...}``; compile together with the
        files of target ``c``.

    Raises
    ------
    CodegenError
        For a design name refused by ``naming.check_name``, or an unknown precision.
    """
    ctx = matlab_context(ff, precision, TEMPLATE_SOURCE)
    _, realization = resolve_realization(ff, precision, report, realization)
    dt = MatlabPrinter(precision).double(ff.dt)
    name = ctx["name"]
    head = f"{name}_sfun: "
    ctx.update(
        ports=_ports(ff),
        rest_ptr=_ports(ff)[0]["ptr"],  # the first input: x when the controller reads it
        port_doc=_port_doc(ff),
        dt=dt,
        fs=f"{ff.fs:g}",
        doc=_docs(name, dt),
        core_note=", difference form" if realization == "difference" else "",
        messages=[
            ("COUNT", [head, "at most 2 parameters (Ts, x0)"]),
            ("TS", [head, "Ts must be [], -1 or a positive finite scalar"]),
            (
                "INHERITED",
                [
                    head,
                    f"Ts = -1 inherits a sample time other than the design's {dt} s "
                    f"(fs = {ff.fs:g} Hz): ",
                    "the coefficients hold at that rate only",
                ],
            ),
            (
                "RATE",
                [
                    head,
                    f"Ts must be -1, [] or the design's sample time {dt} s (fs = {ff.fs:g} Hz): ",
                    "the coefficients hold at that rate only",
                ],
            ),
            ("X0", [head, "x0 must be [] or a finite real scalar"]),
        ],
    )
    return matlab_files(ff, ctx, "sfun", TEMPLATE_SOURCE, TEMPLATE_BUILD)


TEMPLATES = (TEMPLATE_SOURCE, TEMPLATE_BUILD, "matlab/build_body.m.j2")

REGISTRY = (
    Target("sfunction", MatlabPrinter, requires=("c",)),
    Generator("feedforward", "sfunction", render, TEMPLATES),
    Generator("sourced", "sfunction", render, TEMPLATES),
)
