"""Targets -> files -> folder: check everything, render every backend, write all or nothing.

Before anything is rendered, the design's precision report decides (see
:mod:`ffgen.analysis.precision`): float is refused when the input's own rounding through the
noise gain is too large (``force_float`` overrides), the realization defaults to the direct
form unless its predicted error exceeds the bound, code whose predicted error still exceeds
it is refused, and so is code whose command noise would saturate the D/A: 3 x its predicted
RMS at or above the D/A half-range (:func:`~ffgen.analysis.precision_rules.check_noise`;
``force_precision`` overrides both). A warning (:class:`FFGenWarning`, one line) follows the
writing when input noise takes a sizeable part of the command range
(``noise_warn_fraction``, 1 %).
"""

from __future__ import annotations

import warnings

from ffgen.analysis.precision import precision_report
from ffgen.analysis.precision_rules import check_error, check_float, check_noise
from ffgen.backends import c as c_backend
from ffgen.backends.base import check_precision, check_realization
from ffgen.backends.registry import BACKENDS
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError, FFGenWarning
from ffgen.files.atomic import write_files

__all__ = [
    "TARGETS",
    "resolve_targets",
    "render_files",
    "render_bank_files",
    "generate",
    "checked_report",
    "bank_realization",
    "warn_noise",
]

TARGETS = tuple(BACKENDS)
"""Target names, in the order their files are rendered and listed."""


def resolve_targets(targets) -> list:
    """Validated target names in the order of ``TARGETS``, with the targets they require.

    ``targets`` is a list of names or a comma-separated string.
    """
    if isinstance(targets, str):
        targets = targets.split(",")
    wanted = [str(t).strip() for t in targets]
    if not wanted or any(not t for t in wanted):
        raise CodegenError("no target given; choose from " + ", ".join(TARGETS))
    unknown = [t for t in wanted if t not in BACKENDS]
    if unknown:
        raise CodegenError(f"unknown target {unknown[0]!r}; choose from " + ", ".join(TARGETS))
    for t in list(wanted):
        wanted.extend(BACKENDS[t].requires)
    return [t for t in TARGETS if t in wanted]


def checked_report(
    ff,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """``(report, realization)`` of a design after the precision checks.

    ``ff`` is a DiscreteFeedforward or a SourcedFeedforward (judged by its worst part, noise
    through each input's part). Raises :class:`~ffgen.errors.PrecisionError` for refused
    float (unless ``force_float``), a predicted error above the bound or a command noise that
    saturates the D/A (unless ``force_precision``).
    """
    check_name(ff.name)
    check_precision(precision)
    if realization is not None:
        check_realization(realization)
    report = precision_report(ff, options)
    if precision == "float":
        check_float(report, ff.name, force_float)
    realization = realization or report.default_realization(precision)
    check_error(report, ff.name, precision, realization, force_precision)
    check_noise(report, ff.name, force_precision)
    return report, realization


def render_files(
    ff,
    targets,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Render every target into one ``{file name: text}`` dict, after all checks.

    Returns ``(files, report)``; raises CodegenError for a bad name, an unknown target, a
    refused float request, a refused precision or two targets that disagree on a file.
    ``realization`` (``"direct"`` or ``"difference"``; default: the report's choice) goes to
    every backend that accepts it.
    """
    names = resolve_targets(targets)
    report, realization = checked_report(
        ff,
        precision=precision,
        force_float=force_float,
        options=options,
        realization=realization,
        force_precision=force_precision,
    )
    files = {}
    for target in names:
        backend = BACKENDS[target]
        extra = {"realization": realization} if "realization" in backend.accepts else {}
        for fname, text in backend.render(ff, precision=precision, report=report, **extra).items():
            if fname in files and files[fname] != text:
                raise CodegenError(f"targets disagree on the content of {fname!r}")
            files[fname] = text
    return files, report


def render_bank_files(
    name,
    designs,
    labels,
    targets=("c",),
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """One C unit of a bank of designs (:func:`ffgen.backends.c.render_bank`), after the
    checks of every design; returns ``(files, reports)``. Only target ``c`` takes a bank."""
    if [t for t in resolve_targets(targets) if t != "c"]:
        raise CodegenError("a bank generates one C unit: give --target c")
    checked = [
        checked_report(
            ff,
            precision=precision,
            force_float=force_float,
            options=options,
            realization=realization,
            force_precision=force_precision,
        )
        for ff in designs
    ]
    reports = [r for r, _ in checked]
    if realization is None:
        realization = bank_realization(reports, precision)
        for ff, report in zip(designs, reports):
            check_error(report, ff.name, precision, realization, force_precision)
    files = c_backend.render_bank(
        name, designs, labels, precision=precision, reports=reports, realization=realization
    )
    return files, reports


def bank_realization(reports, precision: str) -> str:
    """One realization for a bank: "difference" when any design's report asks for it."""
    return (
        "difference"
        if any(r.default_realization(precision) == "difference" for r in reports)
        else "direct"
    )


def warn_noise(report, name: str) -> None:
    """Warn (:class:`FFGenWarning`) when input noise is a sizeable part of the D/A range."""
    text = report.warning_text(name)
    if text:
        warnings.warn(text, FFGenWarning, stacklevel=3)


def generate(
    ff,
    targets,
    out_dir,
    *,
    force=False,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
) -> list:
    """Render ``targets`` for ``ff`` and write them into ``out_dir`` (all files or none).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; its ``name`` names files and symbols (a C identifier, not a keyword).
    targets : list of str or str
        Any of :data:`TARGETS` ("c", "sfunction", "python", "mex"); "sfunction" and "mex"
        require "c" since they include ``<name>.h``.
    out_dir : path-like
        Folder, created if missing.
    force : bool
        Overwrite existing files that differ (otherwise refuse before writing anything).
    precision : {"double", "float"}
    force_float : bool
        Generate float code even when the precision report refuses it.
    options : ffgen.analysis.precision.PrecisionOptions, optional
        Assumptions and bounds of the precision report printed in the header.
    realization : {"direct", "difference"}, optional
        How the step is evaluated; by default the precision report's choice.
    force_precision : bool
        Generate even when the predicted error exceeds the bound or the command noise
        saturates the D/A.

    Returns
    -------
    list of pathlib.Path
        Every generated file (written, or already identical).
    """
    files, report = render_files(
        ff,
        targets,
        precision=precision,
        force_float=force_float,
        options=options,
        realization=realization,
        force_precision=force_precision,
    )
    paths = write_files(out_dir, files, force=force).paths
    warn_noise(report, ff.name)
    return paths
