"""A controller made elsewhere: taps b, a (ascending powers of z^-1) at the loop's 4096 Hz.

It maps the desired displacement (m) to the command (V), as an ffgen feedforward does, and runs
as the code ffgen emits for these taps. The file form (TOML with b, a, fs, name) is read by
:func:`ffgen.config.rths_files.read_external`.
"""

from __future__ import annotations

import math

from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.naming import check_name
from ffgen.errors import FFGenError, RTHSError
from ffgen.rths.model import FS

__all__ = ["external_feedforward", "MAX_TAPS"]

MAX_TAPS = 4096


def _taps(values, what: str) -> tuple:
    if not values or len(values) > MAX_TAPS:
        raise RTHSError(f"{what} must hold 1..{MAX_TAPS} numbers")
    if not all(math.isfinite(v) for v in values):
        raise RTHSError(f"{what} must hold finite numbers")
    return tuple(float(v) for v in values)


def external_feedforward(
    b, a=(1.0,), *, fs: float = FS, name: str = "external", source: str = "external"
) -> DiscreteFeedforward:
    """The controller ``b``, ``a`` as a DiscreteFeedforward (method "external").

    Parameters
    ----------
    b, a : sequence of float
        Numerator and denominator, ascending powers of z^-1 (``a[0]`` must be 1).
    fs : float
        Sampling rate of the taps in Hz (must be the loop's 4096).
    name : str
        The controller's name (a C identifier).
    source : str
        Where the taps come from (recorded in the design's info).
    """
    if fs != FS:
        raise RTHSError(
            f"the controller is for fs = {fs!r} Hz; the benchmark loop runs at {FS:g} Hz"
        )
    b, a = _taps(b, "b"), _taps(a, "a")
    if a[0] != 1.0:
        raise RTHSError(f"a[0] must be 1 (divide b and a by a[0]), got {a[0]!r}")
    try:
        check_name(name)
    except FFGenError as exc:
        raise RTHSError(str(exc)) from None
    return DiscreteFeedforward(
        b=b, a=a, fs=FS, method="external", name=name, info=(("source", source),)
    )
