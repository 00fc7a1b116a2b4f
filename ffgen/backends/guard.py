"""The bad-data policy of every emitted controller (docs/safety.md), one implementation of its
text per language: the limits, the status fields and the statements that guard a step.

Policy, the same in C, Python, S-function, MEX and FMU:

* an input sample that is not finite, or beyond that input's limit, is a **bad sample**: the
  last good value of that input is used in its place (histories stay time-aligned and
  finite), the step's command is the **held** last good command, ``bad_inputs`` counts it and
  the status has ``BAD_INPUT``;
* a computed command that is not finite (overflow) discards the whole step: the state keeps
  its values from before the step, the held command is returned, ``bad_commands`` counts it
  and the status has ``BAD_COMMAND``;
* a good command beyond ``±u_limit`` is clipped (``clips``, ``CLIPPED``); the default limit
  is none (the largest finite number of the arithmetic type).

The default limit of an input that is the k-th time derivative of a displacement is
``L (2 fs)^k`` with ``L`` :data:`LIMIT_M` (a displacement bounded by L moves at most 2 L per
sample, so each difference quotient at most doubles the bound per order): the numbers are
:mod:`ffgen.analysis.bad_data`'s, which the Python models follow too.
"""

from __future__ import annotations

import sys

from ffgen.analysis.bad_data import LIMIT_M, REG_LIMIT, STATUS_BITS, input_limits

__all__ = [
    "LIMIT_M",
    "REG_LIMIT",
    "STATUS_BITS",
    "input_limits",
    "largest",
    "status_doc",
    "CGuard",
    "PyGuard",
]


def largest(precision: str) -> float:
    """The largest finite number of the arithmetic type: the "no limit" of a command.

    Parameters
    ----------
    precision : {"double", "float"}
    """
    return sys.float_info.max if precision == "double" else 3.4028234663852886e38


def status_doc(name: str, ports, language: str = "c", adaptive: bool = False) -> list[str]:
    """The policy paragraph of a generated header or docstring (docs/safety.md).

    Parameters
    ----------
    name : str
        The unit's name.
    ports : sequence of str
        The guarded inputs, in the order of their limits.
    language : {"c", "python"}
    adaptive : bool
        The adaptive controller's wording (its U_MAX bound, skipped updates).
    """
    state = "state->" if language == "c" else "self."
    head = (
        f"Bad data (docs/safety.md): an input sample of {', '.join(ports)} that is not finite "
        f"or beyond its limit ({state}x_limit[k], in that order) is replaced by that input's "
        f"last good value and the step returns the held last good command; "
    )
    if adaptive:
        body = (
            "such a step, or one whose command is not finite, makes no update of theta; an "
            "update is also skipped when the error or a regressor is not finite or beyond "
            f"REG_LIMIT (no product can overflow then). Counts: {state}bad_inputs, "
            f"{state}bad_commands, {state}skipped_updates, {state}clipped; "
        )
    else:
        body = (
            "a non-finite command discards the step (the state keeps its values); a command "
            f"beyond +-{state}u_limit is clipped. Counts: {state}bad_inputs, "
            f"{state}bad_commands, {state}clips; "
        )
    bits = ", ".join(f"{bit} {n}" for n, bit, _ in STATUS_BITS)
    return [head + body + f"{state}status holds the flags of the last step ({bits})."]


