"""The glue that wires a controller's generated filters and the 18-bit converters, in C and
the same steps in Python.

Every filter is ffgen's emitted code for one :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
or :class:`~ffgen.derive.sources.SourcedFeedforward` (a role -> module name in ``parts``).
The glue's step sees, per sample, the desired displacement ``y``, the velocity ``v`` and
acceleration ``a`` of the same floor from the integrator, and the measured displacement ``xm``:

``sample``
    ``y1 = AD(y); yp = DA(lead(y1)); e = AD(yp - xm); u = DA(u + pi(e))``.
``ff`` (one input)
    ``xd = AD(y); u = DA(ff(xd) + u_fb)``.
``src`` (derivative sources: ffgen's multi-input controller, one call)
    ``xd = AD(y); vd = AD(v); ad = AD(a); u = DA(src(xd, vd, ad) + u_fb)``, each input with its
    own converter and only the inputs the controller has (``inputs``: their derivatives).
feedback ``+pi`` / ``+lqg`` on ``xq = AD(xm)``
    ``u_fb = u_fb + fbpi(xd - xq)`` (a PI in incremental form) or ``lqg(xd, xq)``.

``adapt`` (an adaptive feedforward, :mod:`ffgen.backends.adaptive`'s code)
    ``xd = AD(y); [vd = AD(v); ad = AD(a);] xq = AD(xm); u = DA(adapt(xd, [vd, ad,] xq))``,
    the inputs up to the controller's ``given``. After every step it records theta and the
    counts of updates and clipped commands (the trace: N_TERMS + 2 values a sample; the C
    glue defines ``RTHS_CTRL_TRACE`` and ``rths_ctrl_trace`` for the kernel).

Roles: "lead", "pi", "ff" (x), "src" (x and some of x', x''), "fbpi", "lqg", "adapt".
"""

from __future__ import annotations

import types
from array import array

__all__ = ["c_glue", "python_step", "load_python_module"]

_AD_NAMES = ("xd", "vd", "ad")
_RAW = ("y", "v", "a")


def _ff_role(parts: dict) -> str:
    return "src" if "src" in parts else "ff"


def _adapt_c(name: str, given: int):
    """(members, init lines, step lines, trace lines) of the ``adapt`` glue."""
    inputs = ", ".join(_AD_NAMES[: given + 1])
    step = [f"double {_AD_NAMES[k]} = rths_ad(cv, {_RAW[k]});" for k in range(given + 1)]
    step += [f"(void){_RAW[k]};" for k in range(given + 1, 3)]
    step += [
        "double xq = rths_ad(cv, xm);",
        f"return rths_da(cv, {name}_step(&s->adapt, {inputs}, xq));",
    ]
    terms = f"{name.upper()}_N_TERMS"
    trace = [
        f"{name}_theta(&s->adapt, out);",
        f"out[{terms}] = (double)s->adapt.updates;",
        f"out[{terms} + 1] = (double)s->adapt.clipped;",
    ]
    return f"{name}_state adapt;", [f"{name}_init(&s->adapt);"], step, trace


def _lines(structure: str, parts: dict, inputs=(0,)):
    """(members, init lines, step lines) of the glue's C."""
    if structure == "ideal":
        return (
            "int unused;",
            ["s->unused = 0;"],
            ["(void)s; (void)cv; (void)y; (void)v; (void)a; (void)xm;", "return 0.0;"],
        )
    if structure == "sample":
        return (
            "rths_lead_state lead; rths_pi_state pi; double u;",
            ["rths_lead_init(&s->lead);", "rths_pi_init(&s->pi);", "s->u = 0.0;"],
            [
                "double y1;",
                "double yp;",
                "(void)v; (void)a;",
                "y1 = rths_ad(cv, y);",
                "yp = rths_da(cv, rths_lead_step(&s->lead, y1));",
                "double e = rths_ad(cv, yp - xm);",
                "s->u = s->u + rths_pi_step(&s->pi, e);",
                "return rths_da(cv, s->u);",
            ],
        )
    role = _ff_role(parts)
    feedback = structure.partition("+")[2]
    members = [f"{parts[role]}_state {role};"]
    init = [f"{parts[role]}_init(&s->{role});"]
    used = sorted(set(inputs) | {0})
    step = [f"double {_AD_NAMES[k]} = rths_ad(cv, {_RAW[k]});" for k in used]
    unused = [_RAW[k] for k in range(3) if k not in used] + ([] if feedback else ["xm"])
    if unused:
        step.append(" ".join(f"(void){name};" for name in unused))
    args = ", ".join(_AD_NAMES[k] for k in inputs)
    step.append(f"double uff = {parts[role]}_step(&s->{role}, {args});")
    if feedback == "pi":
        members.append(f"{parts['fbpi']}_state fbpi; double ufb;")
        init += [f"{parts['fbpi']}_init(&s->fbpi);", "s->ufb = 0.0;"]
        step += [
            "double xq = rths_ad(cv, xm);",
            f"s->ufb = s->ufb + {parts['fbpi']}_step(&s->fbpi, xd - xq);",
            "return rths_da(cv, uff + s->ufb);",
        ]
    elif feedback == "lqg":
        members.append(f"{parts['lqg']}_state lqg;")
        init.append(f"{parts['lqg']}_init(&s->lqg);")
        step += [
            "double xq = rths_ad(cv, xm);",
            f"return rths_da(cv, uff + {parts['lqg']}_step(&s->lqg, xd, xq));",
        ]
    else:
        step.append("return rths_da(cv, uff);")
    return " ".join(members), init, step


