"""What the analysis offers to choose from, without SciPy or SymPy.

The command line lists these in its options' help and choices; keeping them apart from
:mod:`ffgen.designers.adaptive` and :mod:`ffgen.analysis.offline` lets ``ffgen track --help``
and ``ffgen command --help`` answer without loading those modules' numerics.
"""

__all__ = ["LAWS", "OFFLINE_TOLERANCE"]

LAWS = ("rls", "gradient")
"""Adaptation laws of the adaptive feedforward: recursive least squares, normalized gradient."""
OFFLINE_TOLERANCE = 1e-4
"""Residual RMS over reference RMS that picks the default cut-off of an offline command."""
