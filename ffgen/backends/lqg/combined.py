"""The loop of Fig. 3 of the paper in one C call: feedforward plus LQG feedback.

A :class:`FeedforwardLQG` (kind ``"feedforward_lqg"``) is the pair; ``render_ffl(ff, lqg)``
emits ``<ff.name>_ffl.h`` / ``<ff.name>_ffl.c``, a small unit on top
of the feedforward core (``<ff.name>.h``, the ``c`` target) and the LQG compensator
(``<lqg.name>.h``, :func:`ffgen.backends.lqg.render`)::

    u_i = G_FF(z) x_desired_i + LQG(x_measured_i - x_desired_i)

with the conventions of both: ``<ff.name>_ffl_real``, a caller-owned ``<ff.name>_ffl_state``
holding the two states, ``_init``, ``_reset(state, x0)``, ``_step(state, x_desired,
x_measured)`` and ``_process`` over arrays. The sum is the feedforward command plus the
correction, in that order, as in :func:`ffgen.analysis.simulate.simulate_tracking` with
``feedback=lqg``, so the unit gives that loop's commands for the same measurements.
"""

from __future__ import annotations

from dataclasses import dataclass

from ffgen.backends.banner import banner_lines
from ffgen.backends.c.build import BUILD_TEMPLATE, build_file
from ffgen.backends.c.printer import CPrinter
from ffgen.backends.checks import check_precision
from ffgen.backends.guard import CGuard
from ffgen.backends.protocol import Generator, Kind
from ffgen.backends.templating import render_template
from ffgen.controller import COMMAND_PORT, Port
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.errors import CodegenError

__all__ = ["FeedforwardLQG", "render_ffl", "tracking_api", "REGISTRY", "TEMPLATES"]

TEMPLATES = ("c/ffl.h.j2", "c/ffl.c.j2")


@dataclass(frozen=True)
class FeedforwardLQG:
    """Feedforward plus LQG feedback in one unit (Fig. 3 of the paper).

    Attributes
    ----------
    feedforward : DiscreteFeedforward
        Its C core is ``<feedforward.name>.h/.c`` (target ``c``).
    lqg : LQGController
        Its C is ``<lqg.name>.h/.c`` (:func:`ffgen.backends.lqg.render`).

    Raises
    ------
    CodegenError
        Unusable names, the two sharing a name, different sampling rates.
    """

    feedforward: object
    lqg: object

    kind = "feedforward_lqg"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    def __post_init__(self):
        name, fb = check_name(self.feedforward.name), check_name(self.lqg.name)
        unit = check_name(f"{name}_ffl")
        if fb in (name, unit):
            raise CodegenError(f"the LQG and the feedforward need different names, got {fb!r}")
        ff_fs, fb_fs = float(self.feedforward.fs), float(self.lqg.fs)
        if abs(ff_fs - fb_fs) > 1e-12 * ff_fs:
            raise CodegenError(
                f"feedforward {name} runs at {self.feedforward.fs:g} Hz, the LQG {fb} at "
                f"{self.lqg.fs:g} Hz; design both at the same rate"
            )

    @property
    def name(self) -> str:
        """The unit's name, ``<feedforward.name>_ffl``."""
        return f"{self.feedforward.name}_ffl"

    @property
    def fs(self) -> float:
        return self.feedforward.fs

    @property
    def dt(self) -> float:
        return self.feedforward.dt

    @property
    def input_ports(self) -> tuple:
        return (
            Port("x_desired", "m", "desired displacement"),
            Port("x_measured", "m", "measured displacement"),
        )

    @property
    def output_ports(self) -> tuple:
        return (COMMAND_PORT,)

    def with_name(self, name: str) -> FeedforwardLQG:
        """The pair with the feedforward renamed ``name`` (the unit is ``<name>_ffl``)."""
        return FeedforwardLQG(self.feedforward.with_name(name), self.lqg)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "kind": self.kind,
            "fs": self.fs,
            "feedforward": self.feedforward.to_dict(),
            "lqg": self.lqg.to_dict(),
        }


def tracking_api(unit: str, instance: str, inputs, docs: dict) -> list:
    """The declarations of a unit on (desired, measured) pairs: the LQG compensator and the
    FF+LQG unit share them (``<unit>_init``, ``_reset``, ``_step``, ``_process``).

    Parameters
    ----------
    unit : str
        The symbol prefix.
    instance : str
        What one state is the state of (``"compensator instance"``).
    inputs : tuple of str
        The desired and the measured displacement's parameter names.
    docs : dict
        The briefs ``init``, ``reset``, ``step``, ``process`` and the texts ``x0``,
        ``returns`` and ``u``.

    Returns
    -------
    list of tuple
        ``(Doxygen block, prototype)`` per function.
    """
    doxygen = CPrinter().doxygen
    real, ptr = f"{unit}_real", f"{unit}_state *state"
    more = "\n    "  # the parameters after state on continuation lines
    desired, measured = inputs
    written = ("state", f"the caller-owned state of one {instance} (written)", "out")
    updated = ("state", f"the caller-owned state of one {instance} (updated)", "in,out")
    return [
        (doxygen(docs["init"], [written]), f"void {unit}_init({ptr})"),
        (
            doxygen(docs["reset"], [updated, ("x0", docs["x0"])]),
            f"void {unit}_reset({ptr},{more}{real} x0)",
        ),
        (
            doxygen(
                docs["step"],
                [
                    updated,
                    (desired, "the desired displacement of this sample"),
                    (measured, "the displacement measured before this sample's command is sent"),
                ],
                docs["returns"],
            ),
            f"{real} {unit}_step({ptr},{more}{real} {desired}, {real} {measured})",
        ),
        (
            doxygen(
                docs["process"],
                [
                    updated,
                    (desired, "n desired displacements"),
                    (
                        measured,
                        "n measurements, each the one available when its command is computed",
                    ),
                    ("u", docs["u"], "out"),
                    ("n", "the number of samples"),
                ],
            ),
            f"void {unit}_process({ptr},{more}const {real} *{desired}, const {real} *{measured},"
            f"{more}{real} *u, size_t n)",
        ),
    ]


