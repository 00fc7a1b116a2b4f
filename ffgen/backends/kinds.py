"""The feedforward kinds of the registry: a single design and a derivative-sourced one.

Both are checked by the precision report (:func:`ffgen.backends.checks.checked_report`);
the bank, adaptive, LQG and FF+LQG kinds are declared by their own packages.
"""

from __future__ import annotations

from ffgen.backends.checks import checked_report
from ffgen.backends.protocol import Kind

__all__ = ["REGISTRY"]

REGISTRY = (Kind("feedforward", checked_report), Kind("sourced", checked_report))
