"""The templates folder and the one strict Jinja2 environment every target renders with.

Templates live in the top-level ``templates/<language>/`` folders of the repository (``c``,
``python``, ``matlab``, ``fmu``; shared macros in ``<language>/macros.j2``); the wheel ships
the same tree as ``ffgen/templates`` (see :func:`template_root`). The environment is strict
(StrictUndefined) and whitespace-tidy; templates hold only loops and conditionals: every number
or expression is formatted in Python by the language's printer.
"""

from __future__ import annotations

from functools import cache
from pathlib import Path

import jinja2

__all__ = ["template_root", "environment", "render_template"]


def template_root() -> Path:
    """The templates folder: ``ffgen/templates`` in a wheel, ``templates/`` in a checkout."""
    package = Path(__file__).resolve().parents[1]
    installed, checkout = package / "templates", package.parent / "templates"
    if installed.is_dir():
        return installed
    if checkout.is_dir() and (package.parent / "pyproject.toml").is_file():
        return checkout
    raise RuntimeError(f"ffgen's templates are missing (looked in {installed} and {checkout})")


@cache
def environment() -> jinja2.Environment:
    """The Jinja2 environment over :func:`template_root` (StrictUndefined, trim_blocks)."""
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(str(template_root())),
        undefined=jinja2.StrictUndefined,
        trim_blocks=True,
        lstrip_blocks=True,
        keep_trailing_newline=True,
        autoescape=False,
    )


def render_template(path: str, **context) -> str:
    """Render one template with the given variables.

    Parameters
    ----------
    path : str
        Relative to the templates folder, e.g. ``"c/controller.c.j2"``.
    **context
        The template's variables (every one it uses must be given: StrictUndefined).

    Returns
    -------
    str
    """
    return environment().get_template(path).render(**context)
