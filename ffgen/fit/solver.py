"""CasADi Opti + Ipopt as every fit of ffgen runs it: silent, with one judgement of success.

Used by the FIR and IIR fits (:mod:`ffgen.fit.fir`, :mod:`ffgen.fit.iir`) and by the refinement
of an identified plant (:mod:`ffgen.identify.rational`). CasADi itself is imported by the
callers, inside the functions that build an Opti problem (it costs about 0.15 s to import).
"""

from __future__ import annotations

from ffgen.errors import FitError

__all__ = ["ipopt_options", "succeeded", "run_ipopt", "solve", "SUCCESS_STATUSES"]

# Ipopt return statuses whose point is used. "Search_Direction_Becomes_Too_Small" is Ipopt's
# stop at a point solved as well as rounding allows (the tolerances below are tight).
SUCCESS_STATUSES = ("Solve_Succeeded", "Solved_To_Acceptable_Level",
                    "Search_Direction_Becomes_Too_Small")


def ipopt_options(max_iter: int, tol: float, acceptable_tol: float | None = None) -> dict:
    """Options of ``Opti.solver("ipopt", ...)``: no output at all, the given limits.

    ``acceptable_tol`` None keeps Ipopt's default "acceptable" level (1e-6).
    """
    options = {"print_time": False, "ipopt.print_level": 0, "ipopt.sb": "yes",
               "ipopt.max_iter": int(max_iter), "ipopt.tol": float(tol)}
    if acceptable_tol is not None:
        options["ipopt.acceptable_tol"] = float(acceptable_tol)
    return options


def succeeded(status) -> bool:
    """Whether an Ipopt return status means the point it returned is a solution."""
    return status in SUCCESS_STATUSES


def run_ipopt(opti, options: dict):
    """Solve ``opti`` with Ipopt; ``(value, stats)`` also when Ipopt stopped without success.

    ``value(expr)`` evaluates at Ipopt's last point; ``stats["return_status"]`` says how it
    ended (judge it with :func:`succeeded`).
    """
    opti.solver("ipopt", options)
    try:
        sol = opti.solve()
    except RuntimeError:       # CasADi raises for every status it does not call a success
        return opti.debug.value, opti.stats()
    return sol.value, sol.stats()


def solve(opti, what: str, max_iter: int, tol: float):
    """Run Ipopt for a controller fit; FitError unless it :func:`succeeded`."""
    value, stats = run_ipopt(opti, ipopt_options(max_iter, tol, max(float(tol) * 100, 1e-9)))
    status = stats.get("return_status", "unknown")
    if not succeeded(status):
        raise FitError(f"{what}: the solver did not converge (Ipopt status {status}, "
                       f"{stats.get('iter_count', '?')} iterations)")
    return value, stats
