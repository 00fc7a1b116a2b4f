"""System identification (:mod:`ffgen.identify`): test records -> frequency response -> Plant.

Modules: :mod:`~ffgen.identify.frf` (H1 Welch estimate, averaging),
:mod:`~ffgen.identify.rational` (rational fit with stable poles),
:mod:`~ffgen.identify.identification` (the pipeline and its result),
:mod:`~ffgen.identify.plot` (the Fig. 8 style figure). The names below load their module on
first use (SciPy, CasADi and Matplotlib only when needed).

Identification
--------------
   identify              -- records -> H1 estimates -> one rational Plant per record
   identify_frf          -- a measured frequency response -> a rational Plant
   IdentificationResult  -- the estimate, the model and its fit figures
   LOW_COHERENCE         -- coherence below which a frequency point is flagged

Frequency responses
-------------------
   FRFEstimate           -- H1 estimate of a record with its coherence
   estimate_frf          -- H1 (Welch) estimate of a record
   default_segment       -- Welch segment length: the power of two nearest 2 s
   average_frfs          -- the averaged frequency response of several estimates

Rational fits
-------------
   RationalFit           -- a rational model fitted to a frequency response
   fit_rational          -- rational fit with stable poles (Levy/SK start, CasADi refinement)
   WEIGHTINGS            -- fit weights: coherence or none
   MAX_POLES             -- largest number of poles a fit accepts

Figures
-------
   plot_identification   -- the Fig. 8 style figure of identification results
"""

from ffgen.lazy import attach

__getattr__, __dir__, __all__ = attach(
    __name__,
    {
        "identification": ("identify", "identify_frf", "IdentificationResult", "LOW_COHERENCE"),
        "frf": ("FRFEstimate", "estimate_frf", "default_segment", "average_frfs"),
        "rational": ("RationalFit", "fit_rational", "WEIGHTINGS", "MAX_POLES"),
        "plot": ("plot_identification",),
    },
)
