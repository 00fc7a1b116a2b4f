"""What every controller kind of the benchmark loop provides, and the code it runs as.

A kind is one class (one module in this package, one line in :data:`ffgen.rths.kinds.KINDS`).
The loop, the linear model, the predictions and the benchmark ask the controller object; none
of them switches on its kind:

* **from a name** (:meth:`LoopController.from_name`): the kind's part of the controller-name
  grammar (:mod:`ffgen.rths.names`), e.g. ``adaptive:MODEL``; :meth:`LoopController.accepts`
  and :meth:`LoopController.from_object` for a design object handed over in Python;
* **code** (:meth:`LoopController.code`): ffgen's emitted C and Python of its filters plus the
  glue, rendered from ``templates/rths/<glue>.j2`` (:mod:`ffgen.rths.glue`), and
  :meth:`LoopController.python_step`, the same glue in Python on the generated modules;
* **the linear loop** (:meth:`LoopController.linear_parts`, :attr:`LoopController.feedback_role`)
  and the predictions' responses (:meth:`LoopController.feedforward_parts`,
  :meth:`LoopController.prefilter`).
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from typing import ClassVar

from ffgen.backends.c import render as render_c
from ffgen.backends.python import render as render_python
from ffgen.errors import RTHSError
from ffgen.rths.glue import c_glue, module_instances

__all__ = ["LoopController", "ControllerCode"]


@dataclass(frozen=True)
class ControllerCode:
    """The sources a controller runs as (plain text, so it travels to worker processes).

    Attributes
    ----------
    kind : str
        Registry key of the controller's kind: worker processes find its Python glue by it.
    label : str
        The controller's label.
    structure : str
        What the glue wires: "sample", "ideal", "ff" (one input) or "src" (derivative
        sources) with the feedback ("ff+pi", "src+lqg", ...), or "adapt".
    c_files : dict
        ffgen's emitted C of every filter plus ``rths_glue.h``/``rths_glue.c``.
    py_modules : dict
        ffgen's emitted Python module of every filter.
    parts : dict
        The role of each filter ("lead", "pi", "ff", "src", "fbpi", "lqg", "adapt") -> module.
    inputs : tuple of int
        The derivatives the feedforward reads (x: 0, x': 1, x'': 2), in its arguments' order.
    """

    kind: str
    label: str
    structure: str
    c_files: dict
    py_modules: dict
    parts: dict
    inputs: tuple = (0,)

    @property
    def key(self) -> str:
        """A hash of the C sources (names the compiled library)."""
        digest = hashlib.sha256()
        for name in sorted(self.c_files):
            digest.update(name.encode() + b"\0" + self.c_files[name].encode() + b"\0")
        return digest.hexdigest()[:20]


@dataclass(frozen=True)
class LoopController:
    """A controller of the loop; subclasses are the kinds (see the module docstring).

    Attributes
    ----------
    label : str
        Shown in tables, JSON ("controller") and figure names.
    """

    label: str

    kind: ClassVar[str] = ""
    """Registry key (:data:`ffgen.rths.kinds.KINDS`)."""
    glue: ClassVar[str] = ""
    """The glue's template, ``templates/rths/<glue>.j2``."""
    takes_feedback: ClassVar[bool] = False
    """Whether ``+pi`` / ``+lqg`` (and a default feedback) apply."""
    perfect: ClassVar[bool] = False
    """A perfect transfer system: the loop calls no controller and x_e = y."""
    feedback_role: ClassVar[str | None] = None
    """The role of the filter that acts on the tracking error e = x_d - x_m, if any."""

    # -- construction ------------------------------------------------------------------------

    @classmethod
    def from_name(cls, name, options):
        """The controller a parsed name describes.

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name (its ``argument`` and ``feedback``).
        options : ffgen.rths.names.NameOptions
            Design, tuning and feedback defaults, the run's setup.
        """
        raise RTHSError(f"controller {name.text!r}: {cls.kind} is not made from a name")

    @classmethod
    def accepts(cls, obj) -> bool:
        """Whether ``obj`` (a design handed over in Python) is what this kind wraps.

        Parameters
        ----------
        obj : object
            A design object.
        """
        return False

    @classmethod
    def from_object(cls, obj, feedback, options):
        """The controller around a design object this kind :meth:`accepts`.

        Parameters
        ----------
        obj : object
            The design.
        feedback : {None, "pi", "lqg"}
            Feedback to add (ignored by kinds that take none).
        options : ffgen.rths.names.NameOptions
            Design, tuning and feedback defaults.
        """
        raise RTHSError(f"{cls.kind} controllers are not made from a {type(obj).__name__}")

    # -- code --------------------------------------------------------------------------------

    @property
    def structure(self) -> str:
        """What the glue wires (see :class:`ControllerCode`)."""
        return self.kind

    @property
    def inputs(self) -> tuple:
        """The derivatives of the desired displacement the controller reads."""
        return (0,)

    def filters(self) -> dict:
        """role -> DiscreteFeedforward (named as its C symbols) of the linear filters."""
        return {}

    def extra_code(self) -> tuple:
        """(c_files, py_modules, parts) emitted by other backends (LQG, adaptive)."""
        return {}, {}, {}

    def glue_context(self, parts: dict) -> dict:
        """What the glue template prints, formatted here (the template only loops).

        Parameters
        ----------
        parts : dict
            Role -> module name of every emitted filter.
        """
        return {}

    def code(self) -> ControllerCode:
        """Render the filters with ffgen's backends and the glue from its template."""
        c_files, py_modules = {}, {}
        parts = {}
        for role, ff in self.filters().items():
            c_files.update(render_c(ff))
            py_modules[ff.name] = render_python(ff)[f"{ff.name}.py"]
            parts[role] = ff.name
        extra_c, extra_py, extra_parts = self.extra_code()
        c_files.update(extra_c)
        py_modules.update(extra_py)
        parts.update(extra_parts)
        header, body = c_glue(self.glue, parts, self.glue_context(parts))
        c_files["rths_glue.h"], c_files["rths_glue.c"] = header, body
        return ControllerCode(
            self.kind, self.label, self.structure, c_files, py_modules, parts, self.inputs
        )

    @classmethod
    def python_step(cls, code: ControllerCode, conv):
        """``step(y, v, a, x_m) -> u``: the glue in Python on the generated modules.

        The same operations in the same order as the C glue.

        Parameters
        ----------
        code : ControllerCode
            The controller's code.
        conv : ffgen.rths.loop.Converters
            The converters (``ad(v)``, ``da(v)`` with their counters).
        """
        raise NotImplementedError(f"{cls.kind}: no Python glue")

    # -- linear model and predictions ---------------------------------------------------------

    def linear_parts(self) -> list:
        """[(role, (A, B, C, D), input)] of the linear filters, for :mod:`ffgen.rths.linear`.

        ``input`` is "x", "v", "a", "e" (x_d - x_m) or "lead-e" (e after a reference
        prefilter, the sample controller's cascade).
        """
        raise RTHSError(f"controller {self.label!r} ({self.kind}) has no linear model")

    def feedforward_parts(self) -> list:
        """[(derivative, b, a)] of the feedforward on x, x', x'' (empty: none)."""
        return []

    def prefilter(self):
        """(A, B, C, D) of a filter on the reference ahead of the feedback, or None."""
        return None

    def record(self) -> dict:
        """Entries the kind adds to its benchmark result (JSON-ready)."""
        return {}


def instances(code: ControllerCode) -> dict:
    """role -> an instance of each generated Python filter of ``code``.

    Parameters
    ----------
    code : ControllerCode
        The controller's code.
    """
    return module_instances(code.parts, code.py_modules)
