"""Lazily loaded public namespaces: a layer's names import their module on first use.

Each layer's ``__init__`` lists its public names by module and hands the list to
:func:`attach`, which returns the package's ``__getattr__``, ``__dir__`` and ``__all__``
(the scheme of SPEC 1 and ``lazy_loader``, which SciPy and scikit-image use). ``import ffgen``
and ``from ffgen.derive import Plant`` therefore load only the modules named, not SymPy,
SciPy or CasADi behind the others.

Examples
--------
>>> import sys
>>> getattr_, dir_, all_ = attach("ffgen.files", {"toml": ("read_toml",)})
>>> all_
['read_toml']
>>> getattr_("read_toml").__module__
'ffgen.files.toml'
"""

from __future__ import annotations

import importlib
import sys

__all__ = ["attach"]


def attach(package: str, catalogue: dict) -> tuple:
    """The ``__getattr__``, ``__dir__`` and ``__all__`` of a lazily loaded package.

    Parameters
    ----------
    package : str
        The package's dotted name (its ``__name__``).
    catalogue : dict of str to tuple of str
        Submodule (relative to ``package``) -> the public names it provides. A name is listed
        once; none may be the name of a submodule (``import package.sub`` would replace it).

    Returns
    -------
    tuple
        ``(__getattr__, __dir__, __all__)``: assign them at the package's top level.

    Raises
    ------
    ValueError
        A name listed twice.
    """
    where = {}
    for module, names in catalogue.items():
        for name in names:
            if name in where:
                raise ValueError(f"{package}: {name!r} is listed under {where[name]} and {module}")
            where[name] = module

    def __getattr__(name: str):
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f"{package}.{module}"), name)
        setattr(sys.modules[package], name, value)  # later look-ups skip __getattr__
        return value

    def __dir__() -> list:
        return sorted(set(where) | set(vars(sys.modules[package])))

    return __getattr__, __dir__, list(where)
