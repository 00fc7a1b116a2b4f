"""The Examples sections of the docstrings run as doctests (on the installed package).

Every module of ffgen whose source holds an example (``>>>``) is collected, so a new module's
examples run without a list to keep up to date.
"""

import doctest
import importlib
import pkgutil
from importlib.util import find_spec
from pathlib import Path

import pytest

import ffgen


def _modules_with_examples():
    names = ["ffgen"] + [m.name for m in pkgutil.walk_packages(ffgen.__path__, "ffgen.")]
    found = []
    for name in names:
        origin = find_spec(name).origin
        if origin and origin.endswith(".py") and ">>>" in Path(origin).read_text("utf-8"):
            found.append(name)
    return found


MODULES = _modules_with_examples()


def test_the_examples_are_found():
    # modules known to carry examples: the collection itself must not come back empty
    assert {"ffgen.derive.plant", "ffgen.derive.stencils", "ffgen.analysis.metrics"} <= set(MODULES)


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
