"""Controllers of the benchmark loop and the code they run as.

Every linear filter of a controller is a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
at 4096 Hz and runs as the code ffgen emits for it: the C of :mod:`ffgen.backends.c` (and of
:mod:`ffgen.backends.lqg` for the LQG), compiled into the loop, or the Python module of
:mod:`ffgen.backends.python`. A small glue (C, and the same steps in Python) wires the filters
and the benchmark's 18-bit converters (``AD``: clip then quantise; ``DA``: quantise then clip):

``sample`` (the benchmark's, reproduces its Table 3)
    ``y1 = AD(y); yp = DA(G_T y1); e = AD(yp - x_m); u = DA(G_C e)`` with the phase lead
    G_T and the PI G_C by Tustin. The PI runs in incremental form: the emitted FIR gives
    ``b0 e_k + b1 e_{k-1}`` and the glue adds it to the previous command, the same sum as the
    direct form (ffgen's C backend needs a finite DC gain, which an integrator has not).
``ideal``
    a perfect transfer system: no controller, x_e = y at every instant (see the loop).
feedforward (an ffgen design, a fit, or an external b, a)
    ``x_d = AD(y); u = DA(G_FF x_d + u_fb)``: G_FF maps desired displacement (m) to command
    (V); the control plant has x_e/u = 1.0075 m/V at DC and the benchmark's displacement
    channels count 1 V as 1 m, so a design on the plant needs no scaling. Feedback (Fig. 3 of
    the paper) on the measured displacement ``x_q = AD(x_m)``: ``u_fb = LQG(x_d, x_q)``
    (:func:`ffgen.analysis.lqg.design_lqg`, on the tracking error ``x_q - x_d``) or
    ``u_fb = PI(x_d - x_q)`` (Tustin, incremental as above), or none.
"""

from __future__ import annotations

import hashlib
import math
import types
from dataclasses import dataclass, field, replace
from fractions import Fraction

from ffgen.analysis.lqg import design_lqg
from ffgen.backends.c import render as render_c
from ffgen.backends.lqg import render as render_lqg
from ffgen.backends.python import render as render_python
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.errors import RTHSError
from ffgen.rths.model import FS, control_plant

__all__ = ["Controller", "sample", "ideal", "feedforward", "ControllerCode", "build_code",
           "tustin_first_order", "LEAD", "PI_GAINS", "FEEDBACKS"]

LEAD = ("50.83163360273612", "8570.397339444286", "1", "8570.397339444286")
"""The sample controller's phase lead G_T(s) = (b1 s + b0) / (a1 s + a0): b1, b0, a1, a0."""
PI_GAINS = (2.0, 95.0)
"""The sample controller's PI G_C(s) = (Kp s + Ki) / s: Kp, Ki."""
FEEDBACKS = (None, "pi", "lqg")


def tustin_first_order(b1, b0, a1, a0, fs: float = FS):
    """b, a (ascending powers of z^-1) of (b1 s + b0)/(a1 s + a0) with s = 2 fs (1-z^-1)/(1+z^-1),
    computed exactly from the decimal values and rounded once."""
    b1, b0, a1, a0 = (Fraction(str(v)) for v in (b1, b0, a1, a0))
    c = 2 * Fraction(repr(float(fs)))
    lead = a1 * c + a0
    b = ((b1 * c + b0) / lead, (b0 - b1 * c) / lead)
    a = (Fraction(1), (a0 - a1 * c) / lead)
    return tuple(float(v) for v in b), tuple(float(v) for v in a)


def _pi_increment(kp: float, ki: float, name: str) -> DiscreteFeedforward:
    """The FIR b0 + b1 z^-1 whose running sum is the Tustin PI (Kp s + Ki)/s."""
    b, _ = tustin_first_order(kp, ki, 1, 0)
    if not all(math.isfinite(v) for v in b) or b[0] + b[1] == 0:
        raise RTHSError(f"PI gains Kp = {kp!r}, Ki = {ki!r} give no usable controller")
    return DiscreteFeedforward(b=b, a=(1.0,), fs=FS, method="tustin", name=name,
                               info=(("note", "increment of a PI; the loop sums it"),))


