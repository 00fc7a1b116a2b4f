"""Core benchmarks: prints wall times; run with `python bench/bench_core.py`.

* `ffgen design` of a 10-pole, 2-zero model at accuracy 6, whole command including start-up
  (target < 1.0 s), median of 5 runs;
* all stencils with k <= 10, p <= 10 in a fresh interpreter (target < 0.5 s), excluding the
  SymPy import, which is reported separately.
"""

import statistics
import subprocess
import sys
import time

MODEL = ("1e20*(s+50)*(s+80)/((s+10)*(s+20)*(s+30)*(s+40)*(s+60)*(s+70)*(s+90)*(s+100)"
         "*(s+110)*(s+120))")


def wall(cmd):
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)
    return time.perf_counter() - t


def main():
    cmd = [sys.executable, "-m", "ffgen", "design", MODEL, "--fs", "2000", "--accuracy", "6",
           "--format", "json"]
    runs = [wall(cmd) for _ in range(5)]
    baseline = [wall([sys.executable, "-c", "import sympy, numpy"]) for _ in range(5)]
    print(f"ffgen design (10 poles, 2 zeros, accuracy 6): median {statistics.median(runs):.3f} s "
          f"wall, min {min(runs):.3f} s   (target < 1.0 s)")
    print("  for scale: python -c 'import sympy, numpy' median "
          f"{statistics.median(baseline):.3f} s")
    probe = ("import time, sympy; from ffgen.derive.stencils import bdm_stencil; "
             "t = time.perf_counter(); "
             "[bdm_stencil(k, p) for k in range(1, 11) for p in range(1, 11)]; "
             "print(time.perf_counter() - t)")
    stencil_times = [float(subprocess.run([sys.executable, "-c", probe], check=True,
                                          capture_output=True, text=True).stdout) for _ in range(3)]
    print(f"stencils k <= 10, p <= 10 (100 stencils, fresh process): median "
          f"{statistics.median(stencil_times):.3f} s   (target < 0.5 s)")


if __name__ == "__main__":
    main()
