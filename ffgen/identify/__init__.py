"""System identification: test records -> frequency response -> rational Plant.

Modules: :mod:`~ffgen.identify.frf` (H1 Welch estimate, averaging),
:mod:`~ffgen.identify.rational` (rational fit with stable poles),
:mod:`~ffgen.identify.identification` (the :func:`identify` pipeline and its result),
:mod:`~ffgen.identify.plot` (the Fig. 8 style figure).
"""

from ffgen.identify.frf import FRFEstimate, average_frfs, default_segment, estimate_frf
from ffgen.identify.identification import (
    LOW_COHERENCE,
    IdentificationResult,
    identify,
    identify_frf,
)
from ffgen.identify.plot import plot_identification
from ffgen.identify.rational import MAX_POLES, WEIGHTINGS, RationalFit, fit_rational

__all__ = [
    "FRFEstimate",
    "RationalFit",
    "IdentificationResult",
    "estimate_frf",
    "default_segment",
    "average_frfs",
    "fit_rational",
    "identify",
    "identify_frf",
    "plot_identification",
    "WEIGHTINGS",
    "MAX_POLES",
    "LOW_COHERENCE",
]