@dataclass(frozen=True)
class Controller:
    """A controller of the loop (build with :func:`sample`, :func:`ideal`, :func:`feedforward`).

    Attributes
    ----------
    kind : {"sample", "ideal", "feedforward"}
    label : str
        Shown in tables, JSON ("controller") and figure names.
    feedforward : DiscreteFeedforward or None
    feedback : {None, "pi", "lqg"}
    pi_gains : (float, float)
        Kp, Ki of the feedback PI.
    lqg : LQGController or None
        The LQG feedback (designed by :func:`feedforward` when not given).
    """

    kind: str
    label: str
    feedforward: DiscreteFeedforward | None = None
    feedback: str | None = None
    pi_gains: tuple = PI_GAINS
    lqg: object = field(default=None, compare=False)


def sample() -> Controller:
    """The benchmark's sample controller: PI plus phase lead."""
    return Controller("sample", "sample")


def ideal() -> Controller:
    """A perfect transfer system (x_e = y at every instant): the floor of J2 and J4."""
    return Controller("ideal", "ideal")


def feedforward(ff: DiscreteFeedforward, feedback: str | None = None, *, label: str | None = None,
                pi_gains=PI_GAINS, lqg=None, plant=None) -> Controller:
    """A feedforward controller (desired displacement in m -> command in V) at 4096 Hz.

    Parameters
    ----------
    ff : DiscreteFeedforward
        Designed at fs = 4096 Hz (anything else is refused).
    feedback : {None, "pi", "lqg"}
        Feedback added to the feedforward command (Fig. 3 of the paper).
    label : str, optional
        Default: the design's name, with "+pi" or "+lqg".
    pi_gains : (float, float)
        Kp, Ki of the PI feedback (default the sample controller's 2 and 95).
    lqg : LQGController, optional
        The LQG; by default designed with :func:`ffgen.analysis.lqg.design_lqg` on ``plant``.
    plant : Plant, optional
        Model for the LQG design: default the design's own plant, else the nominal control
        plant.
    """
    if not isinstance(ff, DiscreteFeedforward):
        raise RTHSError(f"a feedforward controller must be a DiscreteFeedforward, got "
                        f"{type(ff).__name__}")
    if ff.fs != FS:
        raise RTHSError(f"controller {ff.name!r} runs at {ff.fs:g} Hz; the benchmark loop runs "
                        f"at {FS:g} Hz (design it with fs=4096)")
    if not all(math.isfinite(v) for v in tuple(ff.b) + tuple(ff.a)):
        raise RTHSError(f"controller {ff.name!r} has non-finite coefficients")
    if math.fsum(ff.a) == 0.0:
        raise RTHSError(f"controller {ff.name!r} has a pole at z = 1 (an integrator); give the "
                        "feedforward without it and add --feedback pi")
    if feedback not in FEEDBACKS:
        raise RTHSError(f"unknown feedback {feedback!r}; choose none, pi or lqg")
    try:
        kp, ki = (float(v) for v in pi_gains)
    except (TypeError, ValueError):
        raise RTHSError(f"PI gains must be two numbers Kp, Ki, got {pi_gains!r}") from None
    if feedback == "lqg" and lqg is None:
        model = plant if plant is not None else ff.plant if ff.plant is not None \
            else control_plant()
        lqg = design_lqg(model, FS, name="rths_lqg")
    if lqg is not None and getattr(lqg, "fs", FS) != FS:
        raise RTHSError(f"the LQG feedback runs at {lqg.fs:g} Hz; the loop runs at {FS:g} Hz")
    label = label or ff.name + (f"+{feedback}" if feedback else "")
    return Controller("feedforward", label, ff, feedback, (kp, ki),
                      lqg if feedback == "lqg" else None)