def c_glue(structure: str, parts: dict, given: int = 0, inputs=(0,)):
    """``rths_glue.h`` and ``rths_glue.c`` for ``structure`` and the filters ``parts``
    (``given``: the highest derivative an ``adapt`` controller reads; ``inputs``: the
    derivatives a ``src`` controller reads, in its arguments' order)."""
    trace_lines = []
    if structure == "adapt":
        members, init, step, trace_lines = _adapt_c(parts["adapt"], given)
    else:
        members, init, step = _lines(structure, parts, inputs)
    includes = "".join(f'#include "{name}.h"\n' for name in parts.values())
    signature = (
        "double rths_ctrl_step(rths_ctrl_state *s, rths_conv *cv, double y, double v, "
        "double a,\n                      double xm)"
    )
    trace_signature = "void rths_ctrl_trace(const rths_ctrl_state *s, double *out)"
    width = (
        f"#define RTHS_CTRL_TRACE ({parts['adapt'].upper()}_N_TERMS + 2)\n" if trace_lines else ""
    )
    header = (
        "/* Glue of ffgen.rths: the controller of one run, from ffgen's generated filters. */\n"
        "#ifndef RTHS_GLUE_H\n#define RTHS_GLUE_H\n"
        + includes
        + width
        + "typedef struct { int quantize; long ad_clips; long da_clips; } rths_conv;\n"
        f"typedef struct {{ {members} }} rths_ctrl_state;\n"
        "double rths_ad(rths_conv *cv, double v);\n"
        "double rths_da(rths_conv *cv, double v);\n"
        "void rths_ctrl_init(rths_ctrl_state *s);\n"
        f"{signature};\n" + (f"{trace_signature};\n" if trace_lines else "") + "#endif\n"
    )
    body = (
        '#include "rths_glue.h"\n\n'
        "void rths_ctrl_init(rths_ctrl_state *s)\n{\n"
        + "".join(f"    {line}\n" for line in init)
        + "}\n\n"
        f"{signature}\n{{\n" + "".join(f"    {line}\n" for line in step) + "}\n"
    )
    if trace_lines:
        body += (
            f"\n{trace_signature}\n{{\n" + "".join(f"    {line}\n" for line in trace_lines) + "}\n"
        )
    return header, body


# -- the same glue in Python, on the generated Python modules ---------------------------------


def load_python_module(name: str, text: str) -> types.ModuleType:
    """Import a generated module from its text (ffgen's own output, never user text)."""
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


def python_step(code, conv):
    """``step(y, v, a, x_m) -> u`` of a :class:`~ffgen.rths.controllers.ControllerCode` on
    the generated Python modules; ``conv`` has ``ad(v)`` and ``da(v)`` (with their counters).
    The same operations in the same order as the C glue."""
    ad, da = conv.ad, conv.da
    if code.structure == "adapt":
        name = code.parts["adapt"]
        return _adapt_step(load_python_module(name, code.py_modules[name]), ad, da)
    mods = {
        role: _instance(load_python_module(name, code.py_modules[name]))
        for role, name in code.parts.items()
    }
    if code.structure == "ideal":
        return lambda y, v, a, xm: 0.0
    if code.structure == "sample":
        lead, pi = mods["lead"].step, mods["pi"].step
        acc = [0.0]

        def sample_step(y, v, a, xm):
            y1 = ad(y)
            e = ad(da(lead(y1)) - xm)
            acc[0] = acc[0] + pi(e)
            return da(acc[0])

        return sample_step
    ff_step = mods[_ff_role(code.parts)].step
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


def _adapt_step(module, ad, da):
    """The ``adapt`` structure on an adaptive controller's generated module (see the module
    docstring): the step records theta, updates and clipped after every sample."""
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
