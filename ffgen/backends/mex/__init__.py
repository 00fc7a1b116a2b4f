"""MEX gateway for MATLAB and GNU Octave (target ``mex``): offline filtering of a vector.

``u = <name>_mex(x)`` runs the standalone C core (``<name>.h``/``<name>.c``, target ``c``)
over the vector ``x`` from rest at 0, through ``<name>_process``; ``u = <name>_mex(x, x0)``
starts from rest at ``x0`` (``<name>_reset``), so a record that does not start at 0 gives no
derivative spike. ``u`` has the shape of ``x``. ``build_<name>_mex.m`` compiles it with
``mex`` (MATLAB, or Octave's ``mex``, which runs ``mkoctfile --mex``), passing
``-std=c99 -ffp-contract=off`` to gcc and clang so the gateway keeps the core's bits.

The S-function target is a MEX file too: both take their names and banner from
:func:`ffgen.backends.base.matlab_context` and share the build script's body.
"""

from __future__ import annotations

from ffgen.backends.base import (
    Backend,
    comment_lines,
    doxygen,
    matlab_context,
    render_template,
    resolve_realization,
    rewrap_comments,
)

__all__ = ["render", "BACKEND"]

TEMPLATE_GATEWAY = "mex/gateway.c.j2"
TEMPLATE_BUILD = "mex/build_mex.m.j2"
TEMPLATE_BUILD_BODY = "mex/build_body.m.j2"


def render(ff, *, precision: str = "double", report=None, realization=None) -> dict[str, str]:
    """Render the MEX gateway of a design (``report`` is printed by the C core, not here).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; ``ff.name`` names the files and the MATLAB function ``<name>_mex``.
    precision : {"double", "float"}
        Arithmetic of the C core the gateway is compiled with (a float core gets its samples
        converted block by block).
    realization : {"direct", "difference"}, optional
        The C core's realization (recorded in the comment).

    Returns
    -------
    dict of str to str
        ``{"<name>_mex.c": ..., "build_<name>_mex.m": ...}``; compile together with the
        files of target ``c``.

    Raises
    ------
    CodegenError
        For a design name refused by ``naming.check_name``, or an unknown precision.
    """
    ctx = matlab_context(ff, precision, TEMPLATE_GATEWAY)
    _, realization = resolve_realization(ff, precision, report, realization)
    name = ctx["name"]
    ctx.update(
        core_note=", difference form" if realization == "difference" else "",
        doc={
            "is_real_double": doxygen(
                "Whether an argument is a real, full double array.",
                [("p", "the argument")],
                "1 if it is, else 0",
            ),
            "gateway": doxygen(
                f"u = {name}_mex(x) or {name}_mex(x, x0): the controller over the vector x "
                "from rest at 0 (or at x0); u has the shape of x. Bad arguments raise "
                f"errors with identifiers ffgen:{name}_mex:<what>.",
                [
                    ("nlhs", "number of outputs (at most 1)"),
                    ("plhs", "the output u"),
                    ("nrhs", "number of inputs (1 or 2)"),
                    ("prhs", "x, and optionally x0"),
                ],
            ),
        },
    )
    build = dict(
        ctx, banner=comment_lines(ff, TEMPLATE_BUILD), sources=[f"{name}_mex.c", f"{name}.c"]
    )
    return {
        f"{name}_mex.c": rewrap_comments(render_template(TEMPLATE_GATEWAY, **ctx)),
        f"build_{name}_mex.m": rewrap_comments(render_template(TEMPLATE_BUILD, **build)),
    }


BACKEND = Backend(
    name="mex",
    render=render,
    templates=(TEMPLATE_GATEWAY, TEMPLATE_BUILD, TEMPLATE_BUILD_BODY),
    requires=("c",),
    accepts=("realization",),
)
