"""The loop of Fig. 3 of the paper in one C call: feedforward plus LQG feedback.

``render_ffl(ff, lqg)`` emits ``<ff.name>_ffl.h`` / ``<ff.name>_ffl.c``, a small unit on top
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

from ffgen.backends.base import banner_lines, check_precision, comment_safe, render_template
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.errors import CodegenError

__all__ = ["render_ffl", "TEMPLATES"]

TEMPLATES = ("lqg_c/ffl.h.j2", "lqg_c/ffl.c.j2")


def render_ffl(ff, lqg, *, precision: str = "double") -> dict:
    """``{"<ff.name>_ffl.h": text, "<ff.name>_ffl.c": text}`` for ``ff`` with ``lqg``.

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
    check_precision(precision)
    name, fb = check_name(ff.name), check_name(lqg.name)
    unit = check_name(f"{name}_ffl")
    if fb in (name, unit):
        raise CodegenError(f"the LQG and the feedforward need different names, got {fb!r}")
    if abs(float(ff.fs) - float(lqg.fs)) > 1e-12 * float(ff.fs):
        raise CodegenError(
            f"feedforward {name} runs at {ff.fs:g} Hz, the LQG {fb} at "
            f"{lqg.fs:g} Hz; design both at the same rate"
        )
    ctx = {"name": name, "fb": fb, "unit": unit, "macro": macro_prefix(unit), "real": precision}
    files = {}
    for template, out in zip(TEMPLATES, (f"{unit}.h", f"{unit}.c")):
        banner = [comment_safe(line) for line in banner_lines(ff, template)]
        banner.append(comment_safe(f"Feedback: {fb} ({lqg.n_states}-state LQG at {lqg.fs:g} Hz)"))
        files[out] = render_template(template, banner=banner, **ctx)
    return files
