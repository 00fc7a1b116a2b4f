"""The controller-name grammar of the benchmark loop, shared by ``ffgen rths`` and the Python
API (:func:`ffgen.rths.controller`, :func:`ffgen.rths.evaluate`).

::

    name     := head [ "+" feedback ]
    head     := kind [ ":" argument ]        a registered kind (ffgen.rths.kinds.KINDS)
              | model                        anything else: a feedforward of that model
    feedback := "pi" | "lqg"

Kinds are matched without regard to case (``Sample``); the argument and a model keep theirs.
Examples: ``sample``, ``ideal``, ``bdm2+lqg``, ``avgA+pi``, ``1/(s+1)``, ``design.toml``,
``adaptive:avgA``, ``auto+pi``, ``feedforward:cdm``. A ``+pi`` / ``+lqg`` on a kind that takes
no feedback is refused; a default feedback (``feedback=`` of :func:`resolve`, ``--feedback``)
applies to the kinds that take one and leaves the others alone. Every refusal is one line, an
:class:`~ffgen.errors.RTHSError`.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field, replace

from ffgen.errors import RTHSError
from ffgen.rths.filters import PI_GAINS
from ffgen.rths.kinds import DEFAULT_KIND, KINDS, kind_class
from ffgen.rths.kinds.base import LoopController

__all__ = ["ControllerName", "NameOptions", "parse_name", "resolve", "FEEDBACK_NAMES"]

FEEDBACK_NAMES = ("pi", "lqg")
_SUFFIX = re.compile(r"(.*?)\s*\+\s*(pi|lqg)")


@dataclass(frozen=True)
class ControllerName:
    """A parsed controller name.

    Attributes
    ----------
    text : str
        The whole name as given (stripped), e.g. ``adaptive:avgA`` or ``bdm2+pi``.
    kind : str
        The registry key of its kind.
    argument : str or None
        After ``KIND:``, or the model of a feedforward; None when there is none.
    feedback : {None, "pi", "lqg"}
        From a ``+pi`` / ``+lqg`` suffix.
    """

    text: str
    kind: str
    argument: str | None = None
    feedback: str | None = None

    def label(self, feedback: str | None = None) -> str:
        """The controller's label: the name, with a default ``feedback`` appended.

        Parameters
        ----------
        feedback : {None, "pi", "lqg"}
            The feedback the controller gets (from the suffix or a default).
        """
        return self.text if self.feedback or not feedback else f"{self.text}+{feedback}"


@dataclass(frozen=True)
class NameOptions:
    """What a name leaves open, shared by every controller of a run.

    Attributes
    ----------
    feedback : {None, "pi", "lqg"}
        Default feedback for the kinds that take one, when the name has no suffix.
    pi_gains : (float, float)
        Kp, Ki of the PI feedback.
    design_options : dict
        ``ffgen.design`` keywords for feedforwards named by a model.
    adaptive_options : dict
        ``design_adaptive`` keywords for ``adaptive`` controllers.
    setup : ffgen.rths.runs.Setup or None
        The run (frame, motion) an ``auto`` controller is chosen for.
    load : callable or None
        ``load(argument)`` -> a design read from a file, or None when ``argument`` is no file
        it reads (the command line's TOML files; the Python API designs the model).
    """

    feedback: str | None = None
    pi_gains: tuple = PI_GAINS
    design_options: dict = field(default_factory=dict)
    adaptive_options: dict = field(default_factory=dict)
    setup: object = None
    load: object = None


def parse_name(text) -> ControllerName:
    """Parse a controller name (see the module docstring).

    Parameters
    ----------
    text : str
        The name, e.g. ``"bdm2+lqg"`` or ``"adaptive:avgA"``.

    Returns
    -------
    ControllerName
    """
    if not isinstance(text, str) or not text.strip():
        raise RTHSError(f"unknown controller {text!r}")
    whole = text.strip()
    head, feedback = whole, None
    match = _SUFFIX.fullmatch(whole)
    if match:
        head, feedback = match[1].strip(), match[2]
    if not head:
        raise RTHSError(f"controller {whole!r}: nothing before +{feedback}")
    word, colon, argument = head.partition(":")
    kind = word.strip().lower()
    if kind not in KINDS:
        return ControllerName(whole, DEFAULT_KIND, head, feedback)
    argument = argument.strip() if colon else None
    if colon and not argument:
        raise RTHSError(f"controller {whole!r}: {kind}: needs an argument after the colon")
    return ControllerName(whole, kind, argument, feedback)


def resolve(spec, options: NameOptions | None = None) -> LoopController:
    """The loop controller that ``spec`` names or wraps.

    Parameters
    ----------
    spec : str, LoopController or design object
        A controller name; a controller (returned as it is); or a design one of the kinds
        accepts (a DiscreteFeedforward, a SourcedFeedforward, an AdaptiveFeedforward).
    options : NameOptions, optional
        Defaults and what names leave open.

    Returns
    -------
    LoopController
    """
    options = options or NameOptions()
    if options.feedback not in (None, *FEEDBACK_NAMES):
        raise RTHSError(f"unknown feedback {options.feedback!r}; choose none, pi or lqg")
    if isinstance(spec, LoopController):
        return spec
    if not isinstance(spec, str):
        for kind in KINDS:
            cls = kind_class(kind)
            if cls.accepts(spec):
                feedback = options.feedback if cls.takes_feedback else None
                return cls.from_object(spec, feedback, options)
        raise RTHSError(f"unknown controller {spec!r}")
    name = parse_name(spec)
    cls = kind_class(name.kind)
    if name.feedback and not cls.takes_feedback:
        raise RTHSError(f"controller {name.text!r}: {name.kind} takes no feedback")
    if not cls.takes_feedback:
        options = replace(options, feedback=None)
    return cls.from_name(name, options)
