"""The work a fit may need, estimated before the first solve; and its progress on a terminal.

Every fit is a few Ipopt runs (:func:`planned_runs`): one for an FIR; for an IIR one per start
of the least-squares stage, and for minimax three more starts of the minimax stage. The cost
of one Ipopt iteration grows with the number of error terms K (grid points times plants) and
of unknowns n (measured on one core of a current x86 machine, with the fits single-threaded
by :func:`ffgen.fit.solver.single_threaded`):

* least squares, and FIR minimax (a convex problem whose constraints are quadratic): about
  ``2e-8 s * K * n^2`` plus a fixed overhead;
* IIR minimax: K nonconvex constraints in n unknowns, about ``5e-7 s * K * n^2``, and the
  sparse factorization of Ipopt's K + n linear system can fill in to a dense K x K block
  (measured: three iterations of a (16,16) fit on 4000 points took 29 s and 250 MB; on 20000
  points the fill needs 3 GB), about ``2.2e-10 s * K^3`` and ``8 K^2`` bytes.

The worst case counts ``max_iter`` iterations for every IIR run (nonconvex runs often go to the
limit) and at most 200 for an FIR (interior point methods solve the convex FIR problems in tens
of iterations). :func:`check_work` refuses a fit whose worst case exceeds
:data:`MAX_WORST_CASE_S` or whose dense fill exceeds :data:`MAX_FILL_BYTES`, saying which limit
and what to change.

:class:`Progress` shows a progress bar (:mod:`ffgen.progress`: tqdm on standard error) when
the caller asks for one (the command does on a terminal, not for JSON) and the fit has run for
more than 2 s.
"""

from __future__ import annotations

import time

from ffgen import progress as progress_module
from ffgen.errors import FitError
from ffgen.progress import progress

__all__ = [
    "planned_runs",
    "unknowns",
    "worst_case",
    "check_work",
    "Progress",
    "MAX_WORST_CASE_S",
    "MAX_FILL_BYTES",
]

MAX_WORST_CASE_S = 600.0
"""Refuse a fit whose estimated worst case (every run to its iteration limit) is longer."""
MAX_FILL_BYTES = 2e9
"""Refuse an IIR minimax fit whose dense fill (8 K^2 bytes) would need more memory."""

# (fixed s, s per K n^2) per iteration, by (IIR?, objective)
_PER_ITERATION = {
    (False, "ls"): (3e-4, 2e-8),
    (False, "minimax"): (2e-3, 2e-8),
    (True, "ls"): (3e-4, 2e-8),
    (True, "minimax"): (2e-3, 5e-7),
}
_DENSE_FILL = 2.2e-10  # s per K^3, IIR minimax
_SETUP_ITERATIONS = 10  # building the problem and its derivatives, in iterations
_FIR_ITERATIONS = 200  # at most, for the convex FIR problems
_STAGES = {"ls": "least squares", "minimax": "minimax"}


def planned_runs(na: int, objective: str) -> list[str]:
    """The objective of every Ipopt run a fit makes, in order (``na`` 0 for an FIR).

    Parameters
    ----------
    na : int
        Denominator order (0 for an FIR).
    objective : {"ls", "minimax"}
        The fit's objective.
    """
    if na == 0:
        return [objective]
    return ["ls", "ls"] + (["minimax"] * 3 if objective == "minimax" else [])


def unknowns(nb: int, na: int, objective: str, dc: bool) -> int:
    """Ipopt's unknowns: free numerator taps (one is fixed by a DC constraint), the
    denominator's reflection coefficients, and the bound s of the minimax epigraph.

    Parameters
    ----------
    nb, na : int
        Numerator and denominator orders (na 0 for an FIR; nb + 1 taps).
    objective : {"ls", "minimax"}
        The fit's objective (minimax adds the epigraph bound).
    dc : bool
        Whether a DC constraint fixes one tap.
    """
    return nb + (0 if dc else 1) + na + (1 if objective == "minimax" else 0)


def _seconds_per_iteration(run: str, rows: int, n: int, iir: bool) -> float:
    fixed, per_unit = _PER_ITERATION[(iir, run)]
    dense = _DENSE_FILL * float(rows) ** 3 if iir and run == "minimax" else 0.0
    return fixed + per_unit * rows * n * n + dense


