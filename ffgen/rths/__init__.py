"""The RTHS benchmark closed loop with emitted controllers.

The virtual real-time hybrid simulation of Silva et al. (2020): a 3-story frame split into a
numerical substructure and a one-floor specimen driven by a servo-hydraulic actuator (the
control plant), with sensor noise, 18-bit converters and the force fed back one sample late,
at 4096 Hz (see docs/rths.md). Controllers run as the code ffgen emits (compiled C, else the
generated Python).

Examples
--------
>>> from ffgen import rths
>>> rths.control_plant().n_poles
5
>>> result = rths.evaluate(["sample", "ideal"], case=2)
>>> [round(c["nominal"]["J"][3], 1) for c in result.controllers]
[33.1, 2.9]
"""

from ffgen.rths.adaptive_loop import adaptive_summary, loop_adaptive
from ffgen.rths.benchmark import Benchmark, controller, design_controller, evaluate, make_setup
from ffgen.rths.controllers import Controller, adaptive, feedforward, ideal, sample
from ffgen.rths.evaluation import J_NAMES, criteria
from ffgen.rths.external import external_feedforward
from ffgen.rths.frames import (
    CASES,
    MOTIONS,
    Frame,
    GroundMotion,
    load_case,
    load_motion,
)
from ffgen.rths.model import (
    CAPACITY_N,
    FS,
    NOMINAL,
    PERTURBATION_STD,
    Parameters,
    control_plant,
    draw_parameters,
)
from ffgen.rths.names import parse_name

__all__ = [
    "evaluate",
    "Benchmark",
    "controller",
    "parse_name",
    "design_controller",
    "make_setup",
    "Controller",
    "sample",
    "ideal",
    "feedforward",
    "adaptive",
    "loop_adaptive",
    "adaptive_summary",
    "criteria",
    "J_NAMES",
    "external_feedforward",
    "Frame",
    "GroundMotion",
    "load_case",
    "load_motion",
    "CASES",
    "MOTIONS",
    "FS",
    "NOMINAL",
    "CAPACITY_N",
    "PERTURBATION_STD",
    "Parameters",
    "control_plant",
    "draw_parameters",
    "write_figures",
]


def write_figures(bench, out_dir) -> list:
    """PNG figures of a result into ``out_dir``; see :func:`ffgen.rths.figures.write_figures`.

    Imported lazily: it needs matplotlib.

    Parameters
    ----------
    bench : Benchmark
        A result of :func:`evaluate` (with its nominal traces).
    out_dir : str or Path
        Folder for the PNG files (created if missing).
    """
    from ffgen.rths.figures import write_figures as _write

    return _write(bench, out_dir)
