"""A bank of feedforward designs: one C unit, one state, ``<name>_select`` between designs.

A :class:`Bank` is a controller kind (``"bank"``, :class:`ffgen.controller.Controller`): its
labelled designs share one sampling rate, one kernel and one history, so the lab switches
design between two samples without a start-up transient (:func:`ffgen.backends.c.render_bank`).
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from ffgen.analysis.precision_rules import check_error
from ffgen.backends.checks import bank_realization, checked_report
from ffgen.backends.protocol import Kind
from ffgen.controller import COMMAND_PORT, derivative_port
from ffgen.derive.naming import check_name, macro_prefix
from ffgen.errors import CodegenError

__all__ = ["Bank", "make_bank", "check_bank", "REGISTRY"]


@dataclass(frozen=True)
class Bank:
    """Labelled designs in one unit (index i is ``labels[i]``).

    Attributes
    ----------
    name : str
        Name of the unit: its files and symbols (a C identifier).
    designs : tuple of DiscreteFeedforward
        The designs, all at one sampling rate.
    labels : tuple of str
        One short C identifier per design; its index macro is ``<NAME>_<LABEL>``.
    """

    name: str
    designs: tuple
    labels: tuple

    kind = "bank"
    """Registry key of this controller kind (:class:`ffgen.controller.Controller`)."""

    def __post_init__(self):
        check_name(self.name)
        if not self.designs or len(self.designs) != len(self.labels):
            raise CodegenError("a bank needs one label per design and at least one design")
        for label in self.labels:
            check_name(label)
        upper = [macro_prefix(label) for label in self.labels]
        if len(set(upper)) != len(upper):
            raise CodegenError("bank labels must differ (upper-cased): " + ", ".join(self.labels))
        if len({ff.fs for ff in self.designs}) != 1:
            raise CodegenError("the designs of a bank must share one sampling rate")

    @property
    def fs(self) -> float:
        return self.designs[0].fs

    @property
    def dt(self) -> float:
        return self.designs[0].dt

    @property
    def input_ports(self) -> tuple:
        return (derivative_port(0),)

    @property
    def output_ports(self) -> tuple:
        return (COMMAND_PORT,)

    def with_name(self, name: str) -> Bank:
        return replace(self, name=name)

    def to_dict(self) -> dict:
        return {
            "name": self.name,
            "kind": self.kind,
            "fs": self.fs,
            "designs": {label: ff.to_dict() for label, ff in zip(self.labels, self.designs)},
        }


def make_bank(name, designs, labels) -> Bank:
    """A :class:`Bank` from any sequences (labels as text).

    Parameters
    ----------
    name : str
        Name of the unit (files and symbols).
    designs : sequence of DiscreteFeedforward
        The designs, all at one sampling rate.
    labels : sequence
        One label per design (C identifiers, distinct when upper-cased).

    Returns
    -------
    Bank
    """
    return Bank(str(name), tuple(designs), tuple(str(label) for label in labels))


def check_bank(
    bank,
    *,
    precision="double",
    force_float=False,
    options=None,
    realization=None,
    force_precision=False,
):
    """``(reports, realization)`` of a bank after the checks of every design.

    Parameters
    ----------
    bank : Bank
    precision, force_float, options, force_precision
        As for :func:`ffgen.backends.checks.checked_report`, applied to each design.
    realization : {"direct", "difference"}, optional
        One for the whole bank; by default "difference" when any design's report asks for
        it (each design's predicted error is then checked in that realization).
    """
    checked = [
        checked_report(
            ff,
            precision=precision,
            force_float=force_float,
            options=options,
            realization=realization,
            force_precision=force_precision,
        )
        for ff in bank.designs
    ]
    reports = tuple(r for r, _ in checked)
    if realization is None:
        realization = bank_realization(reports, precision)
        for ff, report in zip(bank.designs, reports):
            check_error(report, ff.name, precision, realization, force_precision)
    return reports, realization


REGISTRY = (Kind("bank", check_bank),)
