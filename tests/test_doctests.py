"""The Examples sections of the docstrings run as doctests (on the installed package)."""

import doctest
import importlib

import pytest

MODULES = ["ffgen.derive.plant", "ffgen.derive.parser", "ffgen.derive.builtins", "ffgen.derive.exact", "ffgen.derive.polynomials", "ffgen.derive.stencils", "ffgen.derive.design", "ffgen.fit.fitting", "ffgen.files.frf",
           "ffgen.identify.rational", "ffgen.fit.sanathanan_koerner", "ffgen.analysis.lqg", "ffgen.analysis.metrics", "ffgen.files.records", "ffgen.analysis.signals",
           "ffgen.analysis.simulate", "ffgen.derive.naming", "ffgen.derive.frequency_response",
           "ffgen.analysis.plant_sampling", "ffgen.analysis.current_pulse",
           "ffgen.report.virtual_table3"]


@pytest.mark.parametrize("name", MODULES)
def test_docstring_examples(name):
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
