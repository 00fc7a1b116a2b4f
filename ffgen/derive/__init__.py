"""Derivation: Plant -> inverse and split (Eqs. 12-13, ZPETC, low-pass) -> stencils ->
discretization -> closed forms -> :class:`~ffgen.derive.feedforward.DiscreteFeedforward`.

Everything here is exact (SymPy, Fractions) until the last rounding to double.

Modules, bottom up: :mod:`~ffgen.derive.polynomials` (coefficient-list arithmetic),
:mod:`~ffgen.derive.parser` (the model-string grammar), :mod:`~ffgen.derive.builtins` (the
paper's models by name), :mod:`~ffgen.derive.plant` (:class:`~ffgen.derive.plant.Plant` and
:func:`~ffgen.derive.plant.as_plant`), :mod:`~ffgen.derive.exact` (Fraction <-> SymPy, the one
rounding to double), :mod:`~ffgen.derive.stencils`, :mod:`~ffgen.derive.inverse`,
:mod:`~ffgen.derive.discretize`, :mod:`~ffgen.derive.closedform`,
:mod:`~ffgen.derive.feedforward`, :mod:`~ffgen.derive.naming` and
:mod:`~ffgen.derive.design`, which runs them all.
"""
