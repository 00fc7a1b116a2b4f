"""``auto``: the feedforward (with or without feedback) that :func:`ffgen.rths.auto.choose`
predicts best for the run's frame and motion, designed on the nominal plant.

``auto`` tries every candidate without feedback and with a PI or LQG; ``auto+pi`` and
``auto+lqg`` (or a default feedback) fix the feedback. The controller is the chosen
:class:`~ffgen.rths.kinds.feedforward.Feedforward` under the label ``auto:<candidate>``, and
carries the table of every candidate (:attr:`Auto.choice`).
"""

from __future__ import annotations

from dataclasses import dataclass, field, fields
from typing import ClassVar

from ffgen.errors import RTHSError
from ffgen.rths.kinds.feedforward import FEEDBACKS, Feedforward

__all__ = ["Auto"]


@dataclass(frozen=True)
class Auto(Feedforward):
    """The chosen feedforward controller and the chooser's table.

    Attributes
    ----------
    choice : ffgen.rths.auto.Choice
        Every candidate with its predicted figures and verdict.
    """

    choice: object = field(default=None, compare=False, repr=False)

    kind: ClassVar[str] = "auto"

    @classmethod
    def accepts(cls, obj) -> bool:
        """None: ``auto`` is only made from its name.

        Parameters
        ----------
        obj : object
            A design object.
        """
        return False

    @classmethod
    def from_name(cls, name, options):
        """``auto``, ``auto+pi``, ``auto+lqg``: the best candidate for ``options.setup``.

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name (no argument; its feedback fixes the candidates' feedback).
        options : ffgen.rths.names.NameOptions
            ``setup``: the run the candidates are judged for (default: case 1, El Centro);
            ``feedback``: the default feedback; ``seed``: seeds the check plants.
        """
        from ffgen.rths.auto import choose
        from ffgen.rths.benchmark import make_setup

        if name.argument is not None:
            raise RTHSError(f"controller {name.text!r}: auto takes no argument")
        feedback = name.feedback or options.feedback
        setup = options.setup if options.setup is not None else make_setup()
        choice = choose(
            setup,
            feedbacks=(feedback,) if feedback else FEEDBACKS,
            seed=setup.seed,
        )
        chosen = choice.controller
        values = {f.name: getattr(chosen, f.name) for f in fields(chosen) if f.init}
        return cls(**values, choice=choice)
