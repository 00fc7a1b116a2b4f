"""Derivation: Plant -> inverse and split (Eqs. 12-13, ZPETC, low-pass) -> stencils ->
discretisation -> closed forms -> :class:`~ffgen.derive.feedforward.DiscreteFeedforward`.

Everything here is exact (SymPy, Fractions) until the last rounding to double.
"""
