"""Benchmark of ``ffgen track`` on a 60 s, 2 kHz record (120 000 samples), and its memory.

Target: under 2 s wall per command, start-up and design included. Prints the wall time
(best of --repeat runs, each a fresh process) and the metrics of each case, with the paper's
experimental Table 3 value where there is one (0-5 Hz BLWN column).

Memory (target: peak <= 3x the run's binary size, linear time): ``ffgen track`` on BLWN
records of increasing length, each in a fresh process that reports its peak RSS (VmHWM of
/proc/self/status, Linux). The figure per sample is the growth of the peak over the shortest
record (4 s); the run's binary size is its arrays t, desired, command and measured (32 bytes
a sample, 40 with feedback, which adds the sensor signal). The verdict is read on the longest
record, where fixed costs (libraries, caches of a few MB) no longer count.

Usage: python bench/bench_track.py [--repeat N] [--memory-seconds 300,1200,3000]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time

BLWN = "0-5,0.000254,60,0"
CASES = [
    # (label, argv, paper Table 3 RMS % for 0-5 Hz BLWN or None)
    (
        "none, 2.5 A pulse",
        ["avgA", "--no-feedforward", "--plant", "0.0A", "--pulse", "2.5A,0.5,0.5"],
        17.7,
    ),
    ("avgA BDM, 2.5 A pulse", ["avgA", "--plant", "0.0A", "--pulse", "2.5A,0.5,0.5"], 2.21),
    (
        "avgA CDM, 2.5 A pulse",
        ["avgA", "--method", "cdm", "--plant", "0.0A", "--pulse", "2.5A,0.5,0.5"],
        2.20,
    ),
    (
        "avgA BDM + LQG, 2.5 A pulse",
        ["avgA", "--lqg", "--plant", "0.0A", "--pulse", "2.5A,0.5,0.5"],
        1.20,
    ),
    ("0.0A BDM on 0.0 A", ["0.0A", "--plant", "0.0A"], 0.95),
    ("2.5A BDM on 2.5 A", ["2.5A", "--plant", "2.5A"], 2.58),
    ("avgA BDM on avgA, no hold", ["avgA", "--hold", "none"], None),
]


def _child_cpu():
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def run_case(argv, repeat):
    """Best wall time and best CPU time (user + sys) over fresh processes."""
    best, best_cpu, data = float("inf"), float("inf"), None
    for _ in range(repeat):
        cpu0 = _child_cpu()
        start = time.perf_counter()
        out = subprocess.run(
            [sys.executable, "-m", "ffgen", "track", *argv, "--blwn", BLWN, "--format", "json"],
            capture_output=True,
            text=True,
        )
        wall = time.perf_counter() - start
        cpu = _child_cpu() - cpu0
        if out.returncode != 0:
            raise SystemExit(f"ffgen track {' '.join(argv)} failed: {out.stderr.strip()}")
        best, best_cpu, data = min(best, wall), min(best_cpu, cpu), json.loads(out.stdout)
    return best, best_cpu, data


# VmHWM, the peak RSS of this process's own memory: ru_maxrss would also count the parent's
# pages, which the exec inherits the high-water mark of
_PEAK = (
    "import sys; from ffgen.cli import main; code = main(sys.argv[1:]); "
    "hwm = [ln.split()[1] for ln in open('/proc/self/status') if ln.startswith('VmHWM')]; "
    "print('peak_rss_kib', hwm[0], file=sys.stderr); raise SystemExit(code)"
)


def peak_rss(argv):
    """(peak RSS in bytes, wall s) of ``ffgen track argv`` in a fresh process."""
    start = time.perf_counter()
    out = subprocess.run(
        [sys.executable, "-c", _PEAK, "track", *argv, "--format", "json"],
        capture_output=True,
        text=True,
    )
    wall = time.perf_counter() - start
    if out.returncode != 0:
        raise SystemExit(f"ffgen track {' '.join(argv)} failed: {out.stderr.strip()}")
    line = [ln for ln in out.stderr.splitlines() if ln.startswith("peak_rss_kib")][-1]
    return 1024 * int(line.split()[1]), wall


def memory(seconds):
    """Peak RSS growth per sample of open-loop, pulsed and LQG tracks over BLWN lengths."""
    print()
    print("memory: ffgen track, BLWN 0-5 Hz at 2 kHz, peak RSS of a fresh process")
    print(
        f"{'case':24s} {'seconds':>8s} {'samples':>9s} {'peak MiB':>9s} {'wall s':>7s} "
        f"{'B/sample':>9s} {'x binary':>9s}"
    )
    cases = [
        ("open loop", ["avgA"], 32),
        ("pulse", ["avgA", "--plant", "0.0A", "--pulse", "2.5A,0.5,0.5"], 32),
        ("LQG feedback", ["avgA", "--lqg"], 40),
    ]
    worst = 0.0
    for label, argv, binary in cases:
        base, _ = peak_rss([*argv, "--blwn", "0-5,0.000254,4,0"])
        for sec in seconds:
            n = int(sec * 2000)
            peak, wall = peak_rss([*argv, "--blwn", f"0-5,0.000254,{sec:g},0"])
            per = (peak - base) / (n - 8000)
            if sec == max(seconds):
                worst = max(worst, per / binary)
            print(
                f"{label:24s} {sec:8g} {n:9d} {peak / 2**20:9.1f} {wall:7.2f} {per:9.1f} "
                f"{per / binary:9.2f}"
            )
    print(
        f"largest peak / binary size at {max(seconds):g} s: {worst:.2f} "
        f"({'meets' if worst <= 3 else 'MISSES'} the 3x target)"
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument(
        "--memory-seconds",
        default="300,1200,3000",
        help="BLWN lengths (s) of the memory table; empty: skip it",
    )
    args = parser.parse_args()
    print(f"ffgen track, BLWN {BLWN} (60 s at 2 kHz = 120000 samples), best of {args.repeat}")
    print(f"machine load (1 min): {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs")
    print(
        f"{'case':32s} {'wall s':>7s} {'cpu s':>6s} {'RMS %':>7s} {'paper':>6s} {'peak %':>7s} "
        f"{'J1 ms':>6s} {'J2 %':>6s} {'FEI amp':>8s} {'FEI ms':>7s}"
    )
    worst = 0.0
    for label, argv, paper in CASES:
        wall, cpu, d = run_case(argv, args.repeat)
        worst = max(worst, wall)
        print(
            f"{label:32s} {wall:7.2f} {cpu:6.2f} {d['rms_error_percent']:7.3f} "
            f"{paper if paper is not None else '-':>6} {d['peak_error_percent']:7.3f} "
            f"{d['J1_ms']:6.2f} {d['J2_percent']:6.3f} {d['fei_amplitude']:8.5f} "
            f"{d['fei_delay_ms']:7.3f}"
        )
    verdict = "meets" if worst < 2.0 else "MISSES"
    print(f"slowest case {worst:.2f} s: {verdict} the 2 s target")
    if args.memory_seconds:
        memory([float(x) for x in args.memory_seconds.split(",")])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
