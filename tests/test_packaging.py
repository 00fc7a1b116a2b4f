"""The installed package ships its templates; in CI it is a non-editable install."""

import os

import pytest

import ffgen
from ffgen.backends.templating import template_root

TEMPLATES = [
    "c/controller.c.j2",
    "c/controller.h.j2",
    "python/module.py.j2",
    "matlab/sfun.c.j2",
    "matlab/mex.c.j2",
    "c/lqg.c.j2",
    "python/lqg.py.j2",
]


def test_templates_are_package_resources():
    root = template_root()
    for name in TEMPLATES:
        assert root.joinpath(name).is_file(), name


def test_ci_tests_the_installed_wheel():
    if os.environ.get("FFGEN_EXPECT_INSTALLED") != "1":
        pytest.skip(
            "local development uses an editable install (.ci/run sets FFGEN_EXPECT_INSTALLED=1)"
        )
    assert "site-packages" in ffgen.__file__
    assert "site-packages" in str(template_root())
