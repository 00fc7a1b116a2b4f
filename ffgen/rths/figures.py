"""PNG figures of a benchmark result (matplotlib with the Agg backend, imported here only).

Per controller (nominal run): ``<label>_tracking.png`` (the specimen floor's desired
displacement y, measured x_m and reference x_r) and ``<label>_error.png`` (tracking error
x_m - y and the error against the reference x_m - x_r); for an adaptive controller also
``<label>_theta.png`` (theta_k / theta_k0 of every term over time, beside the tracking
error). With several controllers also
``J_compare.png``: J2-J9 per controller on a log scale.
"""

from __future__ import annotations

import io
import os
import re
import tempfile
from pathlib import Path

import numpy as np

from ffgen.errors import RTHSError

__all__ = ["write_figures", "file_stem"]


def file_stem(label: str) -> str:
    """A file-name-safe form of a controller label.

    Parameters
    ----------
    label : str
        A controller label.
    """
    return re.sub(r"[^A-Za-z0-9_.+-]", "_", label).strip("._") or "controller"


def _pyplot():
    # matplotlib costs about 0.5 s to import: only figures need it
    import matplotlib

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def _png(fig) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=110)
    return buffer.getvalue()


def _tracking(plt, label, tr):
    f = tr["floor"]
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(tr["t"], 1e3 * tr["xr"][:, f], color="0.6", lw=1.6, label="reference $x_r$")
    ax.plot(tr["t"], 1e3 * tr["y"][:, f], lw=1.0, label="desired $y$")
    ax.plot(tr["t"], 1e3 * tr["xm"], lw=0.7, ls="--", label="measured $x_m$")
    ax.set(
        xlabel="time (s)",
        ylabel=f"floor {f + 1} displacement (mm)",
        title=f"{label}: specimen floor, nominal plant",
    )
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def _error(plt, label, tr):
    f = tr["floor"]
    fig, ax = plt.subplots(figsize=(9, 3.6))
    ax.plot(tr["t"], 1e3 * (tr["xm"] - tr["xr"][:, f]), color="0.6", lw=0.8, label="$x_m - x_r$")
    ax.plot(tr["t"], 1e3 * (tr["xm"] - tr["y"][:, f]), lw=0.6, label="$x_m - y$ (tracking)")
    ax.set(xlabel="time (s)", ylabel="error (mm)", title=f"{label}: errors, nominal plant")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def _theta(plt, label, tr):
    f = tr["floor"]
    theta = np.asarray(tr["theta"])
    fig, (top, low) = plt.subplots(2, 1, figsize=(9, 5.4), sharex=True)
    top.plot(tr["t"], 1e3 * (tr["xm"] - tr["y"][:, f]), lw=0.6)
    top.set(ylabel="$x_m - y$ (mm)", title=f"{label}: tracking error and theta, nominal plant")
    t = tr["t"][: theta.shape[0]]
    for k in range(theta.shape[1]):
        low.plot(t, theta[:, k] / theta[0, k], lw=1.0, label=f"$\\theta_{k}$")
    low.set(xlabel="time (s)", ylabel=r"$\theta_k / \theta_{k,0}$")
    for ax in (top, low):
        ax.grid(True, alpha=0.3)
    low.legend(loc="upper right", fontsize=8, ncol=theta.shape[1])
    fig.tight_layout()
    return fig


def _compare(plt, bench):
    names = bench.settings["J_names"][1:]
    fig, ax = plt.subplots(figsize=(9, 4))
    width = 0.8 / len(bench.controllers)
    x = np.arange(len(names))
    for k, result in enumerate(bench.controllers):
        J = result["nominal"]["J"]
        values = [np.nan if J is None or v is None else max(v, 1e-3) for v in (J or [0] * 9)[1:]]
        ax.bar(
            x + (k - (len(bench.controllers) - 1) / 2) * width,
            values,
            width,
            label=result["controller"],
        )
    ax.set_yscale("log")
    ax.set_xticks(x, names)
    ax.set(ylabel="%", title="J2-J9, nominal plant")
    ax.grid(True, axis="y", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig


def write_figures(bench, out_dir) -> list:
    """Write the figures into ``out_dir`` (created if missing); returns the paths written.

    Parameters
    ----------
    bench : Benchmark
        A result of :func:`ffgen.rths.evaluate` (with its nominal traces).
    out_dir : str or Path
        Folder for the PNG files.
    """
    out = Path(out_dir)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise RTHSError(f"cannot create {str(out)!r}: {exc.strerror}") from None
    plt = _pyplot()
    figures = {}
    for result in bench.controllers:
        trace = bench.traces.get(result["controller"])
        if trace is None:
            continue
        stem = file_stem(result["controller"])
        for suffix, draw in (("tracking", _tracking), ("error", _error)):
            fig = draw(plt, result["controller"], trace)
            figures[f"{stem}_{suffix}.png"] = _png(fig)
            plt.close(fig)
        if trace.get("theta") is not None and len(trace["theta"]):
            fig = _theta(plt, result["controller"], trace)
            figures[f"{stem}_theta.png"] = _png(fig)
            plt.close(fig)
    if len(bench.controllers) > 1:
        fig = _compare(plt, bench)
        figures["J_compare.png"] = _png(fig)
        plt.close(fig)
    written = []
    for name, data in figures.items():
        fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=out)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
        os.chmod(tmp, 0o644)
        os.replace(tmp, out / name)
        written.append(out / name)
    return written
