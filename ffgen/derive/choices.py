"""What a design offers to choose from, without SymPy.

The command line lists these in its options' help and choices; keeping them apart from
:mod:`ffgen.derive.design` and :mod:`ffgen.derive.sources` (which load SymPy) lets ``ffgen
design --help`` answer without loading the derivation.
"""

__all__ = ["METHODS", "DISCRETIZATIONS", "MAX_GIVEN"]

METHODS = ("bdm", "cdm", "lowpass", "proper")
"""How the improper inverse is made causal."""
DISCRETIZATIONS = ("tustin", "matched")
"""How the proper parts are discretized."""
MAX_GIVEN = 3
"""Highest derivative of x an integrator may provide to a derivative-source design."""
