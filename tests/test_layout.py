"""The tests are laid out like the package: tests/<layer>/test_<module>.py, with only the
package-wide checks at the top."""

from pathlib import Path

import ffgen

TESTS = Path(__file__).resolve().parent
HELPERS = {"support", "drivers", "__pycache__"}
# checks of the whole package or of a top-level module (ffgen/<name>.py)
TOP_LEVEL = {
    "test_docs.py",
    "test_docstrings.py",
    "test_doctests.py",
    "test_kwargs.py",
    "test_namespaces.py",
    "test_packaging.py",
    "test_layout.py",
    "test_defaults.py",
    "test_lti.py",
}


def test_every_test_folder_is_a_layer():
    package = Path(ffgen.__file__).resolve().parent
    folders = {p.name for p in TESTS.iterdir() if p.is_dir()} - HELPERS
    assert folders, "no layer folders"
    for name in folders:
        assert (package / name / "__init__.py").is_file(), f"tests/{name}: no layer ffgen.{name}"


def test_only_package_wide_tests_at_the_top():
    top = {p.name for p in TESTS.glob("test_*.py")}
    assert top <= TOP_LEVEL, sorted(top - TOP_LEVEL)
    for name in TOP_LEVEL - {
        "test_docs.py",
        "test_docstrings.py",
        "test_doctests.py",
        "test_kwargs.py",
        "test_namespaces.py",
        "test_packaging.py",
        "test_layout.py",
    }:
        module = name.removeprefix("test_").removesuffix(".py")
        assert (Path(ffgen.__file__).resolve().parent / f"{module}.py").is_file(), name
