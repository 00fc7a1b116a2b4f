"""Code generation of the MIMO kind (:mod:`ffgen.derive.mimo_feedforward`).

The unit is a thin layer on the SISO feedforward code: every nonzero entry H_ij is emitted by
the feedforward generator of its target as ``<name>_<i><j>`` (its own precision check,
realization and closed-form comments), and ``<name>`` sums them, u_i = sum_j H_ij(z) x_j:

* C: ``<name>.h`` / ``<name>.c`` with ``<name>_real``, a caller-owned ``<name>_state`` holding
  the entries' states, ``<name>_init``, ``<name>_reset(state, const real x0[P])``,
  ``<name>_step(state, const real x[P], real u[P])`` and ``<name>_process(state, x, u, n)`` over
  n rows of P samples (row-major); no allocation, no statics, no library calls; ``u`` may be
  the same array as ``x``.
* Python: ``<name>.py`` (standard library only) loading the entries' modules from its own
  folder, with the same sums in the same order, so double results agree with the C to the bit.
"""

from __future__ import annotations

from ffgen.backends.banner import generated_line
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import check_precision
from ffgen.backends.protocol import Generator, Kind
from ffgen.backends.python.printer import PythonPrinter
from ffgen.backends.templating import render_template
from ffgen.derive.naming import check_name, macro_prefix

__all__ = ["check_mimo", "render_c", "render_python", "REGISTRY", "TEMPLATES"]

C_TEMPLATES = ("c/mimo.h.j2", "c/mimo.c.j2")
PYTHON_TEMPLATE = "python/mimo.py.j2"
TEMPLATES = (*C_TEMPLATES, PYTHON_TEMPLATE)


def _nonzero(mimo) -> list:
    """``(i, j, entry)`` of the entries that are not the zero filter, row by row."""
    return [
        (i, j, e)
        for i, row in enumerate(mimo.entries)
        for j, e in enumerate(row)
        if e.method != "zero"
    ]


def _banner(mimo, template: str) -> list[str]:
    """'Generated, do not edit' banner: version, plant, structure, fs; no timestamp."""
    plant = mimo.plant
    return [
        generated_line(template),
        f"MIMO feedforward: {mimo.size} x {mimo.size}, {mimo.structure} inverse of {plant.name}",
        f"Plant source: {plant.source}",
        f"Sampling: fs = {mimo.fs:g} Hz; entries: "
        + ", ".join(e.name for _, _, e in _nonzero(mimo)),
    ]


def _rows(mimo) -> list:
    """Per output i: ``(i, [term, ...])``, the variables ``t<i><j>`` (from 1) of the entries'
    outputs in the order the sum adds them (column order)."""
    terms = [(i, []) for i in range(mimo.size)]
    for i, j, _ in _nonzero(mimo):
        terms[i][1].append(f"t{i + 1}{j + 1}")
    return terms


def check_mimo(
    mimo,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Refuse an unusable name or precision; ``(None, None)`` (each entry is checked by the
    feedforward kind when it is rendered).

    Parameters
    ----------
    mimo : MimoFeedforward
    precision : {"double", "float"}
    force_float, options, realization, force_precision
        Accepted for the uniform check.
    """
    check_name(mimo.name)
    for _, _, e in _nonzero(mimo):
        check_name(e.name)
    check_precision(precision)
    return None, None


def _entry_files(mimo, target: str, precision: str) -> dict:
    """The SISO files of every nonzero entry, by the feedforward generator of ``target``."""
    from ffgen.backends.generate import render_files  # the registry imports this package

    files = {}
    for _, _, e in _nonzero(mimo):
        files.update(render_files(e, (target,), precision=precision)[0])
    return files


def render_c(mimo, *, precision="double", report=None, realization=None) -> dict:
    """``{"<name>.h", "<name>.c"}`` of the unit plus every entry's C files (generator of c).

    Parameters
    ----------
    mimo : MimoFeedforward
    precision : {"double", "float"}
        Arithmetic of the unit and of every entry.
    report, realization
        Unused (the uniform generator signature; each entry's check decides its own).
    """
    name = check_name(mimo.name)
    printer = CPrinter(precision)
    doxygen = printer.doxygen
    real, ptr, more = f"{name}_real", f"{name}_state *state", "\n    "
    written = ("state", "the caller-owned state of one instance (written)", "out")
    updated = ("state", "the caller-owned state of one instance (updated)", "in,out")
    p = mimo.size
    functions = [
        (doxygen("All entries at rest at x = 0.", [written]), f"void {name}_init({ptr})"),
        (
            doxygen(
                "All entries at rest at the displacements x0 (entry H_ij at x0[j]), so the "
                "first commands after a start at x0 are not derivative spikes.",
                [updated, ("x0", f"the {p} rest positions")],
            ),
            f"void {name}_reset({ptr},{more}const {real} x0[{p}])",
        ),
        (
            doxygen(
                "One sample: u[i] = sum over j of H_ij applied to x[j].",
                [
                    updated,
                    ("x", f"the {p} desired displacements of this sample"),
                    ("u", f"the {p} commands (may be the same array as x)", "out"),
                ],
            ),
            f"void {name}_step({ptr},{more}const {real} x[{p}], {real} u[{p}])",
        ),
        (
            doxygen(
                f"A block of n samples, row-major: {name}_step(state, x + {p} k, u + {p} k) "
                "for k = 0 .. n-1, in order.",
                [
                    updated,
                    ("x", f"n rows of {p} desired displacements"),
                    ("u", f"n rows of {p} commands (may be the same array as x)", "out"),
                    ("n", "the number of samples"),
                ],
            ),
            f"void {name}_process({ptr},{more}const {real} *x, {real} *u, size_t n)",
        ),
    ]
    entries = [(i, j, e.name) for i, j, e in _nonzero(mimo)]
    ctx = {
        "file": f"{name}.h",
        "brief": f"{p} x {p} MIMO feedforward {name}: the C API of {name}.c.",
        "name": name,
        "macro": macro_prefix(name),
        "p": p,
        "entries": entries,
        "first": entries[0][2],
        "rows": _rows(mimo),
        "zero": printer.literal(0.0),
        "fs_literal": printer.double(mimo.fs),
        "functions": functions,
    }
    files = _entry_files(mimo, "c", precision)
    for template, out in zip(C_TEMPLATES, (f"{name}.h", f"{name}.c")):
        banner = printer.banner(_banner(mimo, template))
        files[out] = render_template(template, banner=banner, **ctx)
    return files


def render_python(mimo, *, precision="double", report=None, realization=None) -> dict:
    """``{"<name>.py"}`` of the unit plus every entry's module (standard library, double).

    Parameters
    ----------
    mimo : MimoFeedforward
    precision : {"double", "float"}
        Unused: Python floats are double.
    report, realization
        Unused (the uniform generator signature).
    """
    name = check_name(mimo.name)
    printer = PythonPrinter()
    ctx = {
        "name": name,
        "p": mimo.size,
        "fs_literal": printer.literal(mimo.fs),
        "entries": [(e.name, i, j) for i, j, e in _nonzero(mimo)],
        "rows": _rows(mimo),
    }
    files = _entry_files(mimo, "python", "double")
    banner = printer.banner(_banner(mimo, PYTHON_TEMPLATE))
    files[f"{name}.py"] = render_template(PYTHON_TEMPLATE, banner=banner, **ctx)
    return files


REGISTRY = (
    Kind("mimo", check_mimo),
    Generator("mimo", "c", render_c, C_TEMPLATES),
    Generator("mimo", "python", render_python, (PYTHON_TEMPLATE,)),
)
