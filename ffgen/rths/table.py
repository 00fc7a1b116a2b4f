"""The text table of a benchmark result (what ``ffgen rths`` prints without ``--format json``)."""

from __future__ import annotations

__all__ = ["text_table"]


def _num(value, digits: int = 2) -> str:
    if value is None:
        return "-"
    return f"{value:.{digits}f}"


def _row(label: str, code: str, J, j2r, j4r, peak, sat: str, status: str) -> list:
    js = ["-"] * 9 if J is None else [_num(J[0], 1)] + [_num(v) for v in J[1:]]
    return [label, code, *js, _num(j2r), _num(j4r), _num(peak, 0), sat, status]


def _status(record: dict) -> str:
    if not record["failed"]:
        return "ok"
    failure = record["failure"]
    return f"FAILED at {failure['time_s']:.3f} s: {failure['reason']}"


def text_table(bench) -> str:
    """One row per controller (nominal run); with perturbed runs also mean, std and worst.

    Parameters
    ----------
    bench : Benchmark
        A result of :func:`ffgen.rths.evaluate`.
    """
    s = bench.settings
    head = (
        f"RTHS benchmark: {s['frame']} (specimen at floor {s['specimen_floor']}), "
        f"{s['motion']} x {s['intensity']:g}, noise {'on' if s['noise'] else 'off'}, "
        f"quantization {'on' if s['quantization'] else 'off'}, seed {s['seed']}, "
        f"{s['steps']} steps at {s['fs']:g} Hz"
    )
    cols = [
        "controller",
        "code",
        "J1 ms",
        "J2 %",
        "J3 %",
        "J4 %",
        "J5 %",
        "J6 %",
        "J7 %",
        "J8 %",
        "J9 %",
        "J2/J2i",
        "J4/J4i",
        "peak F N",
        "sat AD/DA",
        "status",
    ]
    rows = []
    for result in bench.controllers:
        rec = result["nominal"]
        sat = f"{rec['saturation']['ad']}/{rec['saturation']['da']}"
        rows.append(
            _row(
                result["controller"],
                result["code"],
                rec["J"],
                rec["J2_ratio"],
                rec["J4_ratio"],
                rec["peak_force_N"],
                sat,
                _status(rec),
            )
        )
        summary = result["summary"]
        if s["perturbed_runs"] and summary["J"] is not None:
            for stat in ("mean", "std", "worst"):
                ratio = [
                    (summary[key] or {}).get(stat)
                    for key in ("J2_ratio", "J4_ratio", "peak_force_N")
                ]
                rows.append(
                    _row(
                        f"  {stat}",
                        "",
                        summary["J"][stat],
                        *ratio,
                        "",
                        f"{summary['failed']}/{summary['runs']} failed" if stat == "mean" else "",
                    )
                )
    widths = [max(len(str(r[i])) for r in rows + [cols]) for i in range(len(cols))]
    fmt = lambda r: "  ".join(  # noqa: E731
        str(v).ljust(w) if i in (0, 1, len(cols) - 1) else str(v).rjust(w)
        for i, (v, w) in enumerate(zip(r, widths))
    ).rstrip()
    lines = [head, fmt(cols)] + [fmt(r) for r in rows]
    if s["perturbed_runs"]:
        lines.append(
            f"nominal plant plus {s['perturbed_runs']} perturbed (Table 2); rows "
            "mean/std/worst over all runs with J values"
        )
    return "\n".join(lines)
