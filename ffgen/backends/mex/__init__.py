"""MEX gateway for MATLAB and GNU Octave (target ``mex``): offline filtering of a vector.

``u = <name>_mex(x)`` runs the standalone C core (``<name>.h``/``<name>.c``, target ``c``)
over the vector ``x`` from rest at 0; ``u = <name>_mex(x, x0)`` starts from rest at ``x0``
(``<name>_reset``), so a record that does not start at 0 gives no derivative spike. ``u`` has
the shape of ``x``. ``build_<name>_mex.m`` compiles it with ``mex`` (MATLAB, or Octave's
``mex``, which runs ``mkoctfile --mex``).

:func:`matlab_context` is shared with the S-function target, which is a MEX file too.
"""

from __future__ import annotations

from ffgen.errors import CodegenError
from ffgen.backends.c import comment_safe
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.backends.base import banner_lines, render_template

__all__ = ["render", "matlab_context", "check_precision", "PRECISIONS"]

PRECISIONS = ("double", "float")

TEMPLATE_GATEWAY = "mex/gateway.c.j2"
TEMPLATE_BUILD = "mex/build_mex.m.j2"


def check_precision(precision: str) -> str:
    """Return ``precision`` if it is "double" or "float", else raise CodegenError."""
    if precision not in PRECISIONS:
        raise CodegenError(f"unknown precision {precision!r}; choose double or float")
    return precision


def comment_lines(ff, template: str) -> list[str]:
    """The banner, safe inside a C block comment and on MATLAB '%' comment lines."""
    return [" ".join(comment_safe(line).split()) for line in banner_lines(ff, template)]


def matlab_context(ff, precision: str, template: str) -> dict:
    """Template variables shared by the MEX gateway and the S-function.

    The design name passes :func:`ffgen.derive.naming.check_name` (a C identifier, no
    keyword, no leading underscore, at most 48 characters), so ``<name>_mex`` and
    ``<name>_sfun`` are valid MATLAB function names (a letter first, at most 63 characters).
    """
    name = check_name(ff.name)
    check_precision(precision)
    return {"name": name,
            "NAME": macro_prefix(name),
            "precision": precision,
            "banner": comment_lines(ff, template)}


def render(ff, *, precision: str = "double") -> dict[str, str]:
    """Render the MEX gateway of a design.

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