class CGuard:
    """The C text of the policy for one unit: fields, macros and guard statements.

    Parameters
    ----------
    name : str
        The unit's name (its ``<name>_real`` and ``<NAME>_`` macros).
    NAME : str
        Its macro prefix.
    printer : CPrinter
        Literals in the unit's precision.
    ports : sequence of (str, float)
        Each guarded input: its C argument and its default limit.
    adaptive : bool
        The adaptive controller: its own command bound (U_MAX, counted in ``clipped``)
        instead of ``u_limit`` and ``clips``, and a count of skipped updates.
    """

    def __init__(self, name: str, NAME: str, printer, ports, adaptive: bool = False):
        self.name, self.NAME, self.printer = name, NAME, printer
        self.ports = list(ports)
        self.adaptive = adaptive
        self.real = "double" if adaptive else f"{name}_real"
        self.big = printer.literal(largest(printer.precision))

    def fields(self) -> list[dict]:
        """The state members of the policy (with their ``/**<`` docs)."""
        n, real = len(self.ports), self.real
        limit = [{"decl": f"{real} u_limit", "doc": "command limit: |u| <= u_limit (clipped)"}]
        clips = [{"decl": "unsigned long clips", "doc": "commands clipped to +-u_limit"}]
        if self.adaptive:
            limit = []
            clips = [
                {
                    "decl": "unsigned long skipped_updates",
                    "doc": "updates skipped: e or a regressor non-finite or beyond REG_LIMIT",
                }
            ]
        return [
            {"decl": f"{real} x_limit[{n}]", "doc": "input limits (set by init, reset)"},
            *limit,
            {"decl": f"{real} x_good[{n}]", "doc": "the last good sample of each input"},
            {"decl": f"{real} u_held", "doc": "the last command returned (held on bad data)"},
            {"decl": "unsigned long bad_inputs", "doc": "steps with a bad input sample"},
            {"decl": "unsigned long bad_commands", "doc": "steps discarded: non-finite command"},
            *clips,
            {"decl": "unsigned int status", "doc": f"flags of the last step ({self.NAME}_BAD_*)"},
        ]

    def macros(self) -> list[tuple[str, str, str]]:
        """``(macro, value, doc)`` of the default limits and the status bits; the limits are
        wrapped in ``#ifndef`` by the template so a build can set them."""
        out = [
            (
                f"{arg.upper()}_LIMIT",
                self.printer.literal(limit),
                f"Default limit of {arg} (set by init and reset; define to override).",
            )
            for arg, limit in self.ports
        ]
        if self.adaptive:
            return out
        out.append(
            (
                "U_LIMIT",
                self.big,
                "Default command limit (set by init and reset; define to override): none.",
            )
        )
        return out

    def status_macros(self) -> list[tuple[str, str, str]]:
        """``(macro, value, doc)`` of the status bits."""
        return [(n, f"{bit}u", doc[0].upper() + doc[1:] + ".") for n, bit, doc in STATUS_BITS]

    def init(self) -> list[str]:
        """Init: what reset at 0 sets, and a clear status."""
        zero = self.printer.literal(0.0)
        return self.reset([zero] * len(self.ports), zero) + ["state->status = 0u;"]

    def reset(self, rests, held: str) -> list[str]:
        """Reset (and init): the limits from the macros (reset alone defines the whole state),
        counts cleared, last good inputs at rest, the held command ``held``; the caller clears
        ``status`` first (reset may set a flag).

        Parameters
        ----------
        rests : sequence of str
            The rest value of each input (C expressions).
        held : str
            The command at rest (a C expression).
        """
        lines = [
            f"state->x_limit[{k}] = {self.NAME}_{arg.upper()}_LIMIT;"
            for k, (arg, _) in enumerate(self.ports)
        ]
        if not self.adaptive:
            lines.append(f"state->u_limit = {self.NAME}_U_LIMIT;")
        lines += [f"state->x_good[{k}] = {r};" for k, r in enumerate(rests)]
        count = "state->skipped_updates = 0;" if self.adaptive else "state->clips = 0;"
        return lines + [
            f"state->u_held = {held};",
            "state->bad_inputs = 0;",
            "state->bad_commands = 0;",
            count,
        ]

    def check(self) -> list[str]:
        """Step, before anything reads an input: each bad sample replaced by its last good
        value (a comparison is false for NaN, so NaN fails the range test)."""
        lines = ["state->status = 0u;"]
        for k, (arg, _) in enumerate(self.ports):
            lim = f"state->x_limit[{k}]"
            lines += [
                f"if (!({arg} >= -{lim} && {arg} <= {lim})) {{",
                f"    {arg} = state->x_good[{k}]; /* a bad sample never enters the state */",
                f"    state->status |= {self.NAME}_BAD_INPUT;",
                "}",
            ]
        return lines

    def command(self, u: str = "u", also=()) -> list[str]:
        """Step, after the sum and before the state moves: a non-finite command (or one of
        the values ``also``, the next state) discards the step (the state keeps its values)."""
        zero = self.printer.literal(0.0)
        tests = [f"{v} - {v} == {zero}" for v in (u, *also)]
        head = [f"if (!({tests[0]})) {{ /* inf - inf and NaN: NaN */"]
        if also:
            head = [f"if (!({tests[0]}"] + [f"      && {t}" for t in tests[1:]]
            head[-1] += ")) { /* inf - inf and NaN: NaN */"
        return head + [
            f"    state->status |= {self.NAME}_BAD_COMMAND;",
            "    state->bad_commands++;",
            f"    if (state->status & {self.NAME}_BAD_INPUT) {{",
            "        state->bad_inputs++;",
            "    }",
            "    return state->u_held;",
            "}",
        ]

    def finish(self, u: str = "u") -> list[str]:
        """Step, after the state moved: the last good inputs, then the held command on a bad
        sample, else the clipped command (which becomes the held one)."""
        lines = [f"state->x_good[{k}] = {arg};" for k, (arg, _) in enumerate(self.ports)]
        return lines + [
            f"if (state->status & {self.NAME}_BAD_INPUT) {{",
            "    state->bad_inputs++;",
            "    return state->u_held;",
            "}",
            *self.clip(u),
            f"state->u_held = {u};",
        ]

    def clip(self, u: str = "u") -> list[str]:
        """Clip ``u`` to ``±state->u_limit``, counted."""
        return [
            f"if ({u} > state->u_limit) {{",
            f"    {u} = state->u_limit;",
            f"    state->status |= {self.NAME}_CLIPPED;",
            "    state->clips++;",
            f"}} else if ({u} < -state->u_limit) {{",
            f"    {u} = -state->u_limit;",
            f"    state->status |= {self.NAME}_CLIPPED;",
            "    state->clips++;",
            "}",
        ]


