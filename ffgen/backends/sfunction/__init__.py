"""Simulink Level-2 C MEX S-function (target ``sfunction``) wrapping the standalone C core.

The S-function ``<name>_sfun`` has one input (desired displacement), one output (command),
direct feedthrough and one discrete sample time: the design's ``dt`` or dialog parameter 1.
The core's caller-owned ``<name>_state`` lives in DWork 0 of each block instance (no static
data, so any number of blocks and code reuse work). The command is computed in mdlOutputs
from a copy of the state, and the history is advanced in mdlUpdate with the same input, so
the output sequence equals ``<name>_step`` called once per sample.

Dialog parameter 2 is the rest position ``x0`` the history is reset to in
mdlInitializeConditions; absent or ``[]`` means the first input sample (reset at the first
mdlOutputs, when the input is known), so a block that starts away from 0 gives no derivative
spike. See docs/sfunction-mex.md.
"""

from __future__ import annotations

from ffgen.backends.base import (
    Backend,
    c_double,
    comment_lines,
    matlab_context,
    render_template,
)

__all__ = ["render", "BACKEND"]

TEMPLATE_SOURCE = "sfunction/sfun.c.j2"
TEMPLATE_BUILD = "sfunction/build_sfun.m.j2"


def render(ff, *, precision: str = "double", report=None) -> dict[str, str]:
    """Render the S-function of a design (``report`` is printed by the C core, not here).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; its ``dt`` is the block's default sample time.
    precision : {"double", "float"}
        Arithmetic of the C core the S-function is compiled with (the block's ports are
        double either way; the S-function converts through ``<name>_real``).

    Returns
    -------
    dict of str to str
        ``{"<name>_sfun.c": ..., "build_<name>_sfun.m": ...}``; compile together with the
        files of target ``c``.

    Raises
    ------
    CodegenError
        For a design name refused by ``naming.check_name``, or an unknown precision.
    """
    ctx = matlab_context(ff, precision, TEMPLATE_SOURCE)
    ctx.update(dt=c_double(ff.dt), fs=f"{ff.fs:g}")
    name = ctx["name"]
    build = dict(ctx, banner=comment_lines(ff, TEMPLATE_BUILD))
    return {f"{name}_sfun.c": render_template(TEMPLATE_SOURCE, **ctx),
            f"build_{name}_sfun.m": render_template(TEMPLATE_BUILD, **build)}


BACKEND = Backend(name="sfunction", render=render, templates=(TEMPLATE_SOURCE, TEMPLATE_BUILD),
                  requires=("c",))