def worst_case(rows: int, nb: int, na: int, objective: str, dc: bool, max_iter: int) -> float:
    """Seconds of the fit when every run goes to its iteration limit (see the module notes).

    Parameters
    ----------
    rows : int
        Error terms: grid points times plants.
    nb, na : int
        Numerator and denominator orders.
    objective : {"ls", "minimax"}
        The fit's objective.
    dc : bool
        Whether a DC constraint fixes one tap.
    max_iter : int
        Ipopt's iteration limit per run.
    """
    total = 0.0
    iterations = max_iter if na else min(max_iter, _FIR_ITERATIONS)
    for run in planned_runs(na, objective):
        n = unknowns(nb, na, run, dc)
        total += (iterations + _SETUP_ITERATIONS) * _seconds_per_iteration(run, rows, n, na > 0)
    return total


def check_work(
    rows: int, nb: int, na: int, objective: str, dc: bool, max_iter: int, plants: int = 1
) -> float:
    """The worst case in seconds, or FitError when the fit could not finish in reasonable
    time and memory: which limit, and the grid that would fit (``rows`` error terms are
    grid points times ``plants``).

    Parameters
    ----------
    rows : int
        Error terms: grid points times ``plants``.
    nb, na : int
        Numerator and denominator orders.
    objective : {"ls", "minimax"}
        The fit's objective.
    dc : bool
        Whether a DC constraint fixes one tap.
    max_iter : int
        Ipopt's iteration limit per run.
    plants : int
        Number of plants fitted at once (to suggest a grid that fits).
    """

    def fill(k):
        return 8.0 * k * k if na and objective == "minimax" else 0.0

    def ok(k):
        return (
            fill(k) <= MAX_FILL_BYTES
            and worst_case(k, nb, na, objective, dc, max_iter) <= MAX_WORST_CASE_S
        )

    seconds = worst_case(rows, nb, na, objective, dc, max_iter)
    if ok(rows):
        return seconds
    shape = f"IIR ({nb},{na})" if na else f"FIR of {nb + 1} taps"
    runs = len(planned_runs(na, objective))
    over = []
    if seconds > MAX_WORST_CASE_S:
        over.append(
            f"could take up to {_duration(seconds)} ({runs} solver "
            f"run{'s' if runs > 1 else ''} of up to {max_iter} iterations; limit "
            f"{_duration(MAX_WORST_CASE_S)})"
        )
    if fill(rows) > MAX_FILL_BYTES:
        over.append(
            f"could need {fill(rows) / 1e9:.1f} GB in the solver (limit "
            f"{MAX_FILL_BYTES / 1e9:g} GB)"
        )
    grid = max(_largest_rows(ok, rows) // max(plants, 1), 1)
    raise FitError(
        f"{shape} {objective} on {rows} error terms "
        + " and ".join(over)
        + f"; use a coarser grid (at most about {grid} points), fewer coefficients, "
        "objective ls or fewer iterations (max_iter)"
    )


def _largest_rows(fits, rows: int) -> int:
    """The largest number of error terms below ``rows`` that ``fits`` accepts (bisection)."""
    lo, hi = 1, rows
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if fits(mid) else (lo, mid)
    return lo


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


class Progress:
    """A bar over a fit's solver runs (:func:`ffgen.progress.progress`: tqdm on standard
    error, drawn once the fit has lasted :data:`ffgen.progress.DELAY_S`), when ``enabled``;
    the postfix names the run and its iteration."""

    def __init__(self, what: str, runs: int, enabled: bool = False):
        self._bar = None
        self._label, self._started, self._shown = "", time.monotonic(), 0.0
        if enabled:
            self._bar = progress(range(runs), total=runs, desc=what, enabled=True, unit="run")

    @property
    def shown(self) -> bool:
        """Whether there is a bar."""
        return self._bar is not None

    def begin(self, stage: str, start: str) -> None:
        self._label = f"{stage} from {start}"
        if self._bar is not None:
            self._bar.set_postfix_str(self._label, refresh=False)

    def iteration(self, i) -> None:
        """Ipopt's iteration callback: refresh the postfix at most twice a second, and only
        once the bar is due."""
        now = time.monotonic()
        if (
            self._bar is not None
            and now - self._started > progress_module.DELAY_S
            and now - self._shown > 0.5
        ):
            self._shown = now
            self._bar.set_postfix_str(f"{self._label}, iteration {int(i)}")

    def end(self, run) -> None:
        if self._bar is not None:
            self._bar.update(1)

    def close(self) -> None:
        if self._bar is not None:
            self._bar.close()
            self._bar = None
