"""The numbers of the bad-data policy (docs/safety.md) that the Python models and the code
generators share: default input limits, the adaptive update's bound and the status bits.

A displacement input is bad beyond :data:`LIMIT_M` (the largest displacement the simulation
accepts, :data:`ffgen.analysis.simulate.MAX_DISPLACEMENT_M`); the k-th time derivative beyond
``L (2 fs)^k`` (a displacement bounded by L moves at most 2 L per sample, so each difference
quotient at most doubles the bound per order).
"""

from __future__ import annotations

__all__ = [
    "LIMIT_M",
    "REG_LIMIT",
    "STATUS_BITS",
    "BAD_INPUT",
    "BAD_COMMAND",
    "CLIPPED",
    "BAD_DESIGN",
    "SKIPPED_UPDATE",
    "input_limits",
    "is_bad",
]

LIMIT_M = {"double": 1e100, "float": 1e15}
"""Default limit of a displacement input, per arithmetic type: in double the simulation's
MAX_DISPLACEMENT_M (not imported: simulate imports the adaptive step, which imports this;
tests/backends/test_bad_data.py checks they agree); in float, far enough below FLT_MAX that its
derivatives at the highest supported order and rate stay finite."""

REG_LIMIT = 1e150
"""The adaptive update runs only when the error and every regressor are within this bound:
then no product of either law can overflow."""

STATUS_BITS = (
    ("BAD_INPUT", 1, "an input sample of this step was bad: its last good value was used"),
    ("BAD_COMMAND", 2, "the computed command was not finite: the step was discarded"),
    ("CLIPPED", 4, "the command was clipped to +-u_limit"),
    ("BAD_DESIGN", 8, "the selected design index was out of range: design 0 was selected"),
    ("SKIPPED_UPDATE", 16, "an adaptation update would have made theta non-finite: skipped"),
)
"""The bits of ``status`` (the flags of the last step), the same in every target."""

BAD_INPUT, BAD_COMMAND, CLIPPED, BAD_DESIGN, SKIPPED_UPDATE = (b for _, b, _ in STATUS_BITS)


def input_limits(orders, fs: float, precision: str = "double") -> list[float]:
    """The default limit of each input: ``L (2 fs)^k`` for the k-th derivative of a displacement.

    Parameters
    ----------
    orders : sequence of int
        The derivative order of each input (0: a displacement).
    fs : float
        Sampling rate in Hz.
    precision : {"double", "float"}
    """
    return [LIMIT_M[precision] * (2.0 * fs) ** k for k in orders]


def is_bad(value: float, limit: float) -> bool:
    """True for a sample that is not finite or beyond ``±limit`` (NaN fails the comparison).

    Parameters
    ----------
    value : float
    limit : float
    """
    return not -limit <= value <= limit