# -- code --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class ControllerCode:
    """The sources a controller runs as (plain text, so it travels to worker processes).

    ``c_files``: ffgen's emitted C of every filter plus ``rths_glue.h``/``rths_glue.c``;
    ``py_modules``: ffgen's emitted Python module of every filter; ``parts``: the role of each
    filter ("lead", "pi", "ff", "fbpi", "lqg") -> module name; ``structure``: "sample",
    "ideal" or "ff" with the feedback ("ff", "ff+pi", "ff+lqg").
    """

    label: str
    structure: str
    c_files: dict
    py_modules: dict
    parts: dict

    @property
    def key(self) -> str:
        digest = hashlib.sha256()
        for name in sorted(self.c_files):
            digest.update(name.encode() + b"\0" + self.c_files[name].encode() + b"\0")
        return digest.hexdigest()[:20]


def _filters(ctrl: Controller) -> dict:
    """role -> DiscreteFeedforward (named as its C symbols) of the controller's filters."""
    if ctrl.kind == "sample":
        b, a = tustin_first_order(*LEAD)
        return {"lead": DiscreteFeedforward(b=b, a=a, fs=FS, method="tustin", name="rths_lead"),
                "pi": _pi_increment(*PI_GAINS, "rths_pi")}
    if ctrl.kind == "ideal":
        return {}
    parts = {"ff": _light(ctrl.feedforward).with_name("rths_ff")}
    if ctrl.feedback == "pi":
        parts["fbpi"] = _pi_increment(*ctrl.pi_gains, "rths_fbpi")
    return parts


def _light(ff: DiscreteFeedforward) -> DiscreteFeedforward:
    """The design without closed forms (they only annotate the code and cost time to print)."""
    return replace(ff, b_closed=None, a_closed=None, symbols=())


def build_code(ctrl: Controller) -> ControllerCode:
    """Render the controller's filters with ffgen's backends and write the glue."""
    filters = _filters(ctrl)
    c_files, py_modules = {}, {}
    for ff in filters.values():
        c_files.update(render_c(ff))
        py_modules[ff.name] = render_python(ff)[f"{ff.name}.py"]
    parts = {role: ff.name for role, ff in filters.items()}
    structure = ctrl.kind if ctrl.kind != "feedforward" else \
        "ff" + (f"+{ctrl.feedback}" if ctrl.feedback else "")
    if ctrl.feedback == "lqg":
        files = render_lqg(ctrl.lqg, "rths_lqg")
        py_modules["rths_lqg"] = files.pop("rths_lqg.py")
        c_files.update(files)
        parts["lqg"] = "rths_lqg"
    c_files["rths_glue.h"], c_files["rths_glue.c"] = _glue(structure, parts)
    return ControllerCode(ctrl.label, structure, c_files, py_modules, parts)


_GLUE_STEPS = {
    "ideal": ("int unused;", ["s->unused = 0;"],
              ["(void)s; (void)cv; (void)y; (void)xm;", "return 0.0;"]),
    "sample": ("rths_lead_state lead; rths_pi_state pi; double u;",
               ["rths_lead_init(&s->lead);", "rths_pi_init(&s->pi);", "s->u = 0.0;"],
               ["double y1 = rths_ad(cv, y);",
                "double yp = rths_da(cv, rths_lead_step(&s->lead, y1));",
                "double e = rths_ad(cv, yp - xm);",
                "s->u = s->u + rths_pi_step(&s->pi, e);",
                "return rths_da(cv, s->u);"]),
    "ff": ("rths_ff_state ff;", ["rths_ff_init(&s->ff);"],
           ["double xd = rths_ad(cv, y);", "(void)xm;",
            "return rths_da(cv, rths_ff_step(&s->ff, xd));"]),
    "ff+pi": ("rths_ff_state ff; rths_fbpi_state pi; double ufb;",
              ["rths_ff_init(&s->ff);", "rths_fbpi_init(&s->pi);", "s->ufb = 0.0;"],
              ["double xd = rths_ad(cv, y);", "double xq = rths_ad(cv, xm);",
               "double uff = rths_ff_step(&s->ff, xd);",
               "s->ufb = s->ufb + rths_fbpi_step(&s->pi, xd - xq);",
               "return rths_da(cv, uff + s->ufb);"]),
    "ff+lqg": ("rths_ff_state ff; rths_lqg_state lqg;",
               ["rths_ff_init(&s->ff);", "rths_lqg_init(&s->lqg);"],
               ["double xd = rths_ad(cv, y);", "double xq = rths_ad(cv, xm);",
                "double uff = rths_ff_step(&s->ff, xd);",
                "return rths_da(cv, uff + rths_lqg_step(&s->lqg, xd, xq));"]),
}


