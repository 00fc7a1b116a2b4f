"""ffgen: feedforward actuator controllers for real-time hybrid simulation.

Flow (one package per layer): ``derive`` (parser -> Plant -> inverse/split -> stencils ->
discretize -> closed forms -> :class:`DiscreteFeedforward`) -> ``backends`` (code), ``analysis``
(evidence), ``rths`` (the benchmark loop), ``report`` (tables); ``fit`` produces the same
DiscreteFeedforward from a frequency-domain target, ``identify`` a Plant from test records.

Heavy modules (SymPy, SciPy, CasADi) load lazily, so ``import ffgen`` is cheap.
"""

from ffgen.derive.builtins import builtin_names
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant, as_plant
from ffgen.errors import FFGenError
from ffgen.version import __version__

__all__ = [
    "design",
    "Plant",
    "as_plant",
    "builtin_names",
    "DiscreteFeedforward",
    "FFGenError",
    "__version__",
]


def design(*args, **kwargs):
    """Design a discrete feedforward controller; see :func:`ffgen.derive.design.design`.

    Imported lazily: SymPy costs about 0.35 s, and ``import ffgen`` should not.
    """
    from ffgen.derive.design import design as _design

    return _design(*args, **kwargs)
