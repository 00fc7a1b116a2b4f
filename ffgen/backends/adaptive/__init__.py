"""Code generation of the adaptive feedforward (:mod:`ffgen.designers.adaptive`), kind
``"adaptive"`` of the registry.

Its generators give the targets ``c`` (``<name>.h`` / ``<name>.c``), ``python``
(``<name>.py``), ``sfunction`` (``<name>_sfun.c`` and its build script) and ``mex``
(``<name>_mex.c`` and its build script). Every target implements the step of
:class:`~ffgen.analysis.adaptive_step.AdaptiveRunner` in its order of operations, so the C and
the Python module agree with it to rounding (in practice to the bit, with the C built without
FMA contraction). The square roots of the RLS law are
:func:`ffgen.analysis.adaptive_step.newton_sqrt`, written out in each target: the C calls no
library function at all. Only double is supported: recursive least squares in float loses the
covariance's definiteness within seconds at kHz rates.
"""

from __future__ import annotations

from ffgen.backends.adaptive import c, matlab, python
from ffgen.backends.adaptive.c import render_build, render_c
from ffgen.backends.adaptive.matlab import render_matlab
from ffgen.backends.adaptive.python import render_python
from ffgen.backends.c.build import BUILD_TEMPLATE
from ffgen.backends.checks import check_precision
from ffgen.backends.protocol import Generator, Kind
from ffgen.derive.naming import check_name
from ffgen.errors import CodegenError

__all__ = ["render", "check_adaptive", "REGISTRY", "TEMPLATES"]

TEMPLATES = python.TEMPLATES + c.TEMPLATES + matlab.TEMPLATES
"""The templates the targets render, relative to the templates folder."""


def check_adaptive(
    adf,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Refuse what the adaptive feedforward cannot be generated in; ``(None, None)``.

    Parameters
    ----------
    adf : AdaptiveFeedforward
    precision : {"double"}
        "float" is refused.
    force_float, options, realization, force_precision
        Accepted for the uniform check; a float RLS is refused whatever they say.
    """
    check_precision(precision)
    if precision != "double":
        raise CodegenError(
            "the adaptive feedforward is generated in double only: RLS in float is fragile"
        )
    check_name(adf.name)
    return None, None


def _sfunction(adf, *, precision="double", report=None, realization=None) -> dict:
    return render_matlab(adf, ("sfunction",))


def _mex(adf, *, precision="double", report=None, realization=None) -> dict:
    return render_matlab(adf, ("mex",))


def _c(adf, *, precision="double", report=None, realization=None) -> dict:
    return {**render_c(adf), **render_build(adf)}


def _python(adf, *, precision="double", report=None, realization=None) -> dict:
    return render_python(adf)


REGISTRY = (
    Kind("adaptive", check_adaptive),
    Generator("adaptive", "c", _c, (*c.TEMPLATES, BUILD_TEMPLATE)),
    Generator("adaptive", "python", _python, python.TEMPLATES),
    Generator("adaptive", "sfunction", _sfunction, matlab.TEMPLATES),
    Generator("adaptive", "mex", _mex, matlab.TEMPLATES),
)


def render(adf, targets=None, precision: str = "double") -> dict:
    """Generated files of ``adf`` as ``{file name: text}`` (through the registry).

    Parameters
    ----------
    adf : AdaptiveFeedforward
    targets : iterable of str, optional
        Default: every target of the kind ``adaptive`` (``sfunction`` and ``mex`` include
        the C core, which is rendered with them).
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
    # the registry imports this package
    from ffgen.backends.generate import render_files
    from ffgen.backends.registry import REGISTRY

    if targets is None:
        targets = REGISTRY.targets_of("adaptive")
    return render_files(adf, list(targets), precision=precision)[0]
