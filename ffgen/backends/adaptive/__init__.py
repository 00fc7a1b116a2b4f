"""Code generation of the adaptive feedforward (:mod:`ffgen.analysis.adaptive`).

``render(adf, targets, precision="double")`` returns ``{file name: text}`` for the targets
``c`` (``<name>.h`` / ``<name>.c``), ``python`` (``<name>.py``), ``sfunction``
(``<name>_sfun.c`` and its build script) and ``mex`` (``<name>_mex.c`` and its build script).
Every target implements the step of :class:`~ffgen.analysis.adaptive_step.AdaptiveRunner` in its
order of operations, so the C and the Python module agree with it to rounding (in practice to
the bit, with the C built without FMA contraction). The square roots of the RLS law are
:func:`ffgen.analysis.adaptive_step.newton_sqrt`, written out in each target: the C calls no
library function at all. Only double is supported: recursive least squares in float loses the
covariance's definiteness within seconds at kHz rates.
"""

from __future__ import annotations

from ffgen.backends.adaptive import c, matlab, python
from ffgen.backends.adaptive.c import render_c
from ffgen.backends.adaptive.matlab import render_matlab
from ffgen.backends.adaptive.python import render_python
from ffgen.backends.base import check_precision
from ffgen.errors import CodegenError

__all__ = ["render", "TARGETS", "TEMPLATES"]

TARGETS = ("c", "python", "sfunction", "mex")
"""The targets of an adaptive feedforward, in the order files are rendered."""

TEMPLATES = python.TEMPLATES + c.TEMPLATES + matlab.TEMPLATES
"""The templates the targets render, relative to the templates folder."""


def render(adf, targets=TARGETS, precision: str = "double") -> dict:
    """Generated files of ``adf`` as ``{file name: text}``.

    Parameters
    ----------
    adf : AdaptiveFeedforward
    targets : iterable of str
        Among :data:`TARGETS` (``sfunction`` and ``mex`` include the C core, which is
        rendered with them).
    precision : {"double"}
        Arithmetic of the C; "float" is refused.

    Returns
    -------
    dict

    Raises
    ------
    CodegenError
        An unknown target or precision "float".
    """
    check_precision(precision)
    if precision != "double":
        raise CodegenError(
            "the adaptive feedforward is generated in double only: RLS in float is fragile"
        )
    targets = list(targets)
    unknown = [t for t in targets if t not in TARGETS]
    if unknown:
        raise CodegenError(
            f"unknown target(s) for the adaptive feedforward: {', '.join(unknown)}; "
            f"choose from {', '.join(TARGETS)}"
        )
    files = {}
    if {"c", "sfunction", "mex"} & set(targets):
        files.update(render_c(adf))
    if "python" in targets:
        files.update(render_python(adf))
    files.update(render_matlab(adf, targets))
    return files
