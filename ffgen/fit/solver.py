"""CasADi Opti + Ipopt as every fit of ffgen runs it: silent, single-threaded, each run
recorded, with one judgement of success.

Used by the FIR and IIR fits (:mod:`ffgen.fit.fir`, :mod:`ffgen.fit.iir`) and by the refinement
of an identified plant (:mod:`ffgen.identify.rational`). CasADi itself is imported by the
callers, inside the functions that build an Opti problem (it costs about 0.15 s to import).

* :func:`solve` runs Ipopt once (one start of one stage of a fit), appends a
  :class:`SolverRun` (stage, start, status, iterations, time) to the fit's list of runs, and
  raises :class:`~ffgen.errors.FitError` naming the stage and start unless Ipopt succeeded.
* :func:`single_threaded` pins the BLAS and OpenMP thread pools (NumPy's OpenBLAS and the
  OpenBLAS that CasADi's Ipopt and MUMPS use) to one thread: the iterates, hence the fitted
  coefficients, then do not depend on how many cores the machine has.
"""

from __future__ import annotations

import contextlib
import time
from dataclasses import asdict, dataclass

from ffgen.errors import FitError

__all__ = [
    "ipopt_options",
    "succeeded",
    "run_ipopt",
    "solve",
    "SolverRun",
    "single_threaded",
    "SUCCESS_STATUSES",
    "MAX_CPU_TIME_S",
]

# Ipopt return statuses whose point is used. "Search_Direction_Becomes_Too_Small" is Ipopt's
# stop at a point solved as well as rounding allows (the tolerances below are tight).
SUCCESS_STATUSES = (
    "Solve_Succeeded",
    "Solved_To_Acceptable_Level",
    "Search_Direction_Becomes_Too_Small",
)
MAX_CPU_TIME_S = 600.0
"""A safety net on the CPU time of one Ipopt run (the work estimate of
:mod:`ffgen.fit.budget` refuses fits that could need more before any run starts)."""


@dataclass(frozen=True)
class SolverRun:
    """One Ipopt run of a fit: which stage and start, how it ended, what it cost."""

    stage: str  # "least squares" or "minimax"
    start: str  # where the run started, e.g. "steiglitz-mcbride"
    status: str  # Ipopt's return status
    iterations: int
    time_s: float  # wall time of the run

    def as_dict(self) -> dict:
        return asdict(self)

    def line(self) -> str:
        return (
            f"{self.stage} from {self.start}: {self.status}, {self.iterations} iterations, "
            f"{self.time_s:.3f} s"
        )


def ipopt_options(max_iter: int, tol: float, acceptable_tol: float | None = None) -> dict:
    """Options of ``Opti.solver("ipopt", ...)``: no output at all, the given limits.

    ``acceptable_tol`` None keeps Ipopt's default "acceptable" level (1e-6).

    Parameters
    ----------
    max_iter : int
        Iteration limit.
    tol : float
        Convergence tolerance.
    acceptable_tol : float, optional
        Ipopt's "acceptable" tolerance (None: its default).
    """
    options = {
        "print_time": False,
        "ipopt.print_level": 0,
        "ipopt.sb": "yes",
        "ipopt.max_iter": int(max_iter),
        "ipopt.tol": float(tol),
        "ipopt.max_cpu_time": MAX_CPU_TIME_S,
    }
    if acceptable_tol is not None:
        options["ipopt.acceptable_tol"] = float(acceptable_tol)
    return options


def succeeded(status) -> bool:
    """Whether an Ipopt return status means the point it returned is a solution.

    Parameters
    ----------
    status : str
        Ipopt's return status.
    """
    return status in SUCCESS_STATUSES


def run_ipopt(opti, options: dict):
    """Solve ``opti`` with Ipopt; ``(value, stats)`` also when Ipopt stopped without success.

    ``value(expr)`` evaluates at Ipopt's last point; ``stats["return_status"]`` says how it
    ended (judge it with :func:`succeeded`).

    Parameters
    ----------
    opti : casadi.Opti
        The problem.
    options : dict
        Ipopt options (:func:`ipopt_options`).
    """
    opti.solver("ipopt", options)
    try:
        sol = opti.solve()
    except RuntimeError:  # CasADi raises for every status it does not call a success
        return opti.debug.value, opti.stats()
    return sol.value, sol.stats()


def solve(
    opti,
    what: str,
    max_iter: int,
    tol: float,
    runs: list | None = None,
    stage: str = "",
    start: str = "",
    progress=None,
):
    """Run Ipopt for one start of a controller fit; FitError unless it :func:`succeeded`.

    The run is appended to ``runs`` (a list of :class:`SolverRun`) whether or not it
    succeeded; ``progress`` (:class:`ffgen.fit.budget.Progress`), if given, hears of every
    iteration. The error names ``what`` (the fit), the stage and the start.

    Parameters
    ----------
    opti : casadi.Opti
        The problem.
    what : str
        The fit, for the error message.
    max_iter : int
        Iteration limit.
    tol : float
        Convergence tolerance.
    runs : list, optional
        Receives the :class:`SolverRun`.
    stage : str
        The stage of the fit ("ls", "minimax"), for the record and message.
    start : str
        The start of this run, for the record and message.
    progress : Progress, optional
        Hears of every iteration.
    """
    if progress is not None:
        progress.begin(stage, start)
        if progress.shown:  # a Python call per iteration only for a bar
            opti.callback(progress.iteration)
    started = time.perf_counter()
    value, stats = run_ipopt(opti, ipopt_options(max_iter, tol, max(float(tol) * 100, 1e-9)))
    status = str(stats.get("return_status", "unknown"))
    run = SolverRun(
        stage, start, status, int(stats.get("iter_count", 0)), time.perf_counter() - started
    )
    if runs is not None:
        runs.append(run)
    if progress is not None:
        progress.end(run)
    if not succeeded(status):
        where = f" ({stage} from {start})" if stage else ""
        raise FitError(
            f"{what}{where}: the solver did not converge (Ipopt status {status}, "
            f"{run.iterations} iterations)"
        )
    return value, stats


_REGISTERED = []  # the threadpoolctl controller of CasADi's OpenBLAS, once registered


def _register_casadi_openblas(threadpoolctl) -> None:
    """Teach threadpoolctl CasADi's own OpenBLAS (a library name it does not know)."""

    class CasadiOpenBLAS(threadpoolctl.OpenBLASController):
        filename_prefixes = ("libcasadi-tp-openblas",)

    threadpoolctl.register(CasadiOpenBLAS)
    _REGISTERED.append(CasadiOpenBLAS)


@contextlib.contextmanager
def single_threaded():
    """Within the block, BLAS and OpenMP use one thread (NumPy's and CasADi's libraries)."""
    import casadi as ca  # casadi costs 0.15 s to import: only fits need it
    import threadpoolctl  # 0.05 s to import: only fits need it

    if not _REGISTERED:
        _register_casadi_openblas(threadpoolctl)
        # a throw-away problem loads Ipopt with its OpenBLAS now, so the limit reaches it
        x = ca.SX.sym("x")
        ca.nlpsol("ffgen_load", "ipopt", {"x": x, "f": x * x}, ipopt_options(1, 1e-8))
    with threadpoolctl.threadpool_limits(limits=1):
        yield
