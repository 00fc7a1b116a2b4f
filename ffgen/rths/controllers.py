"""Controllers of the benchmark loop and the code they run as.

Every linear filter of a controller is a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
at 4096 Hz and runs as the code ffgen emits for it: the C of :mod:`ffgen.backends.c` (and of
:mod:`ffgen.backends.lqg` for the LQG), compiled into the loop, or the Python module of
:mod:`ffgen.backends.python`. A small glue (C from ``templates/rths/``, and the same steps in
Python; :mod:`ffgen.rths.glue`) wires the filters and the benchmark's 18-bit converters
(``AD``: clip then quantize; ``DA``: quantize then clip).

Each kind is a class of :mod:`ffgen.rths.kinds`, registered by name; this module gives their
constructors:

:func:`sample` (:class:`~ffgen.rths.kinds.sample.Sample`)
    the benchmark's, reproduces its Table 3: PI plus phase lead.
:func:`ideal` (:class:`~ffgen.rths.kinds.ideal.Ideal`)
    a perfect transfer system: no controller, x_e = y at every instant (see the loop).
:func:`feedforward` (:class:`~ffgen.rths.kinds.feedforward.Feedforward`)
    an ffgen design, a fit, or an external b, a, single- or multi-input, with an optional PI
    or LQG feedback.
:func:`adaptive` (:class:`~ffgen.rths.kinds.adaptive.Adaptive`)
    an adaptive feedforward (:mod:`ffgen.rths.adaptive_loop`).

``auto`` (:class:`~ffgen.rths.kinds.auto.Auto`) is made from its name only
(:func:`ffgen.rths.controller`).
"""

from __future__ import annotations

from ffgen.rths.filters import LEAD, PI_GAINS, tustin_first_order
from ffgen.rths.kinds.adaptive import Adaptive
from ffgen.rths.kinds.base import ControllerCode, LoopController
from ffgen.rths.kinds.feedforward import FEEDBACKS, Feedforward
from ffgen.rths.kinds.ideal import Ideal
from ffgen.rths.kinds.sample import Sample

__all__ = [
    "Controller",
    "sample",
    "ideal",
    "feedforward",
    "adaptive",
    "ControllerCode",
    "build_code",
    "tustin_first_order",
    "LEAD",
    "PI_GAINS",
    "FEEDBACKS",
]

Controller = LoopController
"""The base class of every loop controller kind."""


def sample() -> Sample:
    """The benchmark's sample controller: PI plus phase lead."""
    return Sample()


def ideal() -> Ideal:
    """A perfect transfer system (x_e = y at every instant): the floor of J2 and J4."""
    return Ideal()


def feedforward(
    ff,
    feedback: str | None = None,
    *,
    label: str | None = None,
    pi_gains=PI_GAINS,
    lqg=None,
    plant=None,
) -> Feedforward:
    """A feedforward controller (desired displacement in m -> command in V) at 4096 Hz.

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        Designed at fs = 4096 Hz (anything else is refused); a SourcedFeedforward reads
        x, x' and x'' (at most) of the specimen floor.
    feedback : {None, "pi", "lqg"}
        Feedback added to the feedforward command (Fig. 3 of the paper).
    label : str, optional
        Default: the design's name, with "+pi" or "+lqg".
    pi_gains : (float, float)
        Kp, Ki of the PI feedback (default the sample controller's 2 and 95).
    lqg : LQGController, optional
        The LQG; by default designed with :func:`ffgen.designers.lqg.design_lqg` on ``plant``.
    plant : Plant, optional
        Model for the LQG design: default the design's own plant, else the nominal control
        plant.
    """
    return Feedforward.create(ff, feedback, label=label, pi_gains=pi_gains, lqg=lqg, plant=plant)


def adaptive(adf, *, label: str | None = None) -> Adaptive:
    """An adaptive feedforward controller (:func:`ffgen.rths.adaptive_loop.loop_adaptive` makes
    one tuned for the loop).

    Parameters
    ----------
    adf : AdaptiveFeedforward
        Designed at fs = 4096 Hz, reading at most x, x', x'' (``given`` <= 2).
    label : str, optional
        Default: ``adaptive``.
    """
    return Adaptive.create(adf, label=label)


def build_code(ctrl: LoopController) -> ControllerCode:
    """Render the controller's filters with ffgen's backends and write the glue.

    Parameters
    ----------
    ctrl : Controller
        Any loop controller.
    """
    return ctrl.code()
