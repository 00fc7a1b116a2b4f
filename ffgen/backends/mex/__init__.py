"""MEX gateway for MATLAB and GNU Octave (target ``mex``): offline filtering of a vector.

``u = <name>_mex(x)`` runs the standalone C core (``<name>.h``/``<name>.c``, target ``c``)
over the vector ``x`` from rest at 0; ``u = <name>_mex(x, x0)`` starts from rest at ``x0``
(``<name>_reset``), so a record that does not start at 0 gives no derivative spike. ``u`` has
the shape of ``x``. ``build_<name>_mex.m`` compiles it with ``mex`` (MATLAB, or Octave's
``mex``, which runs ``mkoctfile --mex``).

The S-function target is a MEX file too: both take their names and banner from
:func:`ffgen.backends.base.matlab_context`.
"""

from __future__ import annotations

from ffgen.backends.base import Backend, comment_lines, matlab_context, render_template

__all__ = ["render", "BACKEND"]

TEMPLATE_GATEWAY = "mex/gateway.c.j2"
TEMPLATE_BUILD = "mex/build_mex.m.j2"


def render(ff, *, precision: str = "double", report=None) -> dict[str, str]:
    """Render the MEX gateway of a design (``report`` is printed by the C core, not here).

    Parameters
    ----------
    ff : DiscreteFeedforward
        The design; ``ff.name`` names the files and the MATLAB function ``<name>_mex``.
    precision : {"double", "float"}
        Arithmetic of the C core the gateway is compiled with (the gateway itself converts
        through ``<name>_real``, so its text only records the choice).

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
    name = ctx["name"]
    build = dict(ctx, banner=comment_lines(ff, TEMPLATE_BUILD))
    return {f"{name}_mex.c": render_template(TEMPLATE_GATEWAY, **ctx),
            f"build_{name}_mex.m": render_template(TEMPLATE_BUILD, **build)}


BACKEND = Backend(name="mex", render=render, templates=(TEMPLATE_GATEWAY, TEMPLATE_BUILD),
                  requires=("c",))