def _glue(structure: str, parts: dict):
    members, init, step = _GLUE_STEPS[structure]
    includes = "".join(f'#include "{name}.h"\n' for name in parts.values())
    header = (
        "/* Glue of ffgen.rths: the controller of one run, from ffgen's generated filters. */\n"
        "#ifndef RTHS_GLUE_H\n#define RTHS_GLUE_H\n" + includes +
        "typedef struct { int quantize; long ad_clips; long da_clips; } rths_conv;\n"
        f"typedef struct {{ {members} }} rths_ctrl_state;\n"
        "double rths_ad(rths_conv *cv, double v);\n"
        "double rths_da(rths_conv *cv, double v);\n"
        "void rths_ctrl_init(rths_ctrl_state *s);\n"
        "double rths_ctrl_step(rths_ctrl_state *s, rths_conv *cv, double y, double xm);\n"
        "#endif\n")
    body = (
        '#include "rths_glue.h"\n\n'
        "void rths_ctrl_init(rths_ctrl_state *s)\n{\n"
        + "".join(f"    {line}\n" for line in init) + "}\n\n"
        "double rths_ctrl_step(rths_ctrl_state *s, rths_conv *cv, double y, double xm)\n{\n"
        + "".join(f"    {line}\n" for line in step) + "}\n")
    return header, body


# -- the same glue in Python, on the generated Python modules ---------------------------------

def load_python_module(name: str, text: str) -> types.ModuleType:
    """Import a generated module from its text (ffgen's own output, never user text)."""
    module = types.ModuleType(name)
    exec(compile(text, f"<ffgen generated {name}.py>", "exec"), module.__dict__)  # noqa: S102
    return module


def _instance(module: types.ModuleType):
    classes = [v for k, v in vars(module).items()
               if isinstance(v, type) and v.__module__ == module.__name__ and not k.startswith("_")]
    return classes[0]()


def python_step(code: ControllerCode, conv):
    """``step(y, x_m) -> u`` of the controller on the generated Python modules; ``conv`` has
    ``ad(v)`` and ``da(v)`` (the converters, with their counters)."""
    mods = {role: _instance(load_python_module(name, code.py_modules[name]))
            for role, name in code.parts.items()}
    ad, da = conv.ad, conv.da
    if code.structure == "ideal":
        return lambda y, xm: 0.0
    if code.structure == "sample":
        lead, pi = mods["lead"].step, mods["pi"].step
        acc = [0.0]

        def step(y, xm):
            e = ad(da(lead(ad(y))) - xm)
            acc[0] = acc[0] + pi(e)
            return da(acc[0])
        return step
    ff = mods["ff"].step
    if code.structure == "ff":
        return lambda y, xm: da(ff(ad(y)))
    if code.structure == "ff+pi":
        pi = mods["fbpi"].step
        acc = [0.0]

        def step(y, xm):
            xd = ad(y)
            xq = ad(xm)
            uff = ff(xd)
            acc[0] = acc[0] + pi(xd - xq)
            return da(uff + acc[0])
        return step
    lqg = mods["lqg"].step

    def step(y, xm):
        xd = ad(y)
        xq = ad(xm)
        uff = ff(xd)
        return da(uff + lqg(xd, xq))
    return step
