"""The adaptive feedforward of the command line, shared by ``generate``, ``track`` and ``rths``.

``--adaptive`` turns the design into :func:`ffgen.designers.adaptive.design_adaptive` of the
same plant, fs and accuracy; the other options (declared by
:func:`ffgen.cli.arguments.add_adaptive_arguments`) tune it. Every value is checked by
``design_adaptive`` (a :class:`~ffgen.errors.DesignError`: one line, exit 2).
"""

from __future__ import annotations

from ffgen.designers.adaptive import design_adaptive

__all__ = ["adaptive_from_args", "adaptive_kwargs"]


def adaptive_kwargs(args) -> dict:
    """The tuning given on the command line, as ``design_adaptive`` keywords.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options (the adaptive ones; missing ones count as not given).
    """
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
    """The adaptive feedforward of a DesignSpec with the command line's tuning.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.
    spec : DesignSpec
        The design settings (plant, fs, name, accuracy, derivative sources).
    """
    return design_adaptive(
        spec.plant,
        spec.fs,
        accuracy=spec.accuracy,
        given=spec.given or 0,
        name=spec.name,
        **adaptive_kwargs(args),
    )
