"""The public namespace of each layer: a catalogue docstring (scipy.signal's model), every name
in ``__all__`` resolving to the object of its module, loaded lazily so ``import ffgen`` stays
cheap."""

from __future__ import annotations

import importlib
import os
import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import ffgen

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ffgen.LAYERS
EAGER = {"backends": ("generate",)}
"""Names a layer's __init__ binds eagerly because they equal a submodule's name."""
_ENTRY = re.compile(r"^ {3}(?P<name>\w+) +-- \S", re.MULTILINE)


def _submodules(package) -> set:
    return {m.name for m in pkgutil.iter_modules(package.__path__)}


def test_layers_are_the_packages():
    packages = {m.name for m in pkgutil.iter_modules(ffgen.__path__) if m.ispkg}
    assert set(LAYERS) == packages - {"cli"}


@pytest.mark.parametrize("layer", LAYERS)
def test_every_public_name_resolves_to_its_module_object(layer):
    package = importlib.import_module(f"ffgen.{layer}")
    assert package.__all__, f"ffgen.{layer} exports nothing"
    assert len(set(package.__all__)) == len(package.__all__)
    # a lazy name equal to a submodule's is replaced by the module when that is imported; a
    # name bound eagerly in __init__ (ffgen.backends.generate) is not: the last check shows it
    eager = set(EAGER.get(layer, ()))
    clash = set(package.__all__) & _submodules(package) - eager
    assert not clash, f"ffgen.{layer}: names equal to submodules (import replaces them): {clash}"
    for name in package.__all__:
        value = getattr(package, name)
        assert name in dir(package)
        if callable(value) and hasattr(value, "__module__"):
            home = importlib.import_module(value.__module__)
            assert getattr(home, value.__name__) is value  # the module's own object
    # importing every submodule (as a test run does) leaves the namespace intact
    for sub in _submodules(package):
        importlib.import_module(f"ffgen.{layer}.{sub}")
    for name in package.__all__:
        assert not isinstance(getattr(package, name), type(sys)), f"ffgen.{layer}.{name}"


@pytest.mark.parametrize("layer", LAYERS)
def test_catalogue_lists_exactly_the_public_names(layer):
    package = importlib.import_module(f"ffgen.{layer}")
    listed = [m["name"] for m in _ENTRY.finditer(package.__doc__)]
    assert sorted(listed) == sorted(package.__all__)


def test_top_level_catalogue_and_layers():
    listed = [m["name"] for m in _ENTRY.finditer(ffgen.__doc__)]
    assert sorted(listed) == sorted(ffgen.__all__)
    for layer in LAYERS:
        assert getattr(ffgen, layer) is importlib.import_module(f"ffgen.{layer}")
    with pytest.raises(AttributeError):
        ffgen.no_such_name  # noqa: B018


def test_unknown_name_is_an_attribute_error():
    import ffgen.derive

    with pytest.raises(AttributeError, match="no attribute 'desing'"):
        ffgen.derive.desing  # noqa: B018


def _loaded_after(code: str) -> set:
    out = subprocess.run(
        [sys.executable, "-c", f"{code}; import sys; print(' '.join(sys.modules))"],
        capture_output=True,
        text=True,
        check=True,
        env=dict(os.environ, PYTHONPATH=str(ROOT)),
        cwd=ROOT,
    )
    return {name.split(".")[0] for name in out.stdout.split()}


HEAVY = {"sympy", "scipy", "casadi", "jinja2", "matplotlib"}


def test_import_ffgen_is_cheap():
    loaded = _loaded_after("import ffgen")
    assert "ffgen" in loaded
    assert not loaded & (HEAVY | {"numpy"}), sorted(loaded & (HEAVY | {"numpy"}))


@pytest.mark.parametrize(
    "code",
    [
        "from ffgen.derive import Plant, DiscreteFeedforward, METHODS",
        "from ffgen.analysis import blwn, PrecisionOptions, LAWS",
        "from ffgen.files import write_files, read_record",
        "from ffgen.fit import fit",
        "from ffgen.identify import identify",
        "import ffgen.config, ffgen.report",
    ],
)
def test_light_names_load_no_heavy_library(code):
    loaded = _loaded_after(code)
    assert not loaded & HEAVY, sorted(loaded & HEAVY)


def test_star_import_gives_the_catalogue():
    namespace = {}
    exec("from ffgen.files import *", namespace)
    import ffgen.files

    assert {k for k in namespace if not k.startswith("__")} == set(ffgen.files.__all__)
