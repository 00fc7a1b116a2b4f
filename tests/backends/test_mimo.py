"""Emitted code of the MIMO kind: the C unit and the Python module against scipy's lfilter per
entry, bit for bit against each other, no libc in the unit."""

import importlib.util
import subprocess
import sys

import numpy as np
import pytest
from scipy import signal

from ffgen.backends import render_files
from ffgen.backends.registry import REGISTRY
from ffgen.derive.mimo_feedforward import design_mimo
from ffgen.derive.mimo_plant import MimoPlant

STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]

# Reads rows of P desired displacements; prints P commands per line (%.17g round-trips).
# MODE "step" calls UNIT_step per row, "process" UNIT_process on two halves, with
# UNIT_reset(state, row) at the second half's first row when RESET is 1.
DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(suffix) CAT(UNIT, suffix)
#define MAXN 4000L

static FN(_real) x[MAXN * P], u[MAXN * P];

int main(int argc, char **argv)
{
    FN(_state) st;
    FILE *in;
    double v;
    long n = 0, i, half;
    int reset;
    if (argc != 4) return 2;
    in = fopen(argv[1], "r");
    if (in == NULL) return 3;
    while (n < MAXN * P && fscanf(in, "%lf", &v) == 1) x[n++] = (FN(_real))v;
    fclose(in);
    n /= P;
    half = n / 2;
    reset = atoi(argv[3]);
    FN(_init)(&st);
    if (strcmp(argv[2], "step") == 0) {
        for (i = 0; i < n; ++i) {
            if (reset && i == half) FN(_reset)(&st, x + P * i);
            FN(_step)(&st, x + P * i, u + P * i);
        }
    } else {
        FN(_process)(&st, x, u, (size_t)half);
        if (reset) FN(_reset)(&st, x + P * half);
        FN(_process)(&st, x + P * half, u + P * half, (size_t)(n - half));
    }
    for (i = 0; i < n * P; ++i) printf("%.17g\n", (double)u[i]);
    return 0;
}
"""


def run(cmd):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def write_all(folder, files):
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def expected(ff, x, reset_at=None):
    """u_i = sum_j lfilter(b_ij, a_ij, x_j), from rest (scipy; the independent reference).
    With ``reset_at`` the second part starts at rest at x[reset_at]: the history is that
    constant, i.e. the filter of the record preceded by a long run at the constant."""
    if reset_at is not None:
        lead = np.repeat(x[[reset_at]], 4000, axis=0)
        whole = np.vstack([lead, x[reset_at:]])
        return np.vstack([expected(ff, x[:reset_at]), expected(ff, whole)[len(lead) :]])
    u = np.zeros_like(x)
    for i in range(ff.size):
        for j in range(ff.size):
            e = ff.entry(i, j)
            if e.method != "zero":
                u[:, i] += signal.lfilter(e.b, e.a, x[:, j])
    return u


@pytest.fixture(scope="module")
def designs():
    triangular = MimoPlant.from_strings([["1/(s+1)", "0"], ["1/(s+2)", "1/(s+3)"]], "tri")
    return {
        "marths": design_mimo(MimoPlant.builtin("maRTHS"), fs=1024.0, accuracy=2, name="ff_m"),
        "triangular": design_mimo(triangular, fs=500.0, accuracy=2, name="ff_t"),
    }


@pytest.fixture(scope="module")
def inputs():
    t = np.arange(600) / 1024.0
    rng = np.random.default_rng(3)
    return np.column_stack(
        [5 * np.sin(2 * np.pi * 2 * t), 3 * np.sin(2 * np.pi * 5 * t + 1)]
    ) + 1e-3 * rng.standard_normal((len(t), 2))


def test_registered_for_c_and_python():
    assert REGISTRY.targets_of("mimo") == ("c", "python")


def build(tool, tmp_path, ff, std, precision="double", compiler="gcc", flags=(), exe="drive"):
    files, _ = render_files(ff, ("c",), precision=precision)
    folder = write_all(tmp_path, files)
    (folder / "driver.c").write_text(DRIVER)
    sources = [folder / n for n in files if n.endswith(".c")]
    exe = folder / exe
    run(
        [
            tool(compiler),
            f"-std={std}",
            *STRICT,
            "-O2",
            "-ffp-contract=off",
            *flags,
            f"-DUNIT={ff.name}",
            f'-DHEADER="{ff.name}.h"',
            f"-DP={ff.size}",
            f"-I{folder}",
            folder / "driver.c",
            *sources,
            "-o",
            exe,
        ]
    )
    return exe


def drive(exe, tmp_path, x, mode="step", reset=0, qemu=None):
    data = tmp_path / "x.txt"
    data.write_text("".join(" ".join(repr(float(v)) for v in row) + "\n" for row in x))
    prefix = [qemu, "-cpu", "750gx"] if qemu else []
    out = run([*prefix, exe, data, mode, reset])
    return np.array([float(v) for v in out.split()]).reshape(x.shape)


def python_module(tmp_path, ff):
    files, _ = render_files(ff, ("python",))
    write_all(tmp_path, files)
    spec = importlib.util.spec_from_file_location(ff.name, tmp_path / f"{ff.name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("which", ["marths", "triangular"])
@pytest.mark.parametrize("std", ["c89", "c99"])
def test_c_and_python_equal_lfilter_and_each_other(tool, tmp_path, designs, inputs, which, std):
    ff = designs[which]
    exe = build(tool, tmp_path, ff, std)
    got = drive(exe, tmp_path, inputs)
    want = expected(ff, inputs)
    # the SISO goldens' bound: a few rounding errors of the largest term of each sum
    scale = max(sum(np.abs(ff.entry(i, j).b).sum() for j in range(2)) for i in range(2))
    bound = 64 * 2.0**-53 * scale * np.abs(inputs).max()
    np.testing.assert_allclose(got, want, rtol=0, atol=bound)
    module = python_module(tmp_path, ff)
    ctrl = module.Controller()
    py = np.array([ctrl.step(row) for row in inputs])
    assert np.array_equal(py, got)  # the same sums in the same order: bit for bit
    for name in [m for m, _, _ in module.ENTRIES] + [ff.name]:
        sys.modules.pop(name, None)


def test_process_and_reset_equal_the_steps(tool, tmp_path, designs, inputs):
    ff = designs["marths"]
    exe = build(tool, tmp_path, ff, "c99")
    steps = drive(exe, tmp_path, inputs, "step", 1)
    assert np.array_equal(drive(exe, tmp_path, inputs, "process", 1), steps)
    want = expected(ff, inputs, reset_at=len(inputs) // 2)
    # after the reset at rest at x0 (each entry at its DC gain), the commands continue as
    # from a long run at x0: a tolerance for the truncated lead-in's tail
    scale = np.abs(want).max()
    np.testing.assert_allclose(steps, want, rtol=0, atol=1e-9 * scale)


def test_float_build_is_close(tool, tmp_path, designs, inputs):
    ff = designs["triangular"]
    exe = build(tool, tmp_path, ff, "c99", precision="float")
    got = drive(exe, tmp_path, inputs)
    want = expected(ff, inputs)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-3 * np.abs(want).max())


def test_the_unit_calls_nothing_but_its_entries(tool, tmp_path, designs):
    ff = designs["marths"]
    files, _ = render_files(ff, ("c",))
    folder = write_all(tmp_path, files)
    obj = folder / "unit.o"
    run([tool("gcc"), "-std=c89", "-O2", *STRICT, "-c", "-o", obj, folder / f"{ff.name}.c"])
    table = [line.split() for line in run([tool("nm"), obj]).splitlines()]
    undefined = sorted(row[-1] for row in table if row[0] == "U")
    entries = [f"ff_m_{i}{j}" for i in (1, 2) for j in (1, 2)]
    assert undefined == sorted(f"{e}_{f}" for e in entries for f in ("init", "reset", "step"))
    kinds = {row[-1]: row[-2] for row in table if len(row) == 3}
    assert not any(k in "bBdDcCgGsS" for k in kinds.values())  # no writable data


@pytest.mark.parametrize("precision", ["double", "float"])
def test_powerpc_750_bit_identical(tool, tmp_path, designs, inputs, precision):
    ff = designs["marths"] if precision == "double" else designs["triangular"]
    ppc = build(
        tool,
        tmp_path,
        ff,
        "c99",
        precision,
        "powerpc-linux-gnu-gcc",
        ["-mcpu=750", "-static"],
        "drive_ppc",
    )
    x86 = build(tool, tmp_path, ff, "c99", precision)
    qemu = tool("qemu-ppc")
    for mode in ("step", "process"):
        on_x86 = drive(x86, tmp_path, inputs, mode, 1)
        assert np.array_equal(drive(ppc, tmp_path, inputs, mode, 1, qemu=qemu), on_x86)
