"""FMU export: ``<name>.fmu``, an FMI 2.0 co-simulation unit of the feedforward controller.

The archive holds ``modelDescription.xml``, ``sources/`` (the C core of the ``c`` target,
byte for byte, plus the FMI wrapper ``<name>_fmi2.c``) and ``binaries/linux64/<name>.so``
compiled from them at generation time (:mod:`ffgen.backends.fmu.build`). Variables: input
``x_desired``, output ``u``, parameter ``sample_time`` (fixed at the design's ``dt``; another
value, or a communication step other than ``dt``, is refused with fmi2Error); a controller on
x and its derivatives (a SourcedFeedforward) also has the inputs ``x_desired_d1`` (x'),
``x_desired_d2`` (x''), value references 3, 4, ...

One ``fmi2DoStep(t, dt)`` runs one controller step on the ``x_desired`` set at ``t``; ``u``
then holds that command (no direct feedthrough at a communication point, so the unit never
closes an algebraic loop). FMPy records the value after the step at ``t + dt``, so its result
``u[1:]`` is ``ff.filter(x)[:-1]`` for an input that starts at rest at 0. ``t`` must be
where the last step ended (the start time first): a jump in the communication point is refused
with fmi2Error, and so is a step of several ``dt`` (no sub-stepping). Leaving initialization
puts the controller at rest at the initial ``x_desired``; in initialization mode ``u`` reads as
that command at rest, computed from the inputs set so far.

A binary target in the backend protocol: :func:`render` returns ``{"<name>.fmu": bytes}``
(text targets return str); :func:`ffgen.files.atomic.write_files` writes bytes as they are.
:func:`sources` gives the text files of the archive without compiling anything.
"""

from __future__ import annotations

import hashlib
import uuid

from ffgen.backends import c as c_backend
from ffgen.backends.banner import banner_lines
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import check_precision
from ffgen.backends.fmu.build import (
    compile_shared,
    deterministic_zip,
    find_compiler,
    fmi2_headers,
    platform_binary,
)
from ffgen.backends.fmu.printer import XmlPrinter
from ffgen.backends.inputs import source_inputs
from ffgen.backends.protocol import Generator, Target
from ffgen.backends.templating import render_template, template_root
from ffgen.derive.naming import check_name
from ffgen.version import __version__

__all__ = ["render", "sources", "guid", "REGISTRY", "TEMPLATES", "STEP_TOLERANCE"]

TEMPLATES = ("fmu/fmi2.c.j2", "fmu/modelDescription.xml.j2")

STEP_TOLERANCE = 1e-6
"""Relative tolerance of a communication step against ``dt``: a master computes the step as
``t_{k+1} - t_k`` from rounded times, which can miss ``dt`` by a few ulps of ``t``."""


def guid(ff, core: dict, precision: str) -> str:
    """The FMU's GUID: a UUID5 of everything that goes into the binary (name, dt,
    precision, the core's sources, the wrapper's template and ffgen's version), so the same
    design gives the same GUID and any change gives a new one.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design.
    core : dict
        The C core's files, ``{name: text}``.
    precision : {"double", "float"}
        Arithmetic of the C core.
    """
    digest = hashlib.sha256()
    for part in (
        ff.name,
        repr(float(ff.dt)),
        precision,
        __version__,
        *(f"{k}\n{core[k]}" for k in sorted(core)),
        *((template_root() / t).read_text(encoding="utf-8") for t in TEMPLATES),
    ):
        digest.update(part.encode("utf-8") + b"\0")
    return "{" + str(uuid.uuid5(uuid.NAMESPACE_URL, "ffgen:fmu:" + digest.hexdigest())) + "}"


STATUS_OUTPUTS = (
    ("bad_inputs", "steps with a bad input sample so far (held command; docs/safety.md)"),
    ("bad_commands", "steps discarded so far: the computed command was not finite"),
    ("clips", "commands clipped to the core's u_limit so far"),
    ("status", "flags of the last step: 1 bad input, 2 bad command, 4 clipped"),
)
"""The bad-data output variables (Real, counts and the last step's flags), the C core's."""


