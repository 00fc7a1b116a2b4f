"""Targets -> files -> folder: check everything, render every backend, write all or nothing."""

from __future__ import annotations

from ffgen.analysis.precision import check_float, precision_report
from ffgen.backends.base import check_precision
from ffgen.backends.registry import BACKENDS
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError
from ffgen.files.atomic import write_files

__all__ = ["TARGETS", "resolve_targets", "render_files", "generate"]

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


def render_files(ff, targets, *, precision="double", force_float=False, options=None):
    """Render every target into one ``{file name: text}`` dict, after all checks.

    Returns ``(files, report)``; raises CodegenError for a bad name, an unknown target, a
    refused float request or two targets that disagree on a file.
    """
    check_name(ff.name)
    check_precision(precision)
    names = resolve_targets(targets)
    report = precision_report(ff, options)
    if precision == "float":
        check_float(report, ff.name, force_float)
    files = {}
    for target in names:
        for fname, text in BACKENDS[target].render(ff, precision=precision,
                                                   report=report).items():
            if fname in files and files[fname] != text:
                raise CodegenError(f"targets disagree on the content of {fname!r}")
            files[fname] = text
    return files, report


def generate(ff, targets, out_dir, *, force=False, precision="double", force_float=False,
             options=None) -> list:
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
        Assumptions of the precision report printed in the header.

    Returns
    -------
    list of pathlib.Path
        Every generated file (written, or already identical).
    """
    files, _ = render_files(ff, targets, precision=precision, force_float=force_float,
                            options=options)
    return write_files(out_dir, files, force=force).paths
