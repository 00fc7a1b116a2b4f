"""MATLAB C: the language of the S-function and MEX targets (C files plus ``.m`` build
scripts) and what they share.

:class:`MatlabPrinter` prints the C of a gateway like :class:`~ffgen.backends.c.printer.
CPrinter` and its banner on lines that are safe both inside a C block comment and on MATLAB
``%`` comment lines; :func:`matlab_context` and :func:`matlab_files` give the names and the
source + build-script pair of every MATLAB target (feedforward, derivative-sourced, adaptive).
"""

from __future__ import annotations

from ffgen.backends.banner import banner_lines
from ffgen.backends.c.printer import CPrinter, comment_safe
from ffgen.backends.checks import check_precision
from ffgen.backends.layout import rewrap_comments
from ffgen.backends.templating import render_template
from ffgen.derive.naming import check_name, macro_prefix

__all__ = ["MatlabPrinter", "matlab_context", "matlab_files"]


class MatlabPrinter(CPrinter):
    """C for MATLAB's ``mex`` (and Octave's), banners that fit ``%`` lines too."""

    language = "matlab"

    def comment(self, lines) -> list[str]:
        return [" ".join(comment_safe(line).split()) for line in lines]


def matlab_context(ff, precision: str, template: str) -> dict:
    """Template variables shared by the MEX gateway and the S-function.

    The design name passes :func:`ffgen.derive.naming.check_name` (a C identifier, no
    keyword, no leading underscore, at most 48 characters), so ``<name>_mex`` and
    ``<name>_sfun`` are valid MATLAB function names (a letter first, at most 63 characters).

    Parameters
    ----------
    ff : Controller
        The controller (its name and banner).
    precision : {"double", "float"}
        Arithmetic of the C core.
    template : str
        The source template (named in the banner).

    Returns
    -------
    dict
    """
    name = check_name(ff.name)
    check_precision(precision)
    return {
        "name": name,
        "NAME": macro_prefix(name),
        "precision": precision,
        "banner": MatlabPrinter(precision).banner(banner_lines(ff, template)),
    }


def matlab_files(ff, ctx: dict, suffix: str, source_template: str, build_template: str) -> dict:
    """``<name>_<suffix>.c`` and its MATLAB build script ``build_<name>_<suffix>.m``.

    Parameters
    ----------
    ff : Controller
        The controller (the build script's banner).
    ctx : dict
        From :func:`matlab_context`, completed by the target.
    suffix : str
        ``"mex"`` or ``"sfun"``.
    source_template, build_template : str
        The templates of the C file and of the build script (which compiles it with the C
        core ``<name>.c``).

    Returns
    -------
    dict
    """
    name = ctx["name"]
    banner = MatlabPrinter(ctx["precision"]).banner(banner_lines(ff, build_template))
    build = dict(ctx, banner=banner, sources=[f"{name}_{suffix}.c", f"{name}.c"])
    return {
        f"{name}_{suffix}.c": rewrap_comments(render_template(source_template, **ctx)),
        f"build_{name}_{suffix}.m": rewrap_comments(render_template(build_template, **build)),
    }
