"""The registry of code generation: (controller kind x target), one line per package.

Each package declares its :class:`~ffgen.backends.protocol.Target`, its
:class:`~ffgen.backends.protocol.Kind` and its generators in a ``REGISTRY`` tuple; the order of
the packages here is the order in which targets are rendered and listed. A new target or a new
controller kind is one package and one line here.
"""

from contextlib import contextmanager

from ffgen.backends import adaptive, bank, c, fmu, kinds, lqg, mex, mimo, python, sfunction
from ffgen.backends.protocol import Registry

__all__ = ["REGISTRY", "PACKAGES", "extended"]

PACKAGES = (
    kinds,  # feedforward, sourced
    bank,  # bank
    c,
    sfunction,
    python,
    mex,
    fmu,
    adaptive,  # adaptive: c, python, sfunction, mex
    lqg,  # lqg: c, python; feedforward_lqg: c
    mimo,  # mimo: c, python
)
"""The packages, in the order of their targets."""

REGISTRY = Registry(*PACKAGES)
"""Targets, kinds and generators of :data:`PACKAGES`."""


@contextmanager
def extended(*packages):
    """The registry with further packages while the ``with`` block runs (a lab's own target
    or controller kind, a test's toy); yields the extended :class:`Registry`.

    Parameters
    ----------
    *packages : module or object
        Each with a ``REGISTRY`` tuple, as the packages of :data:`PACKAGES`.
    """
    global REGISTRY
    saved = REGISTRY
    REGISTRY = Registry(*PACKAGES, *packages)
    try:
        yield REGISTRY
    finally:
        REGISTRY = saved
