"""The reference step of the adaptive feedforward (:mod:`ffgen.designers.adaptive`).

:class:`AdaptiveRunner` runs the equations of that module's docstring sample by sample in plain
Python floats, in the order the generated C, Python and MATLAB code follow (they are tested
against it to rounding, the C bit for bit). The RLS law needs square roots and the generated
C has no libm: :func:`newton_sqrt` is the one root both use.
"""

from __future__ import annotations

from ffgen.analysis.bad_data import (
    BAD_COMMAND,
    BAD_INPUT,
    CLIPPED,
    REG_LIMIT,
    SKIPPED_UPDATE,
    input_limits,
    is_bad,
)

__all__ = ["AdaptiveRunner", "newton_sqrt", "SQRT_ITERATIONS", "GRADIENT_EPS"]

GRADIENT_EPS = 1e-12  # V^2: keeps the normalized gradient finite at rest
SQRT_ITERATIONS = 5  # Newton steps from a secant guess on [1/4, 1]: error 6e-2 -> below 1 ulp
_BIG, _SMALL = 2.0**64, 2.0**-64
_DBL_MAX = 1.7976931348623157e308


def newton_sqrt(y: float) -> float:
    """sqrt(y) from +, * and / only, the same operations as the generated C (no libm there).

    y is scaled by exact powers of 4 into [1/4, 1], where the secant 1/3 + 2/3 y is within 6 %
    of sqrt(y); SQRT_ITERATIONS Newton steps g <- (g + y / g) / 2 square that error each time,
    so the result is within an ulp or two of the correctly rounded root. 0, +inf, NaN (and the
    negative values the step never takes) are returned as they are.

    Parameters
    ----------
    y : float
        The number whose square root is wanted.
    """
    if not 0.0 < y <= _DBL_MAX:
        return y
    r = 1.0
    while y > _BIG:
        y *= _SMALL * _SMALL
        r *= _BIG
    while y < _SMALL:
        y *= _BIG * _BIG
        r *= _SMALL
    while y > 1.0:
        y *= 0.25
        r *= 2.0
    while y < 0.25:
        y *= 4.0
        r *= 0.5
    g = (1.0 + 2.0 * y) / 3.0
    for _ in range(SQRT_ITERATIONS):
        g = 0.5 * (g + y / g)
    return r * g


