"""A feedforward controller (an ffgen design, a fit, or an external b, a), with an optional PI
or LQG feedback on the measured displacement.

``x_d = AD(y); u = DA(G_FF x_d + u_fb)``; with derivative sources (a multi-input design, whose
``derivatives`` name x, x', x'') also ``v_d = AD(y')``, ``a_d = AD(y'')`` from the
integrator, each through its own converter, and ``u = DA(G_0 x_d + G_1 v_d + G_2 a_d + u_fb)``.
G_FF maps desired displacement (m) to command (V); the control plant has x_e/u = 1.0075 m/V at
DC and the benchmark's displacement channels count 1 V as 1 m, so a design on the plant needs no
scaling. Feedback (Fig. 3 of the paper) on the measured displacement ``x_q = AD(x_m)``:
``u_fb = LQG(x_d, x_q)`` (:func:`ffgen.designers.lqg.design_lqg`, on the tracking error
``x_q - x_d``) or ``u_fb = PI(x_d - x_q)`` (Tustin, incremental), or none.

Its name (:mod:`ffgen.rths.names`) is anything that is no other kind: ``plant`` (a design of
the nominal control plant), ``bdmN`` (BDM of accuracy N of it), ``cdm``, a built-in model or an
expression in s (designed at 4096 Hz), or a file the caller's loader reads.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from ffgen.backends.lqg import render as render_lqg
from ffgen.derive.design import design
from ffgen.derive.plant import as_plant
from ffgen.designers.lqg import design_lqg
from ffgen.errors import RTHSError
from ffgen.rths.filters import PI_GAINS, companion, pi_increment, tustin_first_order
from ffgen.rths.glue import AD_NAMES, RAW_NAMES
from ffgen.rths.kinds.base import LoopController, instances
from ffgen.rths.model import FS, control_plant

__all__ = ["Feedforward", "FEEDBACKS", "design_controller"]

FEEDBACKS = (None, "pi", "lqg")


def design_controller(model=None, method: str = "bdm", accuracy: int = 2, **options):
    """``ffgen.design`` at 4096 Hz of ``model`` (default: the nominal control plant).

    Parameters
    ----------
    model : Plant-like, optional
        A built-in model name, an expression in s or a Plant.
    method : str
        Design method (``bdm``, ``cdm``, ``lowpass``, ``proper``).
    accuracy : int
        Accuracy order of the method.
    **options
        Further :func:`ffgen.design` keywords.
    """
    plant = control_plant() if model is None else as_plant(model)
    return design(plant, fs=FS, method=method, accuracy=accuracy, **options)


def _light(ff):
    """The design without closed forms (they only annotate the code and cost time to print)."""
    if ff.kind == "sourced":
        return replace(ff, parts=tuple(_light(p) for p in ff.parts))
    return replace(ff, b_closed=None, a_closed=None, symbols=())


def is_linear_feedforward(obj) -> bool:
    """Whether ``obj`` is a linear feedforward: the uniform view ``derivatives`` / ``parts``
    (u = sum_i parts[i](z) x^(derivatives[i])) at a rate ``fs``.

    Parameters
    ----------
    obj : object
        A design object.
    """
    return all(hasattr(obj, attr) for attr in ("derivatives", "parts", "fs", "kind"))


def check_feedforward(ff) -> None:
    """Refuse a feedforward the loop cannot run (RTHSError).

    Parameters
    ----------
    ff : DiscreteFeedforward or SourcedFeedforward
        Must run at 4096 Hz, read at most x, x', x'' and have finite coefficients and no pole at
        z = 1.
    """
    if ff.fs != FS:
        raise RTHSError(
            f"controller {ff.name!r} runs at {ff.fs:g} Hz; the benchmark loop runs "
            f"at {FS:g} Hz (design it with fs=4096)"
        )
    if max(ff.derivatives) > 2:
        raise RTHSError(
            f"controller {ff.name!r} reads derivative {max(ff.derivatives)}; the loop's "
            "integrator provides x, x' and x''"
        )
    for part in ff.parts:
        if not all(math.isfinite(v) for v in tuple(part.b) + tuple(part.a)):
            raise RTHSError(f"controller {ff.name!r} has non-finite coefficients")
        if math.fsum(part.a) == 0.0:
            raise RTHSError(
                f"controller {ff.name!r} has a pole at z = 1 (an integrator); give "
                "the feedforward without it and add --feedback pi"
            )


@dataclass(frozen=True)
class Feedforward(LoopController):
    """A feedforward (desired displacement in m -> command in V) at 4096 Hz, with feedback.

    Build it with :func:`ffgen.rths.controllers.feedforward` (which checks it) or from a name.

    Attributes
    ----------
    label : str
        Shown in tables, JSON ("controller") and figure names.
    feedforward : DiscreteFeedforward or SourcedFeedforward
        The design (its uniform view ``derivatives`` / ``parts``).
    feedback : {None, "pi", "lqg"}
        Feedback added to the feedforward command.
    pi_gains : (float, float)
        Kp, Ki of the feedback PI.
    lqg : LQGController or None
        The LQG feedback.
    """

    feedforward: object = None
    feedback: str | None = None
    pi_gains: tuple = PI_GAINS
    lqg: object = field(default=None, compare=False)

    kind: ClassVar[str] = "feedforward"
    glue: ClassVar[str] = "feedforward"
    takes_feedback: ClassVar[bool] = True
    feedback_role: ClassVar[str] = "fb"

    # -- construction ------------------------------------------------------------------------

    @classmethod
    def create(cls, ff, feedback=None, *, label=None, pi_gains=PI_GAINS, lqg=None, plant=None):
        """A checked feedforward controller (see :func:`ffgen.rths.controllers.feedforward`).

        Parameters
        ----------
        ff : DiscreteFeedforward or SourcedFeedforward
            The design, at 4096 Hz.
        feedback : {None, "pi", "lqg"}
            Feedback added to the feedforward command.
        label : str, optional
            Default: the design's name, with "+pi" or "+lqg".
        pi_gains : (float, float)
            Kp, Ki of the PI feedback.
        lqg : LQGController, optional
            The LQG; by default designed on ``plant``.
        plant : Plant, optional
            Model of the LQG design: default the design's own plant, else the nominal plant.
        """
        if not is_linear_feedforward(ff):
            raise RTHSError(
                f"a feedforward controller must be a DiscreteFeedforward or a "
                f"SourcedFeedforward, got {type(ff).__name__}"
            )
        check_feedforward(ff)
        if feedback not in FEEDBACKS:
            raise RTHSError(f"unknown feedback {feedback!r}; choose none, pi or lqg")
        try:
            kp, ki = (float(v) for v in pi_gains)
        except (TypeError, ValueError):
            raise RTHSError(f"PI gains must be two numbers Kp, Ki, got {pi_gains!r}") from None
        if feedback == "lqg" and lqg is None:
            if plant is None:
                plant = ff.plant if ff.plant is not None else control_plant()
            lqg = design_lqg(plant, FS, name="rths_lqg")
        if lqg is not None and getattr(lqg, "fs", FS) != FS:
            raise RTHSError(f"the LQG feedback runs at {lqg.fs:g} Hz; the loop runs at {FS:g} Hz")
        label = label or ff.name + (f"+{feedback}" if feedback else "")
        return cls(label, ff, feedback, (kp, ki), lqg if feedback == "lqg" else None)

    @classmethod
    def accepts(cls, obj) -> bool:
        """A linear feedforward: anything with the uniform view ``derivatives`` / ``parts``.

        Parameters
        ----------
        obj : object
            A design object.
        """
        return is_linear_feedforward(obj)

    @classmethod
    def from_object(cls, obj, feedback, options):
        """The controller around a design (label: its name, with the feedback).

        Parameters
        ----------
        obj : DiscreteFeedforward or SourcedFeedforward
            The design.
        feedback : {None, "pi", "lqg"}
            Feedback to add.
        options : ffgen.rths.names.NameOptions
            ``pi_gains`` of the PI feedback.
        """
        return cls.create(obj, feedback, pi_gains=options.pi_gains)

    @classmethod
    def from_name(cls, name, options):
        """``plant``, ``bdmN``, ``cdm``, a model, an expression in s, or a file.

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name; ``argument`` is the model (None: the nominal plant).
        options : ffgen.rths.names.NameOptions
            ``design_options`` (``ffgen.design`` keywords), ``pi_gains``, the default
            ``feedback`` and ``load`` (reads a design from a file name, or None).
        """
        feedback = name.feedback or options.feedback
        label = name.label(feedback)
        token = name.argument or "plant"
        ff = options.load(token) if options.load is not None else None
        if ff is None:
            ff = cls._design(token, options.design_options)
        return cls.create(ff, feedback, label=label, pi_gains=options.pi_gains)

    @staticmethod
    def _design(token: str, design_options: dict):
        options = dict(design_options)
        key = token.lower()
        shorthand = re.fullmatch(r"bdm(\d+)|(cdm)", key)
        if shorthand and shorthand[1]:
            options.update(method="bdm", accuracy=int(shorthand[1]))
        elif shorthand:
            options.update(method="cdm")
        return design_controller(None if key == "plant" or shorthand else token, **options)

    # -- code --------------------------------------------------------------------------------

    @property
    def role(self) -> str:
        """``src`` for a multi-input design (one call with x, x', x''), else ``ff``."""
        return "src" if self.feedforward.kind == "sourced" else "ff"

    @property
    def structure(self) -> str:
        """``ff`` or ``src``, with ``+pi`` or ``+lqg``."""
        return self.role + (f"+{self.feedback}" if self.feedback else "")

    @property
    def inputs(self) -> tuple:
        """The derivatives the design reads, in its arguments' order."""
        return tuple(self.feedforward.derivatives)

    def filters(self) -> dict:
        """The design (named rths_ff or rths_src) and the PI increment (rths_fbpi)."""
        parts = {self.role: _light(self.feedforward).with_name(f"rths_{self.role}")}
        if self.feedback == "pi":
            parts["fbpi"] = pi_increment(*self.pi_gains, "rths_fbpi")
        return parts

    def extra_code(self) -> tuple:
        """The LQG's C and Python (:mod:`ffgen.backends.lqg`), with ``+lqg``."""
        if self.feedback != "lqg":
            return {}, {}, {}
        files = render_lqg(self.lqg, "rths_lqg")
        py = {"rths_lqg": files.pop("rths_lqg.py")}
        return files, py, {"lqg": "rths_lqg"}

    def glue_context(self, parts: dict) -> dict:
        """Module names, the converted and unused inputs, the design's arguments.

        Parameters
        ----------
        parts : dict
            Role -> module name.
        """
        used = sorted(set(self.inputs) | {0})
        unused = [RAW_NAMES[k] for k in range(3) if k not in used]
        return {
            "role": self.role,
            "ff": parts[self.role],
            "feedback": self.feedback,
            "fb": parts.get("fbpi") or parts.get("lqg"),
            "converted": [(AD_NAMES[k], RAW_NAMES[k]) for k in used],
            "unused": unused + ([] if self.feedback else ["xm"]),
            "args": [AD_NAMES[k] for k in self.inputs],
        }

    @classmethod
    def python_step(cls, code, conv):
        """The feedforward glue in Python (see :meth:`LoopController.python_step`).

        Parameters
        ----------
        code : ControllerCode
            The controller's code.
        conv : ffgen.rths.loop.Converters
            The converters.
        """
        ad, da = conv.ad, conv.da
        mods = instances(code)
        ff_step = mods["src" if "src" in code.parts else "ff"].step
        inputs = code.inputs
        used = sorted(set(inputs) | {0})
        feedback = code.structure.partition("+")[2]
        fb = mods["fbpi"].step if feedback == "pi" else mods["lqg"].step if feedback else None
        held = [0.0]

        def step(y, v, a, xm):
            raw = (y, v, a)
            conv_in = [0.0, 0.0, 0.0]
            for k in used:
                conv_in[k] = ad(raw[k])
            uff = ff_step(*[conv_in[k] for k in inputs])
            if feedback == "pi":
                xd, xq = conv_in[0], ad(xm)
                held[0] = held[0] + fb(xd - xq)
                return da(uff + held[0])
            if feedback == "lqg":
                return da(uff + fb(conv_in[0], ad(xm)))
            return da(uff)

        return step

    # -- linear model and predictions ---------------------------------------------------------

    def linear_parts(self) -> list:
        """One filter per input of the design and the feedback on e (see
        :meth:`LoopController.linear_parts`)."""
        ff = self.feedforward
        out = [
            ("ff", companion(part.b, part.a), "xva"[k]) for k, part in zip(ff.derivatives, ff.parts)
        ]
        if self.feedback == "pi":
            pi_b, _ = tustin_first_order(self.pi_gains[0], self.pi_gains[1], 1, 0)
            out.append(("fb", companion(pi_b, (1.0, -1.0)), "e"))
        elif self.feedback == "lqg":
            g = self.lqg
            # the LQG acts on m = x_m - x_d = -e
            abcd = (np.array(g.Ac), np.array(g.Bc), -np.array(g.Cc), -float(g.Dc))
            out.append(("fb", abcd, "e"))
        return out

    def feedforward_parts(self) -> list:
        """[(derivative, b, a)] of the design, one per input."""
        ff = self.feedforward
        return [
            (k, np.asarray(p.b, float), np.asarray(p.a, float))
            for k, p in zip(ff.derivatives, ff.parts)
        ]
