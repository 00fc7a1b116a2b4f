"""Fits (:mod:`ffgen.fit`): CasADi fits of discrete controllers to the inverse (Eqs. 36-37).

A fit produces the same :class:`~ffgen.derive.DiscreteFeedforward` as a derivation, from a
frequency-domain target: the continuous inverse of one or several plants, or of a measured FRF,
optionally with a delay. Modules: :mod:`~ffgen.fit.fitting` (the driver and its record),
:mod:`~ffgen.fit.target` (what is fitted), :mod:`~ffgen.fit.fir` and :mod:`~ffgen.fit.iir` (the
two shapes), :mod:`~ffgen.fit.regularized` (accuracy against command noise),
:mod:`~ffgen.fit.sanathanan_koerner` (the linearized rational least squares shared with
:mod:`ffgen.identify`), :mod:`~ffgen.fit.solver` (Ipopt), :mod:`~ffgen.fit.budget` (the work a
fit may need). The names below load their module on first use (CasADi only when a fit runs).

Fitting
-------
   fit                   -- FIR (taps) or IIR (nb, na) fit of a feedforward controller
   fit_fir               -- FIR fit (Eq. 36)
   fit_iir               -- IIR fit (Eq. 37) with a pole-radius bound
   fit_regularized       -- fit trading in-band accuracy against command noise
   OBJECTIVES            -- least squares or minimax of the relative error
   DEFAULT_RHO           -- default pole-radius bound of an IIR fit

Targets and records
-------------------
   FitTarget             -- what a fit approximates, sampled on its grid
   build_target          -- sample the fit target on its grid
   default_band          -- 0-50 Hz at 2 kHz, scaled with the sampling rate
   relative_errors       -- |G_d H - 1| of a controller against plant-side responses
   SolverRun             -- one Ipopt run of a fit: stage, start, status, cost
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "fitting": ("fit", "fit_fir", "fit_iir", "OBJECTIVES"),
        "regularized": ("fit_regularized",),
        "iir": ("DEFAULT_RHO",),
        "target": ("FitTarget", "build_target", "default_band", "relative_errors"),
        "solver": ("SolverRun",),
    },
)
