"""What the code is generated in: the precision and realization choices and their checks.

Before anything is rendered, the design's precision report decides (see
:mod:`ffgen.analysis.precision`): float is refused when the input's own rounding through the
noise gain is too large (``force_float`` overrides), the realization defaults to the direct
form unless its predicted error exceeds the bound, code whose predicted error still exceeds
it is refused, and so is code whose command noise would saturate the D/A
(:func:`~ffgen.analysis.precision_rules.check_noise`; ``force_precision`` overrides both).
"""

from __future__ import annotations

from ffgen.analysis.precision import REALIZATIONS, precision_report
from ffgen.analysis.precision_rules import check_error, check_float, check_noise
from ffgen.backends.inputs import part_reports
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError

__all__ = [
    "PRECISIONS",
    "REALIZATIONS",
    "check_precision",
    "check_realization",
    "resolve_realization",
    "checked_report",
    "bank_realization",
]

PRECISIONS = ("double", "float")
"""Arithmetic of the emitted code (the type of ``<name>_real``)."""


def check_precision(precision: str) -> str:
    """Return ``precision`` if it is one of :data:`PRECISIONS`, else raise CodegenError.

    Parameters
    ----------
    precision : str
    """
    if precision not in PRECISIONS:
        raise CodegenError(f"unknown precision {precision!r}; choose double or float")
    return precision


def check_realization(realization: str) -> str:
    """Return ``realization`` if it is one of :data:`REALIZATIONS`, else raise CodegenError.

    Parameters
    ----------
    realization : str
    """
    if realization not in REALIZATIONS:
        raise CodegenError(f"unknown realization {realization!r}; choose direct or difference")
    return realization


def resolve_realization(ff, precision: str, report=None, realization=None, options=None):
    """``(report, realization)``: the precision report (computed when not given) and the
    realization (the report's default for ``precision`` when None).

    For a derivative-sourced controller without a report, the report is None and the
    default is "difference" when any input's part asks for it (one realization for the whole
    controller, as for a bank).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
    precision : {"double", "float"}
    report : PrecisionReport, optional
    realization : {"direct", "difference"}, optional
    options : PrecisionOptions, optional
        Assumptions of a report computed here.
    """
    check_precision(precision)
    if ff.kind == "sourced" and report is None:
        if realization is None:
            wanted = [r.default_realization(precision) for r in part_reports(ff, options)]
            realization = "difference" if "difference" in wanted else "direct"
        return None, check_realization(realization)
    report = report if report is not None else precision_report(ff, options)
    realization = realization if realization is not None else report.default_realization(precision)
    return report, check_realization(realization)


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

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        Judged by its worst part, noise through each input's part.
    precision : {"double", "float"}
    force_float : bool
        Generate float even when the report refuses it.
    options : PrecisionOptions, optional
        Assumptions and bounds of the report.
    realization : {"direct", "difference"}, optional
        Default: the report's choice.
    force_precision : bool
        Generate even when the predicted error exceeds the bound or the noise saturates.

    Raises
    ------
    PrecisionError
        Refused float (unless ``force_float``), a predicted error above the bound or a
        command noise that saturates the D/A (unless ``force_precision``).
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


def bank_realization(reports, precision: str) -> str:
    """One realization for a bank: "difference" when any design's report asks for it.

    Parameters
    ----------
    reports : iterable of PrecisionReport
    precision : {"double", "float"}
    """
    return (
        "difference"
        if any(r.default_realization(precision) == "difference" for r in reports)
        else "direct"
    )