def _inputs(ff) -> dict:
    """The input variables beyond ``x_desired`` (value references 3, 4, ...: one per
    derivative of a SourcedFeedforward) and the instance fields the core's step reads."""
    extra, args = [], []
    for i in source_inputs(ff):
        field = "x_desired" if i.derivative == 0 else f"x_desired_d{i.derivative}"
        args.append(field)
        if i.derivative:
            extra.append(
                {
                    "name": field,
                    "MACRO": field.upper(),
                    "vr": 2 + len(extra) + 1,
                    "doc": f"{i.label} of this sample, from the integrator (units of the "
                    "plant's output per s^" + str(i.derivative) + ")",
                }
            )
    first = 2 + len(extra) + 1  # the status outputs follow the inputs
    status = [
        {"name": n, "MACRO": n.upper(), "vr": first + k, "doc": doc}
        for k, (n, doc) in enumerate(STATUS_OUTPUTS)
    ]
    return {
        "extra_inputs": extra,
        "status_outputs": status,
        "step_args": args,
        "inputs_doc": ", ".join(args),
        "initial_dependencies": " ".join(["1"] + [str(v["vr"] + 1) for v in extra]),
    }


def sources(ff, *, precision: str = "double", report=None, realization: str = "direct") -> dict:
    """The text files of the FMU, ``{path in the archive: text}``, without compiling.

    ``modelDescription.xml`` and ``sources/<name>.h``, ``sources/<name>.c`` (the ``c``
    target's C files, unchanged) and ``sources/<name>_fmi2.c`` (the FMI 2.0 functions).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        The design.
    precision : {"double", "float"}
        Arithmetic of the C core.
    report : PrecisionReport, optional
        The design's precision report.
    realization : {"direct", "difference"}
        The C core's realization.
    """
    name = check_name(ff.name)
    check_precision(precision)
    core = {
        k: v
        for k, v in c_backend.render(
            ff, precision=precision, report=report, realization=realization
        ).items()
        if k.endswith((".c", ".h"))
    }  # not the core's makefile
    ident = guid(ff, core, precision)
    wrapper = f"{name}_fmi2.c"
    plant = ff.plant.name if ff.plant is not None else "a fitted model"
    xml_printer = XmlPrinter()
    common = {
        "name": name,
        "guid": ident,
        "dt": xml_printer.literal(ff.dt),
        "tolerance": xml_printer.literal(STEP_TOLERANCE),
        **_inputs(ff),
    }
    c_text = render_template(
        TEMPLATES[0], banner=CPrinter(precision).banner(banner_lines(ff, TEMPLATES[0])), **common
    )
    xml = render_template(
        TEMPLATES[1],
        banner=xml_printer.banner(banner_lines(ff, TEMPLATES[1])),
        model_name=xml_printer.attribute(name),
        tool=xml_printer.attribute(f"ffgen {__version__}"),
        description=xml_printer.attribute(
            f"Feedforward actuator controller {name} for {plant} at "
            f"{ff.fs:g} Hz ({ff.method}): command u for the desired "
            "displacement x_desired"
        ),
        compiled=sorted([f"{name}.c", wrapper]),
        **common,
    )
    files = {"modelDescription.xml": xml, f"sources/{wrapper}": c_text}
    files.update({f"sources/{k}": v for k, v in core.items()})
    return files


def render(ff, *, precision: str = "double", report=None, realization: str = "direct") -> dict:
    """``{"<name>.fmu": bytes}``: the FMU of ``ff``, compiled for this machine.

    Parameters
    ----------
    ff : DiscreteFeedforward
    precision : {"double", "float"}
        Arithmetic of the controller core inside (the FMI interface is double).
    report : PrecisionReport, optional
        Printed in the core's header, as for the ``c`` target.
    realization : {"direct", "difference"}
        Realization of the controller core inside (as for the ``c`` target).

    Raises
    ------
    CodegenError
        Bad name or precision; no C compiler; FMPy (the FMI 2.0 headers) not installed;
        not Linux; the compiler fails.
    """
    name = check_name(ff.name)
    check_precision(precision)
    compiler, include = find_compiler(), fmi2_headers()  # refuse before any work
    folder, suffix = platform_binary()
    text = sources(ff, precision=precision, report=report, realization=realization)
    build = {
        path.split("/", 1)[1]: body for path, body in text.items() if path.startswith("sources/")
    }
    binary = compile_shared(build, f"{name}{suffix}", compiler=compiler, include=include)
    entries = {path: body.encode("utf-8") for path, body in text.items()}
    entries[f"binaries/{folder}/{name}{suffix}"] = binary
    return {f"{name}.fmu": deterministic_zip(entries)}


REGISTRY = (
    Target("fmu", XmlPrinter, binary=True),
    Generator("feedforward", "fmu", render, TEMPLATES),
    Generator("sourced", "fmu", render, TEMPLATES),
)
