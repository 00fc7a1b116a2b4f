"""The glue that wires a controller's generated filters and the 18-bit converters: C from the
templates in ``templates/rths/``, and the same steps in Python.

Every filter is ffgen's emitted code for one :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
or multi-input feedforward (a role -> module name in ``parts``). The glue's step sees, per
sample, the desired displacement ``y``, the velocity ``v`` and acceleration ``a`` of the same
floor from the integrator, and the measured displacement ``xm``. Each controller kind
(:mod:`ffgen.rths.kinds`) names its glue template and gives its Python step:

``sample`` (template ``sample.j2``)
    ``y1 = AD(y); yp = DA(lead(y1)); e = AD(yp - xm); u = DA(u + pi(e))``.
``ff`` (one input; ``feedforward.j2``)
    ``xd = AD(y); u = DA(ff(xd) + u_fb)``.
``src`` (derivative sources: ffgen's multi-input controller, one call; ``feedforward.j2``)
    ``xd = AD(y); vd = AD(v); ad = AD(a); u = DA(src(xd, vd, ad) + u_fb)``, each input with its
    own converter and only the inputs the controller has (``inputs``: their derivatives).
feedback ``+pi`` / ``+lqg`` on ``xq = AD(xm)``
    ``u_fb = u_fb + fbpi(xd - xq)`` (a PI in incremental form) or ``lqg(xd, xq)``.
``adapt`` (an adaptive feedforward, :mod:`ffgen.backends.adaptive`'s code; ``adaptive.j2``)
    ``xd = AD(y); [vd = AD(v); ad = AD(a);] xq = AD(xm); u = DA(adapt(xd, [vd, ad,] xq))``,
    the inputs up to the controller's ``given``. After every step it records theta and the
    counts of updates and clipped commands (the trace: N_TERMS + 2 values a sample; the C
    glue defines ``RTHS_CTRL_TRACE`` and ``rths_ctrl_trace`` for the kernel).
``ideal`` (``ideal.j2``)
    no controller: the loop does not call it.

A kind's template defines the macros ``members``, ``init``, ``step`` and (with a trace)
``trace``; ``glue.h.j2`` and ``glue.c.j2`` put them in place.
"""

from __future__ import annotations

import types

from ffgen.backends.templating import render_template
from ffgen.rths.kinds import kind_class

__all__ = [
    "AD_NAMES",
    "RAW_NAMES",
    "c_glue",
    "python_step",
    "load_python_module",
    "module_instances",
]

AD_NAMES = ("xd", "vd", "ad")
"""The converted inputs x, x', x'' in the glue."""
RAW_NAMES = ("y", "v", "a")
"""The step's raw arguments x, x', x''."""


def c_glue(glue: str, parts: dict, context: dict):
    """``rths_glue.h`` and ``rths_glue.c`` from ``templates/rths/<glue>.j2``.

    Parameters
    ----------
    glue : str
        The kind's glue template (``sample``, ``feedforward``, ``adaptive``, ``ideal``).
    parts : dict
        Role -> module name of every emitted filter (the header includes them in this order).
    context : dict
        What the kind's template prints
        (:meth:`ffgen.rths.kinds.base.LoopController.glue_context`).

    Returns
    -------
    header, body : str
    """
    values = {**context, "kind_template": f"rths/{glue}.j2", "includes": list(parts.values())}
    values.setdefault("trace_terms", None)
    return (
        render_template("rths/glue.h.j2", **values),
        render_template("rths/glue.c.j2", **values),
    )


# -- the same glue in Python, on the generated Python modules ---------------------------------


def load_python_module(name: str, text: str) -> types.ModuleType:
    """Import a generated module from its text (ffgen's own output, never user text).

    Parameters
    ----------
    name : str
        Module name.
    text : str
        Its source.
    """
    module = types.ModuleType(name)
    exec(compile(text, f"<ffgen generated {name}.py>", "exec"), module.__dict__)  # noqa: S102
    return module


def _instance(module: types.ModuleType):
    classes = [
        v
        for k, v in vars(module).items()
        if isinstance(v, type) and v.__module__ == module.__name__ and not k.startswith("_")
    ]
    return classes[0]()


def module_instances(parts: dict, py_modules: dict) -> dict:
    """role -> an instance of the filter class of each generated Python module.

    Parameters
    ----------
    parts : dict
        Role -> module name.
    py_modules : dict
        Module name -> source.
    """
    return {
        role: _instance(load_python_module(name, py_modules[name])) for role, name in parts.items()
    }


def python_step(code, conv):
    """``step(y, v, a, x_m) -> u`` of a :class:`~ffgen.rths.kinds.base.ControllerCode`.

    The kind's Python glue (found in the registry by ``code.kind``) on the generated Python
    modules; the same operations in the same order as the C glue.

    Parameters
    ----------
    code : ControllerCode
        The controller's code.
    conv : ffgen.rths.loop.Converters
        Has ``ad(v)`` and ``da(v)`` (with their counters).
    """
    return kind_class(code.kind).python_step(code, conv)
