"""The controller kinds of the benchmark loop: one class per kind, one registry.

:data:`KINDS` maps a kind's name (the head of a controller name, ``KIND[:ARG][+pi|+lqg]``,
see :mod:`ffgen.rths.names`) to its class, given as ``"module:Class"`` and imported on first
use. Adding a kind is one module with a :class:`~ffgen.rths.kinds.base.LoopController`
subclass (and its glue template, unless it reuses one) plus one line here.
"""

from __future__ import annotations

import importlib

from ffgen.errors import RTHSError

__all__ = ["KINDS", "DEFAULT_KIND", "kind_class", "kind_names"]

KINDS: dict = {
    "sample": "ffgen.rths.kinds.sample:Sample",
    "ideal": "ffgen.rths.kinds.ideal:Ideal",
    "feedforward": "ffgen.rths.kinds.feedforward:Feedforward",
    "adaptive": "ffgen.rths.kinds.adaptive:Adaptive",
    "auto": "ffgen.rths.kinds.auto:Auto",
}
"""Kind name -> its class (or ``"module:Class"``, imported on first use)."""

DEFAULT_KIND = "feedforward"
"""The kind of a name whose head is no kind: a model, an expression in s, a file."""


def kind_class(name: str) -> type:
    """The class of the kind ``name``.

    Parameters
    ----------
    name : str
        A key of :data:`KINDS`.
    """
    try:
        entry = KINDS[name]
    except KeyError:
        raise RTHSError(
            f"unknown controller kind {name!r}; choose {', '.join(kind_names())}"
        ) from None
    if isinstance(entry, str):
        module, _, attr = entry.partition(":")
        entry = getattr(importlib.import_module(module), attr)
        KINDS[name] = entry
    return entry


def kind_names() -> tuple:
    """The registered kind names, in registry order."""
    return tuple(KINDS)
