"""Generated LQG code (ffgen.backends.lqg): C89/C99 builds, step-by-step equality with
:class:`ffgen.analysis.lqg.LQGController`, the stdlib-only Python module, determinism, bad input."""

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

from ffgen.backends.lqg import render
from ffgen.errors import CodegenError
from ffgen.analysis.lqg import design_lqg
from ffgen.derive.plant import Plant

FS = 2000.0
NAME = "lqg_avgA"

DRIVER = r"""
#include <stdio.h>
#include "NAME.h"

int main(int argc, char **argv)
{
    NAME_state st;
    FILE *in;
    double d, y;
    int n = 0;
    if (argc != 2) return 2;
    in = fopen(argv[1], "r");
    if (in == NULL) return 3;
    NAME_init(&st);
    while (fscanf(in, "%lf %lf", &d, &y) == 2) {
        if (n == 150) NAME_reset(&st);   /* reset mid-record: must restart the sequence */
        printf("%.17g\n", (double)NAME_step(&st, (REAL)d, (REAL)y));
        ++n;
    }
    fclose(in);
    return 0;
}
"""


@pytest.fixture(scope="module")
def lqg():
    return design_lqg(Plant.builtin("avgA"), FS)


@pytest.fixture(scope="module")
def inputs():
    rng = np.random.default_rng(7)
    t = np.arange(400) / FS
    desired = 1e-3 * np.sin(2 * np.pi * 3 * t)
    measured = desired * 0.97 + 1e-5 * rng.standard_normal(len(t))
    return desired, measured


def expected(lqg, desired, measured):
    lqg.reset()
    out = []
    for i, (d, y) in enumerate(zip(desired, measured)):
        if i == 150:
            lqg.reset()
        out.append(lqg.step(float(d), float(y)))
    return np.array(out)


def build_and_run(gcc, tmp_path, files, std, desired, measured, real="double", extra=()):
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    driver = DRIVER.replace("NAME", NAME).replace("REAL", real)
    (tmp_path / "driver.c").write_text(driver)
    data = tmp_path / "in.txt"
    data.write_text("".join(f"{float(d)!r} {float(y)!r}\n" for d, y in zip(desired, measured)))
    exe = tmp_path / f"run_{std}"
    cmd = [gcc, f"-std={std}", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2",
           "-ffp-contract=off", *extra, "-o", str(exe), str(tmp_path / f"{NAME}.c"),
           str(tmp_path / "driver.c")]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    out = subprocess.run([str(exe), str(data)], check=True, capture_output=True, text=True)
    return np.array([float(v) for v in out.stdout.split()])


@pytest.mark.parametrize("std", ["c89", "c99"])
def test_c_matches_python_step_by_step(tool, tmp_path, lqg, inputs, std):
    gcc = tool("gcc")
    got = build_and_run(gcc, tmp_path, render(lqg, NAME), std, *inputs)
    want = expected(lqg, *inputs)
    assert len(got) == len(want)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-18)
    assert np.max(np.abs(want)) > 1e-6  # the comparison is not of zeros


def test_c_builds_with_clang_as_well(tool, tmp_path, lqg, inputs):
    clang = tool("clang")
    got = build_and_run(clang, tmp_path, render(lqg, NAME), "c99", *inputs)
    np.testing.assert_allclose(got, expected(lqg, *inputs), rtol=1e-12, atol=1e-18)


def test_float_build_is_close(tool, tmp_path, lqg, inputs):
    gcc = tool("gcc")
    got = build_and_run(gcc, tmp_path, render(lqg, NAME, precision="float"), "c99", *inputs,
                        real="float")
    want = expected(lqg, *inputs)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4 * np.max(np.abs(want)))


