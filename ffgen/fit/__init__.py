"""CasADi fits of discrete controllers to the inverse (Eqs. 36-37) -> DiscreteFeedforward.

Modules: :mod:`~ffgen.fit.fitting` (the :func:`fit` driver and its record),
:mod:`~ffgen.fit.target` (what is fitted: plants, FRF, delay, band and grid),
:mod:`~ffgen.fit.fir` and :mod:`~ffgen.fit.iir` (the two controller shapes),
:mod:`~ffgen.fit.sanathanan_koerner` (the linearized rational least squares shared with
:mod:`ffgen.identify`), :mod:`~ffgen.fit.solver` (Ipopt options, success, the record of every
run, single-threaded BLAS), :mod:`~ffgen.fit.budget` (the work a fit may need, refused beyond
its limits, and the progress bar).
"""

from ffgen.fit.fitting import OBJECTIVES, fit, fit_fir, fit_iir
from ffgen.fit.target import FitTarget, build_target, default_band, relative_errors

__all__ = [
    "fit",
    "fit_fir",
    "fit_iir",
    "OBJECTIVES",
    "FitTarget",
    "build_target",
    "default_band",
    "relative_errors",
]
