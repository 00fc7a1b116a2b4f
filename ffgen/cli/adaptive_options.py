"""The options of the adaptive feedforward, shared by ``generate``, ``track`` and ``rths``.

``--adaptive`` turns the design into :func:`ffgen.analysis.adaptive.design_adaptive` of the
same plant, fs and accuracy; the other options tune it. Every value is checked by
``design_adaptive`` (a :class:`~ffgen.errors.DesignError`: one line, exit 2).
"""

from __future__ import annotations

import argparse

from ffgen.analysis.adaptive import LAWS, design_adaptive

__all__ = ["add_adaptive_arguments", "adaptive_from_args", "adaptive_kwargs"]


def _pair(text: str) -> tuple:
    try:
        lo, hi = (float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected LOW,HIGH (e.g. 0.2,5)") from None
    return (lo, hi)


def _orders(text: str) -> tuple:
    try:
        return tuple(int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: expected derivative orders 0,1,2") from None


def add_adaptive_arguments(parser) -> None:
    """``--adaptive`` and its tuning options."""
    g = parser.add_argument_group("adaptive feedforward (--adaptive)")
    g.add_argument(
        "--adaptive",
        action="store_true",
        help="adapt the derivative-form inverse online from the measured displacement",
    )
    g.add_argument("--law", choices=LAWS, help="adaptation law (default gradient)")
    g.add_argument("--forgetting", type=float, metavar="L", help="RLS forgetting in (0, 1]")
    g.add_argument("--gain", type=float, metavar="G", help="normalized-gradient gain in (0, 2)")
    g.add_argument("--p0", type=float, metavar="P", help="RLS initial covariance (normalized)")
    g.add_argument(
        "--bounds", type=_pair, metavar="LO,HI", help="bounds of theta / theta0 (default 0.2,5)"
    )
    g.add_argument("--dead-zone", type=float, metavar="E", help="no update below |e| = E")
    g.add_argument(
        "--sensor-noise", type=float, metavar="M", help="RMS noise on x_m (sizes the dead zone)"
    )
    g.add_argument("--filter-hz", type=float, metavar="HZ", help="regression filter cut-off")
    g.add_argument("--adapt", type=_orders, metavar="K,K", help="derivatives adapted (0,1,2,3)")
    g.add_argument(
        "--u-max",
        type=float,
        metavar="U",
        help="command bound (default: 10; in rths the D/A range 3.8 V)",
    )


def adaptive_kwargs(args) -> dict:
    """The tuning given on the command line, as ``design_adaptive`` keywords."""
    names = {
        "law": "law",
        "forgetting": "forgetting",
        "gain": "gain",
        "p0": "p0",
        "bounds": "bounds",
        "dead_zone": "dead_zone",
        "sensor_noise": "sensor_noise_rms",
        "filter_hz": "filter_hz",
        "adapt": "adapt",
        "u_max": "u_max",
    }
    return {
        key: getattr(args, attr)
        for attr, key in names.items()
        if getattr(args, attr, None) is not None
    }


def adaptive_from_args(args, spec):
    """The adaptive feedforward of a DesignSpec with the command line's tuning."""
    return design_adaptive(
        spec.plant,
        spec.fs,
        accuracy=spec.accuracy,
        given=spec.given or 0,
        name=spec.name,
        **adaptive_kwargs(args),
    )