def test_no_allocation_no_libm_no_mutable_statics(tool, tmp_path, lqg):
    gcc = tool("gcc")
    for name, text in render(lqg, NAME).items():
        (tmp_path / name).write_text(text)
    obj = tmp_path / "lqg.o"
    subprocess.run([gcc, "-std=c99", "-O2", "-c", "-o", str(obj), str(tmp_path / f"{NAME}.c")],
                   check=True)
    nm = subprocess.run(["nm", str(obj)], check=True, capture_output=True, text=True).stdout
    undefined = [line.split()[-1] for line in nm.splitlines() if line.split()[0] == "U"]
    assert undefined == []                                 # no malloc, no libm, no libc at all
    kinds = {line.split()[-1]: line.split()[-2] for line in nm.splitlines() if len(line.split()) == 3}
    assert not any(k in "bBdD" for k in kinds.values())    # no writable data (.bss/.data)
    exported = sorted(s for s, k in kinds.items() if k == "T")
    assert exported == [f"{NAME}_init", f"{NAME}_reset", f"{NAME}_step"]


def test_two_generated_controllers_link_together(tool, tmp_path, lqg):
    gcc = tool("gcc")
    other = design_lqg(Plant.builtin("2.5A"), FS)
    files = {**render(lqg, "fb_a"), **render(other, "fb_b")}
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    main = ('#include "fb_a.h"\n#include "fb_b.h"\nint main(void){fb_a_state a; fb_b_state b;'
            'fb_a_init(&a); fb_b_init(&b); return (fb_a_step(&a, 0.0, 0.0) + '
            'fb_b_step(&b, 0.0, 0.0)) != 0.0;}\n')
    (tmp_path / "main.c").write_text(main)
    exe = tmp_path / "both"
    subprocess.run([gcc, "-std=c89", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-o", str(exe),
                    str(tmp_path / "fb_a.c"), str(tmp_path / "fb_b.c"), str(tmp_path / "main.c")],
                   check=True, capture_output=True)
    assert subprocess.run([str(exe)]).returncode == 0


def test_python_module_equals_the_controller(tmp_path, lqg, inputs):
    text = render(lqg, NAME)[f"{NAME}.py"]
    assert "import" not in text.replace("standard library", "")  # stdlib-only: imports nothing
    path = tmp_path / f"{NAME}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(NAME, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    gen = module.LqgAvgA()
    desired, measured = inputs
    got = []
    for i, (d, y) in enumerate(zip(desired, measured)):
        if i == 150:
            gen.reset(0.0)
        got.append(gen.step(float(d), float(y)))
    assert got == expected(lqg, desired, measured).tolist()   # same arithmetic, bit for bit
    assert module.N_STATES == lqg.n_states and module.FS == FS


def test_python_module_runs_in_a_plain_interpreter(tmp_path, lqg):
    (tmp_path / f"{NAME}.py").write_text(render(lqg, NAME)[f"{NAME}.py"])
    code = (f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import {NAME} as m; "
            "c = m.LqgAvgA(); print(c.step(0.0, 1e-3))")
    out = subprocess.run([sys.executable, "-S", "-I", "-c", code], capture_output=True,
                         text=True, check=True)
    lqg.reset()
    assert float(out.stdout) == lqg.step(0.0, 1e-3)


def test_deterministic_and_marked_generated(lqg):
    first, second = render(lqg, NAME), render(design_lqg(Plant.builtin("avgA"), FS), NAME)
    assert first == second
    assert sorted(first) == [f"{NAME}.c", f"{NAME}.h", f"{NAME}.py"]
    for text in first.values():
        assert "do not edit" in text.splitlines()[1] + text.splitlines()[0]
        assert "20" + "26" not in text  # no date


@pytest.mark.parametrize("name", ["double", "1abc", "with space", "_x", ""])
def test_bad_names_are_refused(lqg, name):
    with pytest.raises(CodegenError):
        render(lqg, name)


def test_bad_precision_is_refused(lqg):
    with pytest.raises(CodegenError, match="precision"):
        render(lqg, NAME, precision="long double")
