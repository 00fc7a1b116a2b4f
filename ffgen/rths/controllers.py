"""Controllers of the benchmark loop and the code they run as.

Every linear filter of a controller is a :class:`~ffgen.derive.feedforward.DiscreteFeedforward`
at 4096 Hz and runs as the code ffgen emits for it: the C of :mod:`ffgen.backends.c` (and of
:mod:`ffgen.backends.lqg` for the LQG), compiled into the loop, or the Python module of
:mod:`ffgen.backends.python`. A small glue (C, and the same steps in Python) wires the filters
and the benchmark's 18-bit converters (``AD``: clip then quantize; ``DA``: quantize then clip):

``sample`` (the benchmark's, reproduces its Table 3)
    ``y1 = AD(y); yp = DA(G_T y1); e = AD(yp - x_m); u = DA(G_C e)`` with the phase lead
    G_T and the PI G_C by Tustin. The PI runs in incremental form: the emitted FIR gives
    ``b0 e_k + b1 e_{k-1}`` and the glue adds it to the previous command, the same sum as the
    direct form (ffgen's C backend needs a finite DC gain, which an integrator has not).
``ideal``
    a perfect transfer system: no controller, x_e = y at every instant (see the loop).
feedforward (an ffgen design, a fit, or an external b, a)
    ``x_d = AD(y); u = DA(G_FF x_d + u_fb)``; with derivative sources (a
    :class:`~ffgen.derive.sources.SourcedFeedforward`) also ``v_d = AD(y')``,
    ``a_d = AD(y'')`` from the integrator, each through its own converter, and
    ``u = DA(G_0 x_d + G_1 v_d + G_2 a_d + u_fb)`` (see :mod:`ffgen.rths.glue`). G_FF maps
    desired displacement (m) to command
    (V); the control plant has x_e/u = 1.0075 m/V at DC and the benchmark's displacement
    channels count 1 V as 1 m, so a design on the plant needs no scaling. Feedback (Fig. 3 of
    the paper) on the measured displacement ``x_q = AD(x_m)``: ``u_fb = LQG(x_d, x_q)``
    (:func:`ffgen.analysis.lqg.design_lqg`, on the tracking error ``x_q - x_d``) or
    ``u_fb = PI(x_d - x_q)`` (Tustin, incremental as above), or none.
adaptive (an :class:`~ffgen.analysis.adaptive.AdaptiveFeedforward`, :mod:`ffgen.rths.adaptive_loop`)
    ``x_d = AD(y)`` (and ``v_d``, ``a_d`` as above), ``x_q = AD(x_m)``,
    ``u = DA(adapt(x_d, v_d, a_d, x_q))``: the controller bounds its own command (the D/A
    range) and stops adapting while it is clipped; no added feedback.
"""

from __future__ import annotations

import hashlib
import math
from dataclasses import dataclass, field, replace
from fractions import Fraction

from ffgen.analysis.adaptive import AdaptiveFeedforward
from ffgen.analysis.lqg import design_lqg
from ffgen.backends.adaptive import render as render_adaptive
from ffgen.backends.c import render as render_c
from ffgen.backends.lqg import render as render_lqg
from ffgen.backends.python import render as render_python
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.sources import SourcedFeedforward
from ffgen.errors import RTHSError
from ffgen.rths.glue import c_glue
from ffgen.rths.model import FS, control_plant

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
    return DiscreteFeedforward(
        b=b,
        a=(1.0,),
        fs=FS,
        method="tustin",
        name=name,
        info=(("note", "increment of a PI; the loop sums it"),),
    )


