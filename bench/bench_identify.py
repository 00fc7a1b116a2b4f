"""Benchmark: identification of a 120 s, 2 kHz BLWN record (target: under 5 s wall).

Synthesizes the record of Section 5 of the paper (BLWN 0-50 Hz, 0.254 mm RMS through the
avgA model, Eq. 40, first-order-hold simulation, 5 um RMS measurement noise), writes it as CSV
and times reading it, the H1 estimate and the 3-pole fit, then the whole ``ffgen identify``
command in a fresh process. Prints the fitted model's error against the measured response and
against the true model.

Run: ``python bench/bench_identify.py``
"""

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


def synthetic_csv(path: Path, name: str = "avgA", seed: int = 0) -> None:
    n = int(DURATION * FS)
    rng = np.random.default_rng(seed)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / FS)
    spectrum[(f > 50) | (f == 0)] = 0
    u = np.fft.irfft(spectrum, n)
    u *= 0.254e-3 / np.std(u)
    plant = Plant.builtin(name)
    b, a, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / FS, method="foh")
    y = signal.lfilter(np.ravel(b), a, u) + 5e-6 * rng.standard_normal(n)
    np.savetxt(path, np.column_stack([u, y]), delimiter=",", header="command,measured",
               comments="", fmt="%.17g")


def main() -> int:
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
        cmd = [sys.executable, "-m", "ffgen", "identify", str(path), "--fs", str(FS),
               "--poles", "3", "--plant-out", str(Path(tmp) / "plant.toml"), "--format", "json"]
        c0 = time.perf_counter()
        proc = subprocess.run(cmd, capture_output=True, text=True)
        c1 = time.perf_counter()
        if proc.returncode != 0:
            print(proc.stderr, file=sys.stderr)
            return 1

    sel = (frf.f > 0) & (frf.f <= 40)
    true = Plant.builtin("avgA").freqresp(frf.f[sel])
    vs_true = 100 * np.max(np.abs(result.plant.freqresp(frf.f[sel]) / true - 1))
    api = t3 - t0
    print(f"record: {record.n_samples} samples ({DURATION:g} s at {FS:g} Hz), "
          f"{frf.n_segments} Welch segments of {frf.nperseg}")
    print(f"read CSV      {t1 - t0:7.3f} s")
    print(f"H1 estimate   {t2 - t1:7.3f} s")
    print(f"fit (SK+NLS)  {t3 - t2:7.3f} s   ({result.fit.solver_status})")
    print(f"API total     {api:7.3f} s")
    print(f"CLI total     {c1 - c0:7.3f} s   (fresh process, imports included; target "
          f"< {TARGET_S:g} s: {'ok' if c1 - c0 < TARGET_S else 'MISSED'})")
    print(f"fit error     {result.fit_error_percent:.3f} % RMS, "
          f"{result.fit.max_error_percent:.3f} % max over 0-40 Hz (vs the measured H1)")
    print(f"model error   {vs_true:.3f} % max over 0-40 Hz (vs the true avgA model, Eq. 40)")
    print(f"identified    {result.plant.to_string()}")
    return 0 if c1 - c0 < TARGET_S else 1


if __name__ == "__main__":
    raise SystemExit(main())
