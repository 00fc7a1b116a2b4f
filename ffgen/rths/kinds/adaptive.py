"""An adaptive feedforward in the loop (an :class:`~ffgen.designers.adaptive.AdaptiveFeedforward`;
:func:`ffgen.rths.adaptive_loop.loop_adaptive` makes one tuned for it).

``x_d = AD(y)`` (and ``v_d``, ``a_d`` up to its ``given``), ``x_q = AD(x_m)``,
``u = DA(adapt(x_d, v_d, a_d, x_q))``: the controller bounds its own command (the D/A range)
and stops adapting while it is clipped; no added feedback. Its name is ``adaptive`` (designed on
the nominal plant) or ``adaptive:MODEL``.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass
from typing import ClassVar

from ffgen.backends.adaptive import render as render_adaptive
from ffgen.derive.plant import as_plant
from ffgen.designers.adaptive import AdaptiveFeedforward
from ffgen.errors import RTHSError
from ffgen.rths.glue import AD_NAMES, RAW_NAMES, load_python_module
from ffgen.rths.kinds.base import LoopController
from ffgen.rths.model import FS

__all__ = ["Adaptive"]

_NAME = "rths_adapt"


@dataclass(frozen=True)
class Adaptive(LoopController):
    """An adaptive feedforward controller of the loop.

    Attributes
    ----------
    label : str
        Default ``adaptive``.
    adaptive : AdaptiveFeedforward
        The controller, designed at 4096 Hz and reading at most x, x', x''.
    """

    adaptive: AdaptiveFeedforward | None = None

    kind: ClassVar[str] = "adaptive"
    glue: ClassVar[str] = "adaptive"

    @classmethod
    def create(cls, adf, *, label=None):
        """A checked adaptive controller (see :func:`ffgen.rths.controllers.adaptive`).

        Parameters
        ----------
        adf : AdaptiveFeedforward
            Designed at fs = 4096 Hz, reading at most x, x', x'' (``given`` <= 2).
        label : str, optional
            Default: ``adaptive``.
        """
        if not cls.accepts(adf):
            raise RTHSError(
                f"an adaptive controller needs an AdaptiveFeedforward, got {type(adf).__name__}"
            )
        if adf.fs != FS:
            raise RTHSError(
                f"controller {adf.name!r} runs at {adf.fs:g} Hz; the benchmark loop runs "
                f"at {FS:g} Hz (design it with fs=4096)"
            )
        if adf.given > 2:
            raise RTHSError(
                f"controller {adf.name!r} reads derivative {adf.given}; the loop's "
                "integrator provides x, x' and x''"
            )
        return cls(label or "adaptive", adf)

    @classmethod
    def accepts(cls, obj) -> bool:
        """An :class:`~ffgen.designers.adaptive.AdaptiveFeedforward`.

        Parameters
        ----------
        obj : object
            A design object.
        """
        return getattr(obj, "kind", None) == "adaptive"

    @classmethod
    def from_object(cls, obj, feedback, options):
        """The controller around an adaptive design (it takes no feedback).

        Parameters
        ----------
        obj : AdaptiveFeedforward
            The design.
        feedback : None
            Ignored: an adaptive controller takes no feedback.
        options : ffgen.rths.names.NameOptions
            Unused.
        """
        return cls.create(obj)

    @classmethod
    def from_name(cls, name, options):
        """``adaptive`` or ``adaptive:MODEL``, tuned by ``options.adaptive_options``.

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name (``argument``: the design model; None or ``plant``: the nominal
            control plant).
        options : ffgen.rths.names.NameOptions
            ``adaptive_options``: :func:`ffgen.designers.adaptive.design_adaptive` keywords.
        """
        from ffgen.rths.adaptive_loop import loop_adaptive

        model = name.argument
        plant = None if model in (None, "plant") else as_plant(model)
        return cls.create(loop_adaptive(plant, **options.adaptive_options), label=name.text)

    @property
    def structure(self) -> str:
        """``adapt``."""
        return "adapt"

    def extra_code(self) -> tuple:
        """The adaptive controller's C and Python (:mod:`ffgen.backends.adaptive`)."""
        files = render_adaptive(self.adaptive.with_name(_NAME), ("c", "python"))
        py = {_NAME: files.pop(f"{_NAME}.py")}
        return files, py, {"adapt": _NAME}

    def glue_context(self, parts: dict) -> dict:
        """The module name, the converted and unused inputs, the trace's width.

        Parameters
        ----------
        parts : dict
            Role -> module name.
        """
        given = self.adaptive.given
        name = parts["adapt"]
        return {
            "name": name,
            "converted": [(AD_NAMES[k], RAW_NAMES[k]) for k in range(given + 1)],
            "unused": list(RAW_NAMES[given + 1 :]),
            "args": list(AD_NAMES[: given + 1]),
            "trace_terms": f"{name.upper()}_N_TERMS",
        }

    @classmethod
    def python_step(cls, code, conv):
        """The adaptive glue in Python: the step records theta, updates and clipped after
        every sample (``step.trace``, ``step.width`` values a sample).

        Parameters
        ----------
        code : ControllerCode
            The controller's code.
        conv : ffgen.rths.loop.Converters
            The converters.
        """
        ad, da = conv.ad, conv.da
        name = code.parts["adapt"]
        module = load_python_module(name, code.py_modules[name])
        ctrl = module.Controller()
        given = int(module.GIVEN)
        trace = array("d")

        def adapt_step(y, v, a, xm):
            raw = (y, v, a)
            inputs = [ad(raw[k]) for k in range(given + 1)]
            u = ctrl.step(*inputs, ad(xm))
            trace.extend(ctrl.theta())
            trace.append(float(ctrl.updates))
            trace.append(float(ctrl.clipped))
            return da(u)

        adapt_step.trace = trace
        adapt_step.width = int(module.N_TERMS) + 2
        return adapt_step

    def record(self) -> dict:
        """``{"adaptive": the design's description}`` for the benchmark result."""
        return {"adaptive": self.adaptive.to_dict()}
