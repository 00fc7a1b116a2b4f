"""The templates folder and the one strict Jinja2 environment every target renders with.

Templates live in the top-level ``templates/<language>/`` folders of the repository (``c``,
``python``, ``matlab``, ``fmu``; shared macros in ``<language>/macros.j2``); the wheel ships
the same tree as ``ffgen/templates`` (see :func:`template_root`). The environment is strict
(StrictUndefined) and whitespace-tidy; templates hold only loops and conditionals: every number
or expression is formatted in Python by the language's printer.
"""

from __future__ import annotations

from contextlib import contextmanager
from functools import cache
from pathlib import Path

import jinja2

__all__ = ["template_root", "environment", "render_template", "extra_templates"]

_EXTRA_FOLDERS: list = []
"""Template folders searched after :func:`template_root` (see :func:`extra_templates`)."""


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
    folders = [str(template_root()), *(str(f) for f in _EXTRA_FOLDERS)]
    return jinja2.Environment(
        loader=jinja2.FileSystemLoader(folders),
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


@contextmanager
def extra_templates(folder):
    """Also search ``folder`` for templates while the ``with`` block runs.

    For a target or controller kind that lives outside ffgen (a lab's own package, a test):
    its templates, laid out by language like ffgen's (``c/mine.h.j2``), may import ffgen's
    macros (``c/macros.j2``).

    Parameters
    ----------
    folder : path-like
        A folder of templates.
    """
    _EXTRA_FOLDERS.append(Path(folder))
    environment.cache_clear()
    try:
        yield
    finally:
        _EXTRA_FOLDERS.remove(Path(folder))
        environment.cache_clear()
