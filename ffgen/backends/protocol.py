"""The code-generation protocol: targets, controller kinds and the (kind x target) cells.

Modelled on SymForce's ``codegen_config.py``: a :class:`Target` is a language's config (its
printer, the targets its files include, whether its output is a binary), a :class:`Kind`
says how a controller kind is checked before anything is rendered, and a :class:`Generator`
is one cell of the table: how one kind is rendered for one target, from which templates.

A package under ``ffgen/backends/`` declares what it adds in one tuple ``REGISTRY`` of these
entries; :mod:`ffgen.backends.registry` lists the packages, one line each.

Every generator renders with one signature::

    render(controller, *, precision="double", report=None, realization=None) -> {file: text}

where ``report`` and ``realization`` are what the kind's check returned (a precision report,
a bank's tuple of reports, or None for kinds without one). Text targets return str, binary
ones bytes.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

__all__ = ["Target", "Kind", "Generator", "Registry"]


@dataclass(frozen=True)
class Target:
    """One code-generation target (a language's config).

    Attributes
    ----------
    name : str
        The target's name on the command line (``--target NAME``).
    printer : type
        The language's :class:`~ffgen.backends.printer.Printer` subclass.
    requires : tuple of str
        Targets whose files this target's files include (generated with it).
    binary : bool
        Whether its output is bytes built by a compiler (the FMU): not reproducible across
        toolchains, so it is not kept in the repository's generated/ folder.
    """

    name: str
    printer: type
    requires: tuple = ()
    binary: bool = False


@dataclass(frozen=True)
class Kind:
    """One controller kind (the ``kind`` of a :class:`ffgen.controller.Controller`).

    Attributes
    ----------
    name : str
        The kind's registry key.
    check : callable
        ``check(controller, *, precision, force_float, options, realization,
        force_precision) -> (report, realization)``: refuses what cannot be generated
        (:class:`~ffgen.errors.CodegenError`, :class:`~ffgen.errors.PrecisionError`) before
        any file is rendered; what it returns is passed to every generator.
    """

    name: str
    check: Callable


@dataclass(frozen=True)
class Generator:
    """One cell of the registry: a controller kind rendered for one target.

    Attributes
    ----------
    kind : str
        A :class:`Kind` name.
    target : str
        A :class:`Target` name.
    render : callable
        ``render(controller, *, precision, report, realization) -> {file name: text}``.
    templates : tuple of str
        The templates it renders, relative to the templates folder (read by the FMU's GUID
        and checked by the tests: every template belongs to a generator).
    """

    kind: str
    target: str
    render: Callable
    templates: tuple = ()


class Registry:
    """Targets, kinds and generators of a set of packages.

    Parameters
    ----------
    *packages : module or object
        Each with a ``REGISTRY`` tuple of :class:`Target`, :class:`Kind` and
        :class:`Generator` entries; targets keep the order of the packages (the order in
        which files are rendered and listed).
    """

    def __init__(self, *packages):
        self.targets, self.kinds, self.generators = {}, {}, {}
        for package in packages:
            for entry in package.REGISTRY:
                table = {Target: self.targets, Kind: self.kinds, Generator: None}[type(entry)]
                if table is None:
                    self.generators[(entry.kind, entry.target)] = entry
                else:
                    table[entry.name] = entry

    def targets_of(self, kind: str) -> tuple:
        """The targets a kind is generated for, in the registry's order.

        Parameters
        ----------
        kind : str
        """
        return tuple(t for t in self.targets if (kind, t) in self.generators)

    def templates(self) -> set:
        """Every template a generator renders."""
        return {t for g in self.generators.values() for t in g.templates}