def check_ffl(
    pair,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """Refuse an unknown precision; ``(None, None)`` (the two units carry their reports).

    Parameters
    ----------
    pair : FeedforwardLQG
    precision : {"double", "float"}
    force_float, options, realization, force_precision
        Accepted for the uniform check.
    """
    check_precision(precision)
    return None, None


def render_unit(pair, *, precision="double", report=None, realization=None) -> dict:
    """``{"<name>_ffl.h": text, "<name>_ffl.c": text, "<name>.mk": text}`` of a
    :class:`FeedforwardLQG`; the build file compiles ``<name>.c``, the feedback's C and
    ``<name>_ffl.c`` (and replaces the feedforward's own ``<name>.mk``).

    Parameters
    ----------
    pair : FeedforwardLQG
    precision : {"double", "float"}
        Must be the precision both units were generated with (the C checks the sizes).
    report, realization
        Unused (the uniform generator signature).
    """
    ff, lqg = pair.feedforward, pair.lqg
    name, fb, unit = ff.name, lqg.name, pair.name
    functions = tracking_api(
        unit,
        "instance",
        ("x_desired", "x_measured"),
        {
            "init": "Both at rest at x = 0.",
            "reset": "Both at rest at the displacement x0 (feedforward history x0, zero LQG "
            "state), so the first command after a start at x0 is not a derivative spike.",
            "x0": "the rest position",
            "step": "One sample: the command for x_desired, given the displacement x_measured.",
            "returns": "the command u_i (feedforward command + LQG correction)",
            "process": f"A block of samples: u[k] = {unit}_step(state, x_desired[k], "
            "x_measured[k]) for k = 0 .. n-1, in order (offline, over recorded measurements).",
            "u": "n commands (may be the same array as x_desired or x_measured)",
        },
    )
    printer = CPrinter(precision)
    guard = CGuard(unit, macro_prefix(unit), printer, [])
    ctx = {
        "limit_macros": guard.macros(),
        "status_macros": guard.status_macros(),
        "guard_fields": [
            line
            for f in guard.fields()
            if f["decl"].split()[-1] in ("u_limit", "u_held", "clips", "status")
            for line in printer.member(f["decl"], f["doc"])
        ],
        "guard_reset": [
            f"state->u_limit = {macro_prefix(unit)}_U_LIMIT;",
            "state->u_held = state->ff.u_held + state->fb.u_held;",
            "state->clips = 0;",
            "state->status = 0u;",
        ],
        "guard_clip": guard.clip("u"),
        "file": f"{unit}.h",
        "brief": f"Feedforward {name} plus LQG feedback {fb} in one call: the C API of {unit}.c.",
        "name": name,
        "fb": fb,
        "unit": unit,
        "macro": macro_prefix(unit),
        "real": precision,
        "functions": functions,
    }
    files = {}
    for template, out in zip(TEMPLATES, (f"{unit}.h", f"{unit}.c")):
        banner = banner_lines(ff, template)
        banner.append(f"Feedback: {fb} ({lqg.n_states}-state LQG at {lqg.fs:g} Hz)")
        files[out] = render_template(template, banner=printer.banner(banner), **ctx)
    # <name>.mk builds the whole unit: it replaces the feedforward's own build file
    banner = banner_lines(ff, BUILD_TEMPLATE)
    banner.append(f"Feedback: {fb} ({lqg.n_states}-state LQG at {lqg.fs:g} Hz)")
    files[f"{name}.mk"] = build_file(name, [name, fb, unit], banner)
    return files


def render_ffl(ff, lqg, *, precision: str = "double") -> dict:
    """``{"<ff.name>_ffl.h": text, "<ff.name>_ffl.c": text, "<ff.name>.mk": text}`` for ``ff``
    with ``lqg`` (the build file compiles all three units).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The feedforward; its C core is ``<ff.name>.h/.c`` (target ``c``).
    lqg : LQGController
        The feedback; its C is ``<lqg.name>.h/.c`` (:func:`ffgen.backends.lqg.render`).
    precision : {"double", "float"}
        Must be the precision both units were generated with (the C checks the sizes).

    Raises
    ------
    CodegenError
        Unusable names, the two sharing a name, different sampling rates, a bad precision.
    """
    from ffgen.backends.generate import render_files  # the registry imports this package

    check_precision(precision)
    return render_files(FeedforwardLQG(ff, lqg), ("c",), precision=precision)[0]


REGISTRY = (
    Kind("feedforward_lqg", check_ffl),
    Generator("feedforward_lqg", "c", render_unit, (*TEMPLATES, BUILD_TEMPLATE)),
)
