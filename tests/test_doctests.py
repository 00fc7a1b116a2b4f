"""The Examples sections of the docstrings run as doctests (on the installed package)."""

import doctest
import importlib

import pytest

MODULES = ["ffgen.derive.plant", "ffgen.derive.stencils", "ffgen.derive.design", "ffgen.fit.fitting", "ffgen.files.frf",
           "ffgen.identify.identification", "ffgen.analysis.lqg", "ffgen.analysis.metrics", "ffgen.files.records", "ffgen.analysis.signals",
           "ffgen.analysis.simulate", "ffgen.derive.naming"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
