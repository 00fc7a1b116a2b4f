"""Code generation for the LQG feedback compensator (:class:`ffgen.designers.lqg.LQGController`).

``render(lqg, name)`` returns ``{file name: text}``: ``<name>.h`` / ``<name>.c`` and
``<name>.py``. The C follows the feedforward core's conventions: the arithmetic type
``<name>_real``, a caller-owned ``<name>_state``, ``<name>_init``, ``<name>_reset(state, x0)``
(rest at the displacement x0), ``<name>_step(state, desired, measured)`` and
``<name>_process(state, desired, measured, u, n)`` over arrays; C89 and C99 clean, no
allocation, no statics, no library calls (the step is unrolled with the gains as literal
macros, so not even a loop idiom can become ``memcpy``). The Python module uses the standard
library only. The arithmetic order of the generated step is that of
:meth:`LQGController.step`, so double results agree to the last bit.

``render_ffl(ff, lqg)`` returns ``<ff.name>_ffl.h`` / ``.c``: the loop of Fig. 3 of the paper
in one call, ``<ff.name>_ffl_step(state, x_desired, x_measured)`` = feedforward command of
``x_desired`` + LQG correction of the error (see :mod:`ffgen.backends.lqg.combined`).
"""

from __future__ import annotations

from ffgen.backends.banner import generated_line
from ffgen.backends.c.kernel import through_view
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import check_precision
from ffgen.backends.guard import STATUS_BITS, CGuard, input_limits, status_doc
from ffgen.backends.layout import wrap
from ffgen.backends.lqg import combined
from ffgen.backends.lqg.combined import FeedforwardLQG, render_ffl, tracking_api
from ffgen.backends.protocol import Generator, Kind
from ffgen.backends.python.printer import PythonPrinter
from ffgen.backends.templating import render_template
from ffgen.derive.naming import check_name, macro_prefix

__all__ = [
    "render",
    "render_c",
    "render_python",
    "render_ffl",
    "FeedforwardLQG",
    "banner_lines",
    "check_lqg",
    "REGISTRY",
    "TEMPLATES",
]

C_TEMPLATES = ("c/lqg.h.j2", "c/lqg.c.j2")
PYTHON_TEMPLATE = "python/lqg.py.j2"
TEMPLATES = (*C_TEMPLATES, PYTHON_TEMPLATE)


def banner_lines(lqg, template: str) -> list[str]:
    """'Generated, do not edit' banner: version, plant, fs, weights; no timestamp.

    Parameters
    ----------
    lqg : LQGController
        The compensator.
    template : str
        The template the file comes from (named in the banner).
    """
    plant = lqg.plant.describe() if hasattr(lqg.plant, "describe") else str(lqg.plant)
    weights = ", ".join(f"{k} = {v!r}" for k, v in lqg.weights)
    return [
        generated_line(template),
        f"LQG feedback: {lqg.n_states} states (plant order + input-disturbance estimate)",
        f"Plant: {plant}",
        f"Sampling: fs = {lqg.fs:g} Hz (ZOH model)",
        f"Weights: {weights}",
    ]


def _c_context(lqg, name: str, precision: str) -> dict:
    """Macros (name, literal) and the unrolled sums of the step, formatted here."""
    printer = CPrinter(precision)
    number = printer.literal
    macro = macro_prefix(name)
    n = lqg.n_states
    s = [f"state->s[{j}]" for j in range(n)]
    gains = [(f"{macro}_DC", number(lqg.Dc), "Dc")]
    gains += [(f"{macro}_CC{j}", number(v), f"Cc[{j}]") for j, v in enumerate(lqg.Cc)]
    gains += [(f"{macro}_BC{i}", number(v), f"Bc[{i}]") for i, v in enumerate(lqg.Bc)]
    gains += [
        (f"{macro}_AC{i}_{j}", number(v), f"Ac[{i}][{j}]")
        for i, row in enumerate(lqg.Ac)
        for j, v in enumerate(row)
    ]
    # each sum as [(gain macro, operand), ...], evaluated left to right as LQGController.step
    output = [(f"{macro}_DC", "m")] + [(f"{macro}_CC{j}", s[j]) for j in range(n)]
    update = [
        [(f"{macro}_BC{i}", "m")] + [(f"{macro}_AC{i}_{j}", s[j]) for j in range(n)]
        for i in range(n)
    ]
    guard = CGuard(
        name, macro, printer, zip(("desired", "measured"), input_limits([0, 0], lqg.fs, precision))
    )
    zero = number(0.0)
    # anti-windup: s_{i+1} = Aa s_{i|i} + Ba u_fb applied, Ba = [B; 0] (the design's model of
    # the correction's path); the step's update used the computed u_fb, so add Ba (applied -
    # computed)
    ba = [*lqg.B, 0.0]
    gains += [(f"{macro}_BA{i}", number(v), f"Ba[{i}] = [B; 0][{i}]") for i, v in enumerate(ba)]
    functions = tracking_api(
        name,
        "compensator instance",
        ("desired", "measured"),
        {
            "init": "Zero the state: at rest.",
            "reset": "Put the compensator at rest at the displacement x0. It sees only the error "
            "measured - desired, which is zero at rest anywhere: the zero state for every x0.",
            "x0": "the rest position (accepted for the common convention; no effect)",
            "step": "One sample: the correction added to the feedforward command of this sample.",
            "returns": "the correction u_fb_i",
            "process": f"A block of samples: u[k] = {name}_step(state, desired[k], measured[k]) "
            "for k = 0 .. n-1, in order (offline, or for measurements known in advance).",
            "u": "n corrections (may be the same array as desired or measured)",
        },
    )
    doxygen = printer.doxygen
    functions.append(
        (
            doxygen(
                "Anti-windup: the correction actually applied differed from the one the last "
                f"{name}_step returned (the command was clipped downstream): drive the estimator "
                "with the applied one, s += Ba (applied - returned), so its disturbance estimate "
                "does not wind up.",
                [
                    ("state", "the caller-owned state of one compensator instance", "in,out"),
                    ("excess", "applied - returned correction of the last step"),
                ],
            ),
            f"void {name}_applied({name}_state *state, {name}_real excess)",
        )
    )
    return {
        "file": f"{name}.h",
        "brief": f"LQG feedback compensator {name} on the tracking error: the C API of {name}.c.",
        "functions": functions,
        "guard_fields": [
            line for f in guard.fields() for line in printer.member(f["decl"], f["doc"])
        ],
        "limit_macros": guard.macros(),
        "status_macros": guard.status_macros(),
        "policy_lines": [
            w for line in status_doc(name, ["desired", "measured"]) for w in wrap(line, "", "", 96)
        ],
        "guard_init": through_view(guard.init(), "view"),  # no memset from the stores
        "guard_reset": through_view(guard.reset(["x0", "x0"], zero), "view"),
        "guard_check": guard.check(),
        "guard_command": guard.command("u", [f"s{i}" for i in range(n)]),
        "guard_good": [f"state->x_good[{k}] = {a};" for k, a in enumerate(("desired", "measured"))],
        "guard_clip": guard.clip("u"),
        "ba": [f"{macro}_BA{i}" for i in range(n)],
        "name": name,
        "macro": macro,
        "n": n,
        "real": precision,
        "zero": number(0.0),
        "fs_literal": printer.double(lqg.fs),
        "dt_literal": printer.double(1 / lqg.fs),
        "gains": gains,
        "output": output,
        "update": update,
    }


