"""Benchmark: identification of a 120 s, 2 kHz BLWN record (target: under 5 s wall), and the
memory of identifying a long one (target: peak <= 3x the record's binary size, linear time).

Synthesizes the record of Section 5 of the paper (BLWN 0-50 Hz, 0.254 mm RMS through the
avgA model, Eq. 40, first-order-hold simulation, 5 µm RMS measurement noise), writes it as CSV
and times reading it, the H1 estimate and the 3-pole fit, then the whole ``ffgen identify``
command in a fresh process. Prints the fitted model's error against the measured response and
against the true model.

Memory: ``ffgen identify`` on the 120 s record and on a --long one (default 1200 s, 2.4 million
rows), CSV and .npy, each in a fresh process reporting its peak RSS; the growth of the peak
per row, over the record's binary size (command and measured: 16 bytes a row), and the time
per row. np.loadtxt of the same CSV is the reference for the reader alone.

Run: ``python bench/bench_identify.py [--long SECONDS]``
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy import signal

from ffgen.derive.plant import Plant
from ffgen.files.records import read_record
from ffgen.identify import estimate_frf, identify_frf

FS = 2000.0
DURATION = 120.0
TARGET_S = 5.0


def synthetic_csv(
    path: Path, name: str = "avgA", seed: int = 0, duration: float = DURATION
) -> None:
    """Write the synthetic record as CSV (and, beside it, as .npy)."""
    n = int(duration * FS)
    rng = np.random.default_rng(seed)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / FS)
    spectrum[(f > 50) | (f == 0)] = 0
    u = np.fft.irfft(spectrum, n)
    u *= 0.254e-3 / np.std(u)
    plant = Plant.builtin(name)
    b, a, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / FS, method="foh")
    y = signal.lfilter(np.ravel(b), a, u) + 5e-6 * rng.standard_normal(n)
    np.savetxt(
        path,
        np.column_stack([u, y]),
        delimiter=",",
        header="command,measured",
        comments="",
        fmt="%.17g",
    )
    np.save(path.with_suffix(".npy"), np.column_stack([u, y]))


# VmHWM, the peak RSS of this process's own memory: ru_maxrss would also count the parent's
# pages, which the exec inherits the high-water mark of
_PEAK = (
    "import sys; from ffgen.cli import main; code = main(sys.argv[1:]); "
    "hwm = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')]; "
    "print('peak_rss_kib', hwm[0], file=sys.stderr); raise SystemExit(code)"
)


def peak_rss(path: Path):
    """(peak RSS in bytes, wall s) of ``ffgen identify path`` in a fresh process."""
    start = time.perf_counter()
    out = subprocess.run(
        [
            sys.executable,
            "-c",
            _PEAK,
            "identify",
            str(path),
            "--fs",
            str(FS),
            "--poles",
            "3",
            "--format",
            "json",
        ],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    if out.returncode != 0:
        raise SystemExit(f"ffgen identify {path} failed: {out.stderr.strip()}")
    line = [ln for ln in out.stderr.splitlines() if ln.startswith("peak_rss_kib")][-1]
    return 1024 * int(line.split()[1]), wall


def memory(tmp: Path, long_s: float) -> bool:
    """Peak RSS growth per row of ``ffgen identify`` from the 120 s record to a long one."""
    short, long_ = tmp / "blwn_avgA.csv", tmp / "long.csv"
    synthetic_csv(long_, duration=long_s)
    rows = (int(DURATION * FS), int(long_s * FS))
    print()
    print(
        f"memory: ffgen identify, {rows[0]} and {rows[1]} rows "
        f"({long_.stat().st_size / 2**20:.0f} MiB of CSV), peak RSS of a fresh process"
    )
    print(
        f"{'file':6s} {'peak MiB':>9s} {'(short)':>8s} {'wall s':>7s} {'B/row':>7s} "
        f"{'x binary':>9s} {'us/row':>7s}"
    )
    ok = True
    for suffix in (".csv", ".npy"):
        (p0, w0), (p1, w1) = (peak_rss(f.with_suffix(suffix)) for f in (short, long_))
        per = (p1 - p0) / (rows[1] - rows[0])
        ok &= per <= 3 * 16
        print(
            f"{suffix:6s} {p1 / 2**20:9.1f} {p0 / 2**20:8.1f} {w1:7.2f} {per:7.1f} "
            f"{per / 16:9.2f} {1e6 * (w1 - w0) / (rows[1] - rows[0]):7.2f}"
        )
    t0 = time.perf_counter()
    read_record(long_, FS)
    t1 = time.perf_counter()
    np.loadtxt(long_, delimiter=",", skiprows=1)
    t2 = time.perf_counter()
    print(f"reading the long CSV: read_record {t1 - t0:.2f} s, np.loadtxt {t2 - t1:.2f} s")
    print(f"peak growth <= 3x the binary size: {'met' if ok else 'MISSED'}")
    return ok


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--long",
        type=float,
        default=1200.0,
        help="length (s) of the long record of the memory table; 0: skip it",
    )
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "blwn_avgA.csv"
        synthetic_csv(path)
        t0 = time.perf_counter()
        record = read_record(path, FS)
        t1 = time.perf_counter()
        frf = estimate_frf(record)
        t2 = time.perf_counter()
        result = identify_frf(frf, n_poles=3, band=(0, 40))
        t3 = time.perf_counter()
        cmd = [
            sys.executable,
            "-m",
            "ffgen",
            "identify",
            str(path),
            "--fs",
            str(FS),
            "--poles",
            "3",
            "--plant-out",
            str(Path(tmp) / "plant.toml"),
            "--format",
            "json",
        ]
        c0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        c1 = time.perf_counter()
        if proc.returncode != 0:
            print(proc.stderr, file=sys.stderr)
            return 1
        memory_ok = memory(Path(tmp), args.long) if args.long else True

    sel = (frf.f > 0) & (frf.f <= 40)
    true = Plant.builtin("avgA").freqresp(frf.f[sel])
    vs_true = 100 * np.max(np.abs(result.plant.freqresp(frf.f[sel]) / true - 1))
    api = t3 - t0
    print(
        f"record: {record.n_samples} samples ({DURATION:g} s at {FS:g} Hz), "
        f"{frf.n_segments} Welch segments of {frf.nperseg}"
    )
    print(f"read CSV      {t1 - t0:7.3f} s")
    print(f"H1 estimate   {t2 - t1:7.3f} s")
    print(f"fit (SK+NLS)  {t3 - t2:7.3f} s   ({result.fit.solver_status})")
    print(f"API total     {api:7.3f} s")
    print(
        f"CLI total     {c1 - c0:7.3f} s   (fresh process, imports included; target "
        f"< {TARGET_S:g} s: {'ok' if c1 - c0 < TARGET_S else 'MISSED'})"
    )
    print(
        f"fit error     {result.fit_error_percent:.3f} % RMS, "
        f"{result.fit.max_error_percent:.3f} % max over 0-40 Hz (vs the measured H1)"
    )
    print(f"model error   {vs_true:.3f} % max over 0-40 Hz (vs the true avgA model, Eq. 40)")
    print(f"identified    {result.plant.to_string()}")
    return 0 if c1 - c0 < TARGET_S and memory_ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
