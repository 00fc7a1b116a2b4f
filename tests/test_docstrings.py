"""numpydoc Parameters for every public function (python-control's
``control/tests/docstrings_test.py``): each parameter of each function in a module's
``__all__`` has a ``name : type`` entry under ``Parameters``.

:data:`CHECKED` lists every package and module of ffgen the test covers (the whole package);
modules in :data:`PENDING` (a package name covers its modules) have their Parameters sections
written on other branches and are expected to fail (not strictly: a module of such a package
that passes already shows as XPASS; remove the entry once all of its modules pass).
"""

from __future__ import annotations

import importlib
import inspect
import pkgutil
import re

import pytest

import ffgen

CHECKED = (
    "ffgen",
    "ffgen.lazy",
    "ffgen.errors",
    "ffgen.version",
    "ffgen.controller",
    "ffgen.defaults",
    "ffgen.lti",
    "ffgen.checks",
    "ffgen.progress",
    "ffgen.toolchain",
    "ffgen.plotting",
    "ffgen.files",
    "ffgen.derive",
    "ffgen.fit",
    "ffgen.identify",
    "ffgen.analysis",
    "ffgen.designers",
    "ffgen.backends",
    "ffgen.rths",
    "ffgen.report",
    "ffgen.config",
    "ffgen.cli",
)
"""Every package (with all its modules) and top-level module the test covers."""

PENDING: dict = {}
"""Modules or packages expected to fail here, with where their Parameters come from."""


def _modules() -> list:
    names = []
    for top in CHECKED:
        module = importlib.import_module(top)
        names.append(top)
        if hasattr(module, "__path__") and top != "ffgen":
            names += [
                info.name
                for info in pkgutil.walk_packages(module.__path__, f"{top}.")
                if not info.name.endswith("__main__")
            ]
    return names


def _pending(module_name: str):
    for prefix, reason in PENDING.items():
        if module_name == prefix or module_name.startswith(prefix + "."):
            return reason
    return None


def _entry(name: str, doc: str) -> bool:
    """True when ``name`` (or ``*name``/``**name``) has an entry line at the left margin:
    ``name : type``, or in a comma-separated group (``b, a : tuple``), or without a type (a
    group whose description refers to another function's)."""
    name = re.escape(name)
    return bool(re.search(rf"\n(?:[*\w]+, )*\**{name}(?:, [*\w]+)*(?: :|\n)", "\n" + doc + "\n"))


def undocumented(module) -> list:
    """``function: [parameters]`` of the module's public functions that lack entries."""
    missing = []
    for name in getattr(module, "__all__", ()):
        func = getattr(module, name, None)
        if not inspect.isfunction(func) or func.__module__ != module.__name__:
            continue  # re-exported names are checked where they are defined
        params = [
            p.name
            for p in inspect.signature(func).parameters.values()
            if p.name not in ("self", "cls") and not p.name.startswith("_")
        ]
        if not params:
            continue
        doc = inspect.getdoc(func) or ""
        if not re.search(r"\nParameters\n-{10}", doc):
            missing.append(f"{name}: no Parameters section")
            continue
        absent = [p for p in params if not _entry(p, doc)]
        if absent:
            missing.append(f"{name}: {', '.join(absent)}")
    return missing


MODULES = _modules()


@pytest.mark.parametrize("module_name", MODULES)
def test_public_functions_document_their_parameters(module_name, request):
    reason = _pending(module_name)
    if reason:
        request.applymarker(pytest.mark.xfail(reason=reason, strict=False))
    missing = undocumented(importlib.import_module(module_name))
    assert not missing, f"{module_name}:\n  " + "\n  ".join(missing)


def test_the_check_finds_a_missing_parameter():
    def documented(a, b):
        """Sum.

        Parameters
        ----------
        a, b : float
            The terms.
        """

    def half(a, b):
        """Sum.

        Parameters
        ----------
        a : float
            The first term.
        """

    doc_ok, doc_half = inspect.getdoc(documented), inspect.getdoc(half)
    assert _entry("a", doc_ok) and _entry("b", doc_ok)
    assert _entry("a", doc_half) and not _entry("b", doc_half)
    assert not _entry("kwargs", doc_ok) and _entry("kwargs", "X\n**kwargs : dict")
    assert _entry("band", "X\nplant, band\n    See build_target.")
    assert not _entry("The", "X\na : int\n    The")  # a description is indented


def test_every_module_of_the_package_is_checked():
    every = {
        info.name
        for info in pkgutil.walk_packages(ffgen.__path__, "ffgen.")
        if not info.name.endswith("__main__")
    }
    assert every <= set(MODULES), sorted(every - set(MODULES))
