"""Controller -> files -> folder: check everything, render every target, write all or none.

One entry point for every controller kind: :func:`render_files` looks the controller's
``kind`` up in the registry (:mod:`ffgen.backends.registry`), runs the kind's check once
(for a feedforward, the precision report of :mod:`ffgen.backends.checks`), then renders each
target's generator of that kind. A warning (:class:`FFGenWarning`, one line) follows the
writing when input noise takes a sizeable part of the command range (``noise_warn_fraction``,
1 %).
"""

from __future__ import annotations

import warnings

from ffgen.backends import registry
from ffgen.backends.bank import make_bank
from ffgen.backends.checks import bank_realization, checked_report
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

TARGETS = tuple(registry.REGISTRY.targets)
"""Target names, in the order their files are rendered and listed."""


def resolve_targets(targets, kind: str = "feedforward") -> list:
    """Validated target names in the registry's order, with the targets they require.

    Parameters
    ----------
    targets : list of str or str
        Names, or a comma-separated string.
    kind : str
        The controller kind they are for (``"feedforward"``, ``"bank"``, ...): each target
        must have a generator of that kind.

    Returns
    -------
    list of str

    Raises
    ------
    CodegenError
        No target, an unknown one, or one without a generator of ``kind``.
    """
    table = registry.REGISTRY
    names = tuple(table.targets)
    if isinstance(targets, str):
        targets = targets.split(",")
    wanted = [str(t).strip() for t in targets]
    if not wanted or any(not t for t in wanted):
        raise CodegenError("no target given; choose from " + ", ".join(names))
    unknown = [t for t in wanted if t not in table.targets]
    if unknown:
        raise CodegenError(f"unknown target {unknown[0]!r}; choose from " + ", ".join(names))
    for t in list(wanted):
        wanted.extend(table.targets[t].requires)
    supported = table.targets_of(kind)
    missing = [t for t in wanted if t not in supported]
    if missing:
        raise CodegenError(
            f"no {kind} code for target {missing[0]!r}; a {kind} has the targets "
            + ", ".join(supported)
            + f" (--target {','.join(supported)})"
        )
    return [t for t in names if t in wanted]


def render_files(
    controller,
    targets,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Render every target of one controller into one ``{file name: text}`` dict.

    Parameters
    ----------
    controller : Controller
        Any registered kind (a DiscreteFeedforward, SourcedFeedforward, Bank,
        AdaptiveFeedforward, LQGController, FeedforwardLQG).
    targets : list of str or str
        See :func:`resolve_targets`.
    precision : {"double", "float"}
    force_float : bool
        Generate float code even when the precision report refuses it.
    options : PrecisionOptions, optional
        Assumptions and bounds of the precision report.
    realization : {"direct", "difference"}, optional
        Default: the kind's check decides (the report's choice).
    force_precision : bool
        Generate even when the predicted error exceeds the bound or the noise saturates.

    Returns
    -------
    tuple
        ``(files, report)``: ``report`` is what the kind's check returned (a
        PrecisionReport, a bank's tuple of them, or None).

    Raises
    ------
    CodegenError
        A bad name, an unknown target, a refused float request, a refused precision or two
        targets that disagree on a file.
    """
    table = registry.REGISTRY
    kind = controller.kind
    if kind not in table.kinds:
        raise CodegenError(f"no code generation for controllers of kind {kind!r}")
    names = resolve_targets(targets, kind)
    report, realization = table.kinds[kind].check(
        controller,
        precision=precision,
        force_float=force_float,
        options=options,
        realization=realization,
        force_precision=force_precision,
    )
    files = {}
    for target in names:
        generator = table.generators[(kind, target)]
        rendered = generator.render(
            controller, precision=precision, report=report, realization=realization
        )
        for fname, text in rendered.items():
            if fname in files and files[fname] != text:
                raise CodegenError(f"targets disagree on the content of {fname!r}")
            files[fname] = text
    return files, report


def render_bank_files(name, designs, labels, targets=("c",), **options):
    """One C unit of a bank of designs, after the checks of every design.

    Parameters
    ----------
    name : str
        Name of the unit.
    designs : sequence of DiscreteFeedforward
    labels : sequence of str
        One per design.
    targets : list of str or str
        The targets of a bank (``c``).
    **options
        As for :func:`render_files`.

    Returns
    -------
    tuple
        ``(files, reports)``, one report per design.
    """
    files, reports = render_files(make_bank(name, designs, labels), targets, **options)
    return files, list(reports)


def warn_noise(report, name: str) -> None:
    """Warn (:class:`FFGenWarning`) when input noise is a sizeable part of the D/A range.

    Parameters
    ----------
    report : PrecisionReport
    name : str
        The design's name, in the message.
    """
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
    ff : DiscreteFeedforward or SourcedFeedforward
        The design; its ``name`` names files and symbols (a C identifier, not a keyword).
    targets : list of str or str
        Any of :data:`TARGETS` ("c", "sfunction", "python", "mex", "fmu"); "sfunction" and
        "mex" require "c" since they include ``<name>.h``.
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