@dataclass(frozen=True)
class Controller:
    """A controller of the loop (build with :func:`sample`, :func:`ideal`, :func:`feedforward`).

    Attributes
    ----------
    kind : {"sample", "ideal", "feedforward", "adaptive"}
    label : str
        Shown in tables, JSON ("controller") and figure names.
    feedforward : DiscreteFeedforward, SourcedFeedforward or None
    feedback : {None, "pi", "lqg"}
    pi_gains : (float, float)
        Kp, Ki of the feedback PI.
    lqg : LQGController or None
        The LQG feedback (designed by :func:`feedforward` when not given).
    adaptive : AdaptiveFeedforward or None
        The adaptive feedforward of an "adaptive" controller.
    """

    kind: str
    label: str
    feedforward: DiscreteFeedforward | SourcedFeedforward | None = None
    feedback: str | None = None
    pi_gains: tuple = PI_GAINS
    lqg: object = field(default=None, compare=False)
    adaptive: AdaptiveFeedforward | None = None


def sample() -> Controller:
    """The benchmark's sample controller: PI plus phase lead."""
    return Controller("sample", "sample")


def ideal() -> Controller:
    """A perfect transfer system (x_e = y at every instant): the floor of J2 and J4."""
    return Controller("ideal", "ideal")


def feedforward(
    ff,
    feedback: str | None = None,
    *,
    label: str | None = None,
    pi_gains=PI_GAINS,
    lqg=None,
    plant=None,
) -> Controller:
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
        The LQG; by default designed with :func:`ffgen.analysis.lqg.design_lqg` on ``plant``.
    plant : Plant, optional
        Model for the LQG design: default the design's own plant, else the nominal control
        plant.
    """
    if not isinstance(ff, (DiscreteFeedforward, SourcedFeedforward)):
        raise RTHSError(
            f"a feedforward controller must be a DiscreteFeedforward or a "
            f"SourcedFeedforward, got {type(ff).__name__}"
        )
    if ff.fs != FS:
        raise RTHSError(
            f"controller {ff.name!r} runs at {ff.fs:g} Hz; the benchmark loop runs "
            f"at {FS:g} Hz (design it with fs=4096)"
        )
    if isinstance(ff, SourcedFeedforward) and ff.highest > 2:
        raise RTHSError(
            f"controller {ff.name!r} reads derivative {ff.highest}; the loop's "
            "integrator provides x, x' and x''"
        )
    for part in ff.parts if isinstance(ff, SourcedFeedforward) else (ff,):
        if not all(math.isfinite(v) for v in tuple(part.b) + tuple(part.a)):
            raise RTHSError(f"controller {ff.name!r} has non-finite coefficients")
        if math.fsum(part.a) == 0.0:
            raise RTHSError(
                f"controller {ff.name!r} has a pole at z = 1 (an integrator); give "
                "the feedforward without it and add --feedback pi"
            )
    if feedback not in FEEDBACKS:
        raise RTHSError(f"unknown feedback {feedback!r}; choose none, pi or lqg")
    try:
        kp, ki = (float(v) for v in pi_gains)
    except (TypeError, ValueError):
        raise RTHSError(f"PI gains must be two numbers Kp, Ki, got {pi_gains!r}") from None
    if feedback == "lqg" and lqg is None:
        model = (
            plant if plant is not None else ff.plant if ff.plant is not None else control_plant()
        )
        lqg = design_lqg(model, FS, name="rths_lqg")
    if lqg is not None and getattr(lqg, "fs", FS) != FS:
        raise RTHSError(f"the LQG feedback runs at {lqg.fs:g} Hz; the loop runs at {FS:g} Hz")
    label = label or ff.name + (f"+{feedback}" if feedback else "")
    return Controller(
        "feedforward", label, ff, feedback, (kp, ki), lqg if feedback == "lqg" else None
    )


def adaptive(adf: AdaptiveFeedforward, *, label: str | None = None) -> Controller:
    """An adaptive feedforward controller (:func:`ffgen.rths.adaptive_loop.loop_adaptive` makes
    one tuned for the loop).

    Parameters
    ----------
    adf : AdaptiveFeedforward
        Designed at fs = 4096 Hz, reading at most x, x', x'' (``given`` <= 2).
    label : str, optional
        Default: ``adaptive``.
    """
    if not isinstance(adf, AdaptiveFeedforward):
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
    return Controller("adaptive", label or "adaptive", adaptive=adf)


# -- code --------------------------------------------------------------------------------------


@dataclass(frozen=True)
class ControllerCode:
    """The sources a controller runs as (plain text, so it travels to worker processes).

    ``c_files``: ffgen's emitted C of every filter plus ``rths_glue.h``/``rths_glue.c``;
    ``py_modules``: ffgen's emitted Python module of every filter; ``parts``: the role of each
    filter ("lead", "pi", "ff", "src", "fbpi", "lqg") -> module name; ``structure``:
    "sample", "ideal", "ff" (one input) or "src" (derivative sources) with the feedback
    ("ff", "ff+pi", "ff+lqg", "src", "src+pi", "src+lqg"), or "adapt" (an adaptive
    feedforward: :mod:`ffgen.backends.adaptive`'s C and Python); ``inputs``: the derivatives
    the feedforward reads (x: 0, x': 1, x'': 2), in its arguments' order.
    """

    label: str
    structure: str
    c_files: dict
    py_modules: dict
    parts: dict
    inputs: tuple = (0,)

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
        return {
            "lead": DiscreteFeedforward(b=b, a=a, fs=FS, method="tustin", name="rths_lead"),
            "pi": _pi_increment(*PI_GAINS, "rths_pi"),
        }
    if ctrl.kind == "ideal":
        return {}
    ff = ctrl.feedforward
    if isinstance(ff, SourcedFeedforward):
        # one multi-input controller: ffgen's C and Python of the whole design
        light = replace(ff, parts=tuple(_light(p) for p in ff.parts))
        parts = {"src": light.with_name("rths_src")}
    else:
        parts = {"ff": _light(ff).with_name("rths_ff")}
    if ctrl.feedback == "pi":
        parts["fbpi"] = _pi_increment(*ctrl.pi_gains, "rths_fbpi")
    return parts


def _light(ff: DiscreteFeedforward) -> DiscreteFeedforward:
    """The design without closed forms (they only annotate the code and cost time to print)."""
    return replace(ff, b_closed=None, a_closed=None, symbols=())


def build_code(ctrl: Controller) -> ControllerCode:
    """Render the controller's filters with ffgen's backends and write the glue."""
    if ctrl.kind == "adaptive":
        name = "rths_adapt"
        files = render_adaptive(ctrl.adaptive.with_name(name), ("c", "python"))
        py_modules = {name: files.pop(f"{name}.py")}
        parts = {"adapt": name}
        files["rths_glue.h"], files["rths_glue.c"] = c_glue("adapt", parts, ctrl.adaptive.given)
        return ControllerCode(ctrl.label, "adapt", files, py_modules, parts)
    filters = _filters(ctrl)
    c_files, py_modules = {}, {}
    for ff in filters.values():
        c_files.update(render_c(ff))
        py_modules[ff.name] = render_python(ff)[f"{ff.name}.py"]
    parts = {role: ff.name for role, ff in filters.items()}
    base = "src" if isinstance(ctrl.feedforward, SourcedFeedforward) else "ff"
    structure = (
        ctrl.kind
        if ctrl.kind != "feedforward"
        else base + (f"+{ctrl.feedback}" if ctrl.feedback else "")
    )
    if ctrl.feedback == "lqg":
        files = render_lqg(ctrl.lqg, "rths_lqg")
        py_modules["rths_lqg"] = files.pop("rths_lqg.py")
        c_files.update(files)
        parts["lqg"] = "rths_lqg"
    inputs = ctrl.feedforward.derivatives if base == "src" else (0,)
    c_files["rths_glue.h"], c_files["rths_glue.c"] = c_glue(structure, parts, inputs=inputs)
    return ControllerCode(ctrl.label, structure, c_files, py_modules, parts, inputs)