def check_lqg(
    lqg,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Refuse an unusable name or precision; ``(None, None)`` (no precision report).

    Parameters
    ----------
    lqg : LQGController
    precision : {"double", "float"}
        C arithmetic type ``<name>_real`` (the Python module always computes in double).
    force_float, options, realization, force_precision
        Accepted for the uniform check; the compensator has no precision report.
    """
    check_name(lqg.name)
    check_precision(precision)
    return None, None


def render_c(lqg, *, precision="double", report=None, realization=None) -> dict:
    """``{"<name>.h": text, "<name>.c": text}`` of the compensator (generator of c).

    Parameters
    ----------
    lqg : LQGController
    precision : {"double", "float"}
    report, realization
        Unused (the uniform generator signature).
    """
    name = check_name(lqg.name)
    c_ctx = _c_context(lqg, name, precision)
    printer = CPrinter(precision)
    files = {}
    for template, out in zip(C_TEMPLATES, (f"{name}.h", f"{name}.c")):
        banner = printer.banner(banner_lines(lqg, template))
        files[out] = render_template(template, banner=banner, **c_ctx)
    return files


def render_python(lqg, *, precision="double", report=None, realization=None) -> dict:
    """``{"<name>.py": text}`` of the compensator (standard library only, double).

    Parameters
    ----------
    lqg : LQGController
    precision : {"double", "float"}
        Unused: Python floats are double.
    report, realization
        Unused (the uniform generator signature).
    """
    name = check_name(lqg.name)
    printer = PythonPrinter()
    number = printer.literal
    py_ctx = {
        "name": name,
        "n": lqg.n_states,
        "class_name": _class_name(name),
        "fs_literal": number(lqg.fs),
        "Ac": [[number(v) for v in row] for row in lqg.Ac],
        "Bc": [number(v) for v in lqg.Bc],
        "Cc": [number(v) for v in lqg.Cc],
        "Dc": number(lqg.Dc),
        "Ba": [number(v) for v in (*lqg.B, 0.0)],
        "x_limits": repr(tuple(input_limits([0, 0], lqg.fs))),
        "status_bits": STATUS_BITS,
        "policy": [
            w
            for line in status_doc(name, ["desired", "measured"], "python")
            for w in wrap(line, "", "", 96)
        ],
    }
    banner = printer.banner(banner_lines(lqg, PYTHON_TEMPLATE))
    return {f"{name}.py": render_template(PYTHON_TEMPLATE, banner=banner, **py_ctx)}


def render(lqg, name: str | None = None, *, precision: str = "double") -> dict:
    """Generated files of ``lqg`` as ``{file name: text}`` (targets c and python).

    Parameters
    ----------
    lqg : LQGController
    name : str, optional
        Symbol prefix and file stem (a C identifier); default ``lqg.name``.
    precision : {"double", "float"}
        C arithmetic type ``<name>_real`` (the Python module always computes in double).

    Returns
    -------
    dict
        ``{"<name>.h": text, "<name>.c": text, "<name>.py": text}``.

    Raises
    ------
    CodegenError
        A name that is not a usable C identifier, an unknown precision.
    """
    from ffgen.backends.generate import render_files  # the registry imports this package

    controller = lqg if name is None else lqg.with_name(name)
    return render_files(controller, ("c", "python"), precision=precision)[0]


def _class_name(name: str) -> str:
    """CamelCase class name of the generated Python module (``lqg_avgA`` -> ``LqgAvgA``)."""
    parts = [p for p in name.split("_") if p]
    return "".join(p[0].upper() + p[1:] for p in parts) or "Lqg"


REGISTRY = (
    Kind("lqg", check_lqg),
    Generator("lqg", "c", render_c, C_TEMPLATES),
    Generator("lqg", "python", render_python, (PYTHON_TEMPLATE,)),
    *combined.REGISTRY,
)