class PyGuard:
    """The Python text of the policy for one generated module (the same order as C).

    Parameters
    ----------
    ports : sequence of (str, float)
        Each guarded input: its argument name and its default limit.
    """

    SLOTS = ("x_limit", "u_limit", "_x_good", "_u_held", "bad_inputs", "bad_commands", "clips")

    def __init__(self, ports):
        self.ports = list(ports)

    def limits(self) -> str:
        """The tuple of default input limits (a module constant)."""
        return "(" + "".join(f"{limit!r}, " for _, limit in self.ports).rstrip(" ") + ")"

    def reset(self, rests, held: str) -> list[str]:
        """Reset: counts and flags cleared, last good inputs at rest, the held command."""
        return [
            "self._x_good = (" + "".join(f"{r}, " for r in rests).rstrip(" ") + ")",
            f"self._u_held = {held}",
            "self.bad_inputs = 0",
            "self.bad_commands = 0",
            "self.clips = 0",
            "self.status = 0",
        ]

    def check(self) -> list[str]:
        """Step: each bad sample replaced by its last good value (NaN fails the range test)."""
        lines = ["status = 0", "good = self._x_good", "lim = self.x_limit"]
        for k, (arg, _) in enumerate(self.ports):
            lines += [
                f"if not (-lim[{k}] <= {arg} <= lim[{k}]):",
                f"    {arg} = good[{k}]",
                "    status = BAD_INPUT",
            ]
        return lines

    def command(self, u: str = "u") -> list[str]:
        """Step, before the state moves: a non-finite command discards the step."""
        return [
            f"if not (-MAX_FLOAT <= {u} <= MAX_FLOAT):",
            "    self.status = status | BAD_COMMAND",
            "    self.bad_commands += 1",
            "    if status:",
            "        self.bad_inputs += 1",
            "    return self._u_held",
        ]

    def finish(self, u: str = "u") -> list[str]:
        """Step, after the state moved: held command on a bad sample, else clipped."""
        args = "".join(f"{arg}, " for arg, _ in self.ports).rstrip(" ")
        return [
            f"self._x_good = ({args})",
            "if status:",
            "    self.status = status",
            "    self.bad_inputs += 1",
            "    return self._u_held",
            *self.clip(u),
            "self.status = status",
            f"self._u_held = {u}",
        ]

    def clip(self, u: str = "u") -> list[str]:
        """Clip ``u`` to ``±self.u_limit``, counted (``status`` is a local)."""
        return [
            f"if {u} > self.u_limit:",
            f"    {u} = self.u_limit",
            "    status |= CLIPPED",
            "    self.clips += 1",
            f"elif {u} < -self.u_limit:",
            f"    {u} = -self.u_limit",
            "    status |= CLIPPED",
            "    self.clips += 1",
        ]
