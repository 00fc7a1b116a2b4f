"""ffgen: feedforward actuator controllers for real-time hybrid simulation.

Flow: ``model`` (Plant) -> ``inverse`` (split, ZPETC, low-pass) -> ``discretize`` (BDM/CDM
stencils, Tustin/matched) -> :class:`DiscreteFeedforward` -> code generators, tables,
evaluation. ``fit`` produces the same DiscreteFeedforward from a frequency-domain target.

Heavy modules (SymPy, SciPy, CasADi) load lazily, so ``import ffgen`` is cheap.
"""

from ffgen.version import __version__  # noqa: F401

from ffgen.errors import FFGenError
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.builtins import builtin_names
from ffgen.derive.plant import Plant, as_plant


def design(*args, **kwargs):
    """Design a discrete feedforward controller; see :func:`ffgen.derive.design.design`.

    Imported lazily, since it needs SymPy.
    """
    from ffgen.derive.design import design as _design
    return _design(*args, **kwargs)