class AdaptiveRunner:
    """The reference step of an :class:`~ffgen.designers.adaptive.AdaptiveFeedforward` (plain
    Python floats).

    ``step(inputs, x_m)`` with ``inputs`` = (x, x', ...) up to ``given`` returns u_i;
    ``freeze(True)`` stops the adaptation, ``reset(x0)`` returns to the design at rest at x0.
    ``theta`` is the current theta (real units); with ``record=True`` every step's theta is
    kept in ``history``.

    Bad data (docs/safety.md): an input (x, its given derivatives, then x_m) that is not
    finite or beyond ``x_limit`` is replaced by its last good value; that step, or one whose
    command is not finite, returns the held last command and makes no update; an update is
    also skipped when e or a regressor is beyond ``REG_LIMIT``. Counts ``bad_inputs``,
    ``bad_commands``, ``skipped_updates``, ``clipped``; ``status`` holds the last step's flags.
    """

    def __init__(self, adf, record: bool = False):  # adf: ffgen.designers.AdaptiveFeedforward
        self.adf = adf
        self.record = record
        self.frozen = False
        self.reset()

    def reset(self, x0: float = 0.0) -> None:
        adf = self.adf
        m = len(adf.orders)
        na = len(adf.adapt)
        self.rel = [1.0] * m
        self.P = [[adf.p0 if i == j else 0.0 for j in range(na)] for i in range(na)]
        self.hx = [x0 if adf.given == 0 else 0.0] * len(
            adf.ff_weights[0]
        )  # history of x^(given), newest first
        order = len(adf.filter_a) - 1
        self.xf = [x0] * max(order, 1)  # F(x_m) outputs, newest first
        u0 = adf.theta0[0] * x0
        self.uf = [u0] * max(order, 1)
        depth = max((len(w) for w in adf.reg_weights), default=1)
        self.hxf = [x0] * depth  # F(x_m) history for the regressors, newest first
        self.count = 0
        self.updates = 0
        self.clipped = 0
        self.history = []
        orders = list(range(adf.given + 1)) + [0]
        self.x_limit = input_limits(orders, adf.fs)
        self.x_good = [x0 if k == 0 else 0.0 for k in orders]
        self.u_held = u0
        self.bad_inputs = 0
        self.bad_commands = 0
        self.skipped_updates = 0
        self.status = 0

    def freeze(self, on: bool = True) -> None:
        self.frozen = bool(on)

    @property
    def theta(self) -> list:
        return [r * s for r, s in zip(self.rel, self.adf.scale)]

    def _filter(self, past: list, value: float) -> float:
        a = self.adf.filter_a
        y = sum(a) * value
        for i in range(1, len(a)):
            y -= a[i] * past[i - 1]
        past.insert(0, y)
        past.pop()
        return y

    def step(self, inputs, x_m: float) -> float:
        adf = self.adf
        g = adf.given
        values = [float(inputs[k]) for k in range(g + 1)] + [float(x_m)]
        status = 0
        feedforward_bad = False  # u reads x, x', ... only: a bad x_m alone does not hold it
        for k, v in enumerate(values):
            if is_bad(v, self.x_limit[k]):
                values[k] = self.x_good[k]  # a bad sample never enters the state
                status = BAD_INPUT
                feedforward_bad = feedforward_bad or k <= g
        given, x_m = values[:-1], values[-1]
        self.hx.insert(0, given[g])
        self.hx.pop()
        psi = [
            sum(d * v for d, v in zip(ds, given)) + sum(w * h for w, h in zip(ws, self.hx))
            for ds, ws in zip(adf.ff_direct, adf.ff_weights)
        ]
        raw = sum(r * s * p for r, s, p in zip(self.rel, adf.scale, psi))
        u = min(max(raw, -adf.u_max), adf.u_max)
        clipped = u != raw
        if not u - u == 0.0:  # inf - inf and NaN: NaN
            status |= BAD_COMMAND
            self.bad_commands += 1
        elif clipped:
            status |= CLIPPED
            self.clipped += 1
        hold = feedforward_bad or bool(status & BAD_COMMAND)
        if hold:
            u = self.u_held  # F(u) below sees the command actually sent
        if status & (BAD_INPUT | BAD_COMMAND):
            self.count = 0  # no update until the substituted sample has left the histories
        xf = self._filter(self.xf, x_m)
        self.hxf.insert(0, xf)
        self.hxf.pop()
        phi = [xf] + [sum(w * h for w, h in zip(ws, self.hxf)) for ws in adf.reg_weights]
        phi = [s * p for s, p in zip(adf.scale, phi)]
        e = self.uf[0] - sum(r * p for r, p in zip(self.rel, phi))  # F(u)_{i-1}
        if self.count < adf.warmup:
            self.count += 1
        elif not (self.frozen or clipped or hold) and abs(e) > adf.dead_zone:
            if all(not is_bad(v, REG_LIMIT) for v in [e, *phi]):
                self._update([phi[i] for i in adf.adapted], e)
            else:
                status |= SKIPPED_UPDATE
                self.skipped_updates += 1
        self._filter(self.uf, u)  # F(u)_i, paired with the regressors of sample i + 1
        self.bad_inputs += status & BAD_INPUT
        self.x_good = values
        self.u_held = u
        self.status = status
        if self.record:
            self.history.append(self.theta)
        return u

    def _update(self, phi: list, e: float) -> None:
        adf = self.adf
        idx = adf.adapted
        na = len(phi)
        if adf.law == "rls":
            # normalized regression (phi, e) / |phi|: the gain no longer depends on the
            # signal's size, so one P_0 serves a millimetre test and a metre one
            norm = newton_sqrt(GRADIENT_EPS + sum(p * p for p in phi))
            phi = [p / norm for p in phi]
            e = e / norm
            P = self.P
            pphi = [sum(P[i][j] * phi[j] for j in range(na)) for i in range(na)]
            den = adf.forgetting + sum(p * q for p, q in zip(phi, pphi))
            gain = [v / den for v in pphi]
            for i in range(na):
                self.rel[idx[i]] += gain[i] * e
            lam = adf.forgetting
            # the upper triangle, mirrored: P stays exactly symmetric (rounding would make it
            # drift apart and, after some 40000 steps of a switching plant, lose definiteness)
            for i in range(na):
                for j in range(i, na):
                    P[i][j] = (P[i][j] - gain[i] * pphi[j]) / lam
                    P[j][i] = P[i][j]
            # bound each variance by p0 (P <- D P D, D diagonal, stays positive definite): a
            # direction the signal does not excite cannot take the gain of those it does
            # (P_ii <= p0 gives d_ii = 1 without a root: the generated C has no libm)
            d = [
                min(1.0, newton_sqrt(adf.p0 / P[i][i])) if P[i][i] > adf.p0 else 1.0
                for i in range(na)
            ]
            if min(d) < 1.0:
                for i in range(na):
                    for j in range(na):
                        P[i][j] *= d[i] * d[j]
        else:
            norm = GRADIENT_EPS + sum(p * p for p in phi)
            for i in range(na):
                self.rel[idx[i]] += adf.gain * e * phi[i] / norm
        for k in idx:
            self.rel[k] = min(max(self.rel[k], adf.lower[k]), adf.upper[k])
        self.updates += 1
