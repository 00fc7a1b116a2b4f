"""ffgen: feedforward actuator controllers for real-time hybrid simulation.

Flow (one package per layer): :mod:`ffgen.derive` (parser -> Plant -> inverse/split ->
stencils -> discretize -> closed forms -> :class:`DiscreteFeedforward`) ->
:mod:`ffgen.backends` (code), :mod:`ffgen.analysis` (evidence and designers),
:mod:`ffgen.rths` (the benchmark loop), :mod:`ffgen.report` (tables and reports);
:mod:`ffgen.fit` produces the same DiscreteFeedforward from a frequency-domain target,
:mod:`ffgen.identify` a Plant from test records; :mod:`ffgen.files` reads and writes user files,
:mod:`ffgen.config` reads design files. Each layer's docstring lists its public names by topic.

Everything loads lazily (``ffgen.derive``, ``ffgen.Plant``, ...: on first use), so
``import ffgen`` loads neither NumPy nor SymPy, SciPy or CasADi.

Most used
---------
   design                -- design the discrete feedforward controller of a plant
   Plant                 -- continuous transfer function G(s) = N(s)/D(s), exact coefficients
   as_plant              -- a Plant from a name, a model string, (num, den) or an LTI object
   builtin_names         -- the names of the paper's built-in models
   DiscreteFeedforward   -- causal controller G_FF(z) = B(z^-1)/A(z^-1)
   FFGenError            -- the base of every error ffgen raises on bad input
   __version__           -- the package version
"""

import importlib
from typing import TYPE_CHECKING

from ffgen.lazy import attach

if TYPE_CHECKING:  # the lazy names, for static readers (type checkers, the API reference)
    from ffgen.derive.builtins import builtin_names as builtin_names
    from ffgen.derive.design import design as design
    from ffgen.derive.feedforward import DiscreteFeedforward as DiscreteFeedforward
    from ffgen.derive.plant import Plant as Plant
    from ffgen.derive.plant import as_plant as as_plant
    from ffgen.errors import FFGenError as FFGenError
    from ffgen.version import __version__ as __version__

LAYERS = (
    "derive",
    "fit",
    "identify",
    "analysis",
    "designers",
    "backends",
    "rths",
    "report",
    "files",
    "config",
)
"""The layer packages, reachable as attributes of ``ffgen`` (imported on first use)."""

_getattr, _dir, __all__ = attach(
    __name__,
    {
        "derive.design": ("design",),
        "derive.plant": ("Plant", "as_plant"),
        "derive.builtins": ("builtin_names",),
        "derive.feedforward": ("DiscreteFeedforward",),
        "errors": ("FFGenError",),
        "version": ("__version__",),
    },
)


def __getattr__(name: str):
    if name in LAYERS:
        return importlib.import_module(f"{__name__}.{name}")
    return _getattr(name)


def __dir__() -> list:
    return sorted(set(_dir()) | set(LAYERS))
