"""The benchmark's sample controller (reproduces its Table 3): a phase lead on the reference and
a PI on the tracking error.

``y1 = AD(y); yp = DA(G_T y1); e = AD(yp - x_m); u = DA(G_C e)`` with the phase lead G_T and
the PI G_C by Tustin (:mod:`ffgen.rths.filters`); the PI runs in incremental form.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.errors import RTHSError
from ffgen.rths.filters import LEAD, PI_GAINS, companion, pi_increment, tustin_first_order
from ffgen.rths.kinds.base import LoopController, instances
from ffgen.rths.model import FS

__all__ = ["Sample"]


@dataclass(frozen=True)
class Sample(LoopController):
    """The benchmark's sample controller: PI plus phase lead.

    Attributes
    ----------
    label : str
        Default ``sample``.
    """

    label: str = "sample"

    kind: ClassVar[str] = "sample"
    glue: ClassVar[str] = "sample"
    feedback_role: ClassVar[str] = "pi"

    @classmethod
    def from_name(cls, name, options):
        """``sample`` (no argument).

        Parameters
        ----------
        name : ffgen.rths.names.ControllerName
            The parsed name.
        options : ffgen.rths.names.NameOptions
            Unused: the sample controller is fixed.
        """
        if name.argument is not None:
            raise RTHSError(f"controller {name.text!r}: sample takes no argument")
        return cls()

    def filters(self) -> dict:
        """The lead and the PI increment, named rths_lead and rths_pi."""
        b, a = tustin_first_order(*LEAD)
        return {
            "lead": DiscreteFeedforward(b=b, a=a, fs=FS, method="tustin", name="rths_lead"),
            "pi": pi_increment(*PI_GAINS, "rths_pi"),
        }

    def glue_context(self, parts: dict) -> dict:
        """The lead's and the PI's module names.

        Parameters
        ----------
        parts : dict
            Role -> module name.
        """
        return {"lead": parts["lead"], "pi": parts["pi"]}

    @classmethod
    def python_step(cls, code, conv):
        """The sample glue in Python (see :meth:`LoopController.python_step`).

        Parameters
        ----------
        code : ControllerCode
            The controller's code.
        conv : ffgen.rths.loop.Converters
            The converters.
        """
        mods = instances(code)
        ad, da = conv.ad, conv.da
        lead, pi = mods["lead"].step, mods["pi"].step
        acc = [0.0]

        def sample_step(y, v, a, xm):
            y1 = ad(y)
            e = ad(da(lead(y1)) - xm)
            acc[0] = acc[0] + pi(e)
            return da(acc[0])

        return sample_step

    def linear_parts(self) -> list:
        """The lead on x and the PI on e after the lead (:meth:`LoopController.linear_parts`)."""
        pi_b, _ = tustin_first_order(PI_GAINS[0], PI_GAINS[1], 1, 0)
        return [("lead", self.prefilter(), "x"), ("pi", companion(pi_b, (1.0, -1.0)), "lead-e")]

    def prefilter(self):
        """The phase lead G_T (the reference the PI follows)."""
        return companion(*tustin_first_order(*LEAD))
