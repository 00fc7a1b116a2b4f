"""Generated LQG code (ffgen.backends.lqg) and the feedforward + LQG unit (render_ffl).

The LQG C: C89/C99 builds under gcc and clang with -Werror -pedantic, cppcheck, no symbols
but its own, step-by-step equality with :class:`ffgen.designers.lqg.LQGController`,
``<name>_process`` equal to the steps, bit-identical on the PowerPC 750 under qemu. The
Python module: the same numbers, stdlib only. The ``<name>_ffl`` unit: the commands of
``DiscreteFeedforward.filter`` plus the LQG, and of the tracking loop of
:func:`ffgen.analysis.simulate.simulate_tracking` with feedback, to rounding; bit-identical
on PowerPC; emitted by ``ffgen generate --lqg`` next to the C feedforward.
"""

import importlib.util
import subprocess
import sys

import numpy as np
import pytest

import ffgen
from ffgen.analysis.signals import blwn
from ffgen.analysis.simulate import simulate_tracking
from ffgen.backends import c as c_backend
from ffgen.backends.lqg import render, render_ffl
from ffgen.cli import main
from ffgen.derive.plant import Plant
from ffgen.designers.lqg import design_lqg
from ffgen.errors import CodegenError

FS = 2000.0
NAME = "lqg_avgA"
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
EPS = 2.0**-53

# Reads "desired measured" pairs; prints one command per line (%.17g round-trips a double).
# MODE "step" calls UNIT_step per sample, "process" UNIT_process on the two halves of the
# record. At sample RESET (-1: never) UNIT_reset(state, desired) puts it at rest there.
DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include HEADER

#define CAT2(a, b) a##b
#define CAT(a, b) CAT2(a, b)
#define FN(suffix) CAT(UNIT, suffix)
#define MAXN 200000L

static FN(_real) d[MAXN], y[MAXN], u[MAXN];

int main(int argc, char **argv)
{
    FN(_state) st;
    FILE *in;
    double a, b;
    long n = 0, i, reset;
    if (argc != 4) return 2;
    in = fopen(argv[1], "r");
    if (in == NULL) return 3;
    while (n < MAXN && fscanf(in, "%lf %lf", &a, &b) == 2) {
        d[n] = (FN(_real))a;
        y[n] = (FN(_real))b;
        ++n;
    }
    fclose(in);
    reset = atol(argv[3]);
    FN(_init)(&st);
    if (strcmp(argv[2], "step") == 0) {
        for (i = 0; i < n; ++i) {
            if (i == reset) FN(_reset)(&st, d[i]);
            u[i] = FN(_step)(&st, d[i], y[i]);
        }
    } else {
        long half = reset >= 0 ? reset : n / 2;
        FN(_process)(&st, d, y, u, (size_t)half);
        if (reset >= 0) FN(_reset)(&st, d[half]);
        FN(_process)(&st, d + half, y + half, u + half, (size_t)(n - half));
    }
    for (i = 0; i < n; ++i) printf("%.17g\n", (double)u[i]);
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


def expected(lqg, desired, measured, reset_at=150):
    lqg.reset()
    out = []
    for i, (d, y) in enumerate(zip(desired, measured)):
        if i == reset_at:
            lqg.reset(float(d))
        out.append(lqg.step(float(d), float(y)))
    return np.array(out)


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def write_all(folder, files):
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in files.items():
        (folder / name).write_text(text)
    return folder


def write_pairs(path, desired, measured):
    path.write_text("".join(f"{float(d)!r} {float(y)!r}\n" for d, y in zip(desired, measured)))
    return path


def build_driver(cc, folder, unit, sources, exe, std="c99", flags=()):
    (folder / "driver.c").write_text(DRIVER)
    run(
        [
            cc,
            f"-std={std}",
            *STRICT,
            "-O2",
            "-ffp-contract=off",
            *flags,
            f"-DUNIT={unit}",
            f'-DHEADER="{unit}.h"',
            f"-I{folder}",
            folder / "driver.c",
            *[folder / s for s in sources],
            "-o",
            exe,
        ]
    )
    return exe


def drive(exe, data, mode="step", reset_at=150, qemu=None):
    prefix = [qemu, "-cpu", "750gx"] if qemu else []
    return run([*prefix, exe, data, mode, str(reset_at)])


def numbers(text):
    return np.array([float(v) for v in text.split()])


# -- the LQG C ------------------------------------------------------------------------------------


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("std", ["c89", "c99"])
def test_c_matches_python_step_by_step(tool, tmp_path, lqg, inputs, compiler, std):
    cc = tool(compiler)
    folder = write_all(tmp_path, render(lqg, NAME))
    exe = build_driver(cc, folder, NAME, [f"{NAME}.c"], tmp_path / "drv", std)
    got = numbers(drive(exe, write_pairs(tmp_path / "in.txt", *inputs)))
    want = expected(lqg, *inputs)
    assert len(got) == len(want)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-18)
    assert got.tolist() == want.tolist()  # same operations in the same order: same bits
    assert np.max(np.abs(want)) > 1e-6  # the comparison is not of zeros


def test_process_equals_the_steps(tool, tmp_path, lqg, inputs):
    gcc = tool("gcc")
    folder = write_all(tmp_path, render(lqg, NAME))
    exe = build_driver(gcc, folder, NAME, [f"{NAME}.c"], tmp_path / "drv")
    data = write_pairs(tmp_path / "in.txt", *inputs)
    for reset_at in (150, -1):
        got = numbers(drive(exe, data, "process", reset_at))
        assert got.tolist() == expected(lqg, *inputs, reset_at=reset_at).tolist()


def test_float_build_is_close(tool, tmp_path, lqg, inputs):
    gcc = tool("gcc")
    files = render(lqg, NAME, precision="float")
    assert f"typedef float {NAME}_real;" in files[f"{NAME}.h"]
    folder = write_all(tmp_path, files)
    exe = build_driver(gcc, folder, NAME, [f"{NAME}.c"], tmp_path / "drv")
    got = numbers(drive(exe, write_pairs(tmp_path / "in.txt", *inputs)))
    want = expected(lqg, *inputs)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-4 * np.max(np.abs(want)))


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-O3", "-Os"])
def test_no_allocation_no_libc_no_statics(tool, tmp_path, lqg, opt):
    gcc, nm = tool("gcc"), tool("nm")
    folder = write_all(tmp_path, render(lqg, NAME))
    obj = tmp_path / "lqg.o"
    run([gcc, "-std=c89", opt, "-c", "-o", obj, folder / f"{NAME}.c"])
    table = [line.split() for line in run([nm, obj]).splitlines()]
    assert [row[-1] for row in table if row[0] == "U"] == []  # no malloc, no libm, no memcpy
    kinds = {row[-1]: row[-2] for row in table if len(row) == 3}
    assert not any(k in "bBdDcCgGsS" for k in kinds.values())  # no writable data at all
    exported = sorted(s for s, k in kinds.items() if k == "T")
    assert exported == [
        f"{NAME}_applied",
        f"{NAME}_init",
        f"{NAME}_process",
        f"{NAME}_reset",
        f"{NAME}_step",
    ]


def test_cppcheck_clean(tool, tmp_path, lqg):
    cppcheck = tool("cppcheck")
    ff = ffgen.design("avgA", fs=FS)
    feedback = design_lqg("avgA", FS, name=f"{ff.name}_lqg")
    for precision in ("double", "float"):
        write_all(
            tmp_path / precision,
            {
                **render(lqg, NAME, precision=precision),
                **render(feedback, precision=precision),
                **render_ffl(ff, feedback, precision=precision),
                **c_backend.render(ff, precision=precision),
            },
        )
    for std in ("c89", "c99"):
        run(
            [
                cppcheck,
                "--error-exitcode=1",
                "--enable=warning,style,performance,portability",
                f"--std={std}",
                "--quiet",
                f"-I{tmp_path / 'double'}",
                tmp_path / "double",
                tmp_path / "float",
            ]
        )


def test_two_generated_controllers_link_together(tool, tmp_path, lqg):
    gcc = tool("gcc")
    other = design_lqg(Plant.builtin("2.5A"), FS)
    write_all(tmp_path, {**render(lqg, "fb_a"), **render(other, "fb_b")})
    main_c = (
        '#include "fb_a.h"\n#include "fb_b.h"\nint main(void){fb_a_state a; fb_b_state b;'
        "fb_a_init(&a); fb_b_reset(&b, 0.5); return (fb_a_step(&a, 0.0, 0.0) + "
        "fb_b_step(&b, 0.5, 0.5)) != 0.0;}\n"
    )
    (tmp_path / "main.c").write_text(main_c)
    exe = tmp_path / "both"
    run(
        [
            gcc,
            "-std=c89",
            *STRICT,
            "-o",
            exe,
            tmp_path / "fb_a.c",
            tmp_path / "fb_b.c",
            tmp_path / "main.c",
        ]
    )
    assert subprocess.run([str(exe)]).returncode == 0


@pytest.mark.parametrize("precision", ["double", "float"])
def test_powerpc_750_bit_identical(tool, tmp_path, lqg, inputs, precision):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    folder = write_all(tmp_path, render(lqg, NAME, precision=precision))
    data = write_pairs(tmp_path / "in.txt", *inputs)
    ppc = build_driver(
        ppc_gcc, folder, NAME, [f"{NAME}.c"], tmp_path / "drv_ppc", flags=["-mcpu=750", "-static"]
    )
    x86 = build_driver(gcc, folder, NAME, [f"{NAME}.c"], tmp_path / "drv_x86")
    for mode in ("step", "process"):
        on_x86 = drive(x86, data, mode)
        assert len(on_x86.split()) == len(inputs[0])
        assert drive(ppc, data, mode, qemu=qemu) == on_x86


# -- the Python module ----------------------------------------------------------------------------


def load_module(tmp_path, text, name=NAME):
    path = tmp_path / f"{name}.py"
    path.write_text(text)
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_python_module_equals_the_controller(tmp_path, lqg, inputs):
    text = render(lqg, NAME)[f"{NAME}.py"]
    assert "import" not in text.replace("standard library", "")  # stdlib-only: imports nothing
    module = load_module(tmp_path, text)
    gen = module.LqgAvgA()
    desired, measured = inputs
    got = []
    for i, (d, y) in enumerate(zip(desired, measured)):
        if i == 150:
            gen.reset(float(d))
        got.append(gen.step(float(d), float(y)))
    assert got == expected(lqg, desired, measured).tolist()  # same arithmetic, bit for bit
    assert module.N_STATES == lqg.n_states and module.FS == FS
    gen.init()
    assert (
        gen.process(desired.tolist(), measured.tolist())
        == expected(lqg, desired, measured, reset_at=-1).tolist()
    )


def test_python_module_runs_in_a_plain_interpreter(tmp_path, lqg):
    (tmp_path / f"{NAME}.py").write_text(render(lqg, NAME)[f"{NAME}.py"])
    code = (
        f"import sys; sys.path.insert(0, {str(tmp_path)!r}); import {NAME} as m; "
        "c = m.LqgAvgA(); print(c.step(0.0, 1e-3))"
    )
    out = subprocess.run(
        [sys.executable, "-S", "-I", "-c", code], capture_output=True, text=True, check=True
    )
    lqg.reset()
    assert float(out.stdout) == lqg.step(0.0, 1e-3)


def test_deterministic_and_marked_generated(lqg):
    first, second = render(lqg, NAME), render(design_lqg(Plant.builtin("avgA"), FS), NAME)
    assert first == second
    assert sorted(first) == [f"{NAME}.c", f"{NAME}.h", f"{NAME}.py"]
    for text in first.values():
        assert "do not edit" in text.splitlines()[1] + text.splitlines()[0]
        assert "20" + "26" not in text  # no date


def test_c_api_as_documented(lqg):
    header = render(lqg, NAME)[f"{NAME}.h"]
    for declaration in (
        f"typedef double {NAME}_real;",
        f"void {NAME}_init({NAME}_state *state);",
        f"void {NAME}_reset({NAME}_state *state,\n    {NAME}_real x0);",
        f"#define LQG_AVGA_N_STATES {lqg.n_states}",
        "#include <stddef.h>",
    ):
        assert declaration in header
    assert "malloc" not in header and "static" not in render(lqg, NAME)[f"{NAME}.c"]


@pytest.mark.parametrize("name", ["double", "1abc", "with space", "_x", ""])
def test_bad_names_are_refused(lqg, name):
    with pytest.raises(CodegenError):
        render(lqg, name)


def test_bad_precision_is_refused(lqg):
    with pytest.raises(CodegenError, match="precision"):
        render(lqg, NAME, precision="long double")


# -- feedforward + LQG in one call (<name>_ffl) ------------------------------------------------


@pytest.fixture(scope="module")
def pair():
    """The paper's avgA BDM2 feedforward and the LQG of the same plant, as --lqg names them."""
    ff = ffgen.design("avgA", fs=FS, method="bdm", accuracy=2)
    return ff, design_lqg(ff.plant, FS, name=f"{ff.name}_lqg")


def ffl_files(ff, feedback, precision="double"):
    return {
        **c_backend.render(ff, precision=precision),
        **render(feedback, precision=precision),
        **render_ffl(ff, feedback, precision=precision),
    }


def ffl_sources(ff):
    return [f"{ff.name}.c", f"{ff.name}_lqg.c", f"{ff.name}_ffl.c"]


def feedforward_bound(ff, desired, u):
    """'To rounding': lfilter's direct form is within gamma_n sum|b_k x_{i-k}| of the exact
    FIR (Higham, Thm 3.1), the C core's realization is allowed three times that, and the
    final sum u_ff + u_fb one rounding of |u|; taken at the largest |x| and |u|."""
    n = len(ff.b) + len(ff.a)
    gamma = n * EPS / (1 - n * EPS)
    return 4 * gamma * float(np.sum(np.abs(ff.b))) * float(
        np.max(np.abs(desired))
    ) + 2 * EPS * float(np.max(np.abs(u)))


@pytest.fixture(scope="module")
def closed_loop(pair):
    """Fig. 3 simulated on the 2.5 A plant (not the design model), 0-15 Hz BLWN from rest."""
    ff, feedback = pair
    x = blwn((0.0, 15.0), 1e-3, 4.0, seed=3, fs=FS)
    loop = simulate_tracking(ff, Plant.builtin("2.5A"), x, FS, feedback=feedback)
    return x, loop


@pytest.mark.parametrize("std", ["c89", "c99"])
def test_ffl_equals_filter_plus_lqg(tool, tmp_path, pair, inputs, std):
    gcc = tool("gcc")
    ff, feedback = pair
    folder = write_all(tmp_path, ffl_files(ff, feedback))
    exe = build_driver(gcc, folder, f"{ff.name}_ffl", ffl_sources(ff), tmp_path / "drv", std)
    desired, measured = inputs
    got = numbers(drive(exe, write_pairs(tmp_path / "in.txt", desired, measured), "step", -1))
    want = ff.filter(desired) + np.array(feedback.run(desired, measured))
    assert np.max(np.abs(got - want)) <= feedforward_bound(ff, desired, want)
    assert np.max(np.abs(want)) > 1e-4


def test_ffl_reproduces_the_tracking_loop(tool, tmp_path, pair, closed_loop):
    """Fed the loop's measurements, the C unit sends the loop's commands (open loop in C)."""
    gcc = tool("gcc")
    ff, feedback = pair
    x, loop = closed_loop
    folder = write_all(tmp_path, ffl_files(ff, feedback))
    exe = build_driver(gcc, folder, f"{ff.name}_ffl", ffl_sources(ff), tmp_path / "drv")
    data = write_pairs(tmp_path / "loop.txt", loop.desired, loop.sensor)
    for mode in ("step", "process"):
        got = numbers(drive(exe, data, mode, -1))
        assert len(got) == len(x)
        assert np.max(np.abs(got - loop.command)) <= feedforward_bound(ff, x, loop.command)
    correction = loop.command - ff.filter(x)
    assert np.max(np.abs(correction)) > 1e-3 * np.max(np.abs(loop.command))  # feedback acts


def test_ffl_reset_is_rest_at_x0(tool, tmp_path, pair):
    """After reset(x0) with x_desired = x_measured = x0 the command is the DC command at
    once: no derivative spike, no correction."""
    gcc = tool("gcc")
    ff, feedback = pair
    folder = write_all(tmp_path, ffl_files(ff, feedback))
    exe = build_driver(gcc, folder, f"{ff.name}_ffl", ffl_sources(ff), tmp_path / "drv")
    x0 = 0.0123
    got = numbers(drive(exe, write_pairs(tmp_path / "c.txt", [x0] * 40, [x0] * 40), "step", 0))
    dc = float(np.sum(ff.b) / np.sum(ff.a))
    assert np.max(np.abs(got - dc * x0)) <= 1e-9 * abs(dc * x0)


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_ffl_builds_strict_c89_c99_and_cpp(tool, tmp_path, pair, compiler):
    cc = tool(compiler)
    ff, feedback = pair
    for precision in ("double", "float"):
        folder = write_all(tmp_path / precision, ffl_files(ff, feedback, precision))
        for std in ("c89", "c99"):
            run(
                [cc, f"-std={std}", *STRICT, "-O2", "-c", *[folder / s for s in ffl_sources(ff)]],
                cwd=folder,
            )
    gxx = tool("g++")
    (tmp_path / "m.cpp").write_text(
        f'#include "{ff.name}_ffl.h"\nint main() {{ '
        f"{ff.name}_ffl_state s; {ff.name}_ffl_init(&s); return "
        f"{ff.name}_ffl_step(&s, 0.0, 0.0) != 0.0; }}\n"
    )
    run(
        [
            gxx,
            "-std=c++11",
            *STRICT,
            f"-I{tmp_path / 'double'}",
            "-c",
            tmp_path / "m.cpp",
            "-o",
            tmp_path / "m.o",
        ]
    )


def test_ffl_refuses_mixed_precision_at_compile_time(tool, tmp_path, pair):
    gcc = tool("gcc")
    ff, feedback = pair
    folder = write_all(
        tmp_path,
        {**c_backend.render(ff), **render(feedback, precision="float"), **render_ffl(ff, feedback)},
    )
    res = subprocess.run(
        [gcc, "-std=c99", "-c", str(folder / f"{ff.name}_ffl.c")],
        cwd=folder,
        capture_output=True,
        text=True,
    )
    assert res.returncode != 0 and "same_real" in res.stderr


@pytest.mark.parametrize("precision", ["double", "float"])
def test_ffl_powerpc_750_bit_identical(tool, tmp_path, pair, closed_loop, precision):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    ff, feedback = pair
    _, loop = closed_loop
    folder = write_all(tmp_path, ffl_files(ff, feedback, precision))
    data = write_pairs(tmp_path / "loop.txt", loop.desired, loop.sensor)
    unit = f"{ff.name}_ffl"
    ppc = build_driver(
        ppc_gcc, folder, unit, ffl_sources(ff), tmp_path / "drv_ppc", flags=["-mcpu=750", "-static"]
    )
    x86 = build_driver(gcc, folder, unit, ffl_sources(ff), tmp_path / "drv_x86")
    on_x86 = drive(x86, data, "step", 3000)
    assert len(on_x86.split()) == len(loop.desired)
    assert drive(ppc, data, "step", 3000, qemu=qemu) == on_x86


def test_ffl_sanitizers_clean(tool, tmp_path, pair, closed_loop):
    gcc = tool("gcc")
    ff, feedback = pair
    _, loop = closed_loop
    folder = write_all(tmp_path, ffl_files(ff, feedback))
    exe = build_driver(
        gcc,
        folder,
        f"{ff.name}_ffl",
        ffl_sources(ff),
        tmp_path / "drv",
        flags=["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"],
    )
    data = write_pairs(tmp_path / "loop.txt", loop.desired, loop.sensor)
    for mode in ("step", "process"):
        assert len(drive(exe, data, mode, 3000).split()) == len(loop.desired)


def test_ffl_text_and_refusals(pair):
    ff, feedback = pair
    files = render_ffl(ff, feedback)
    assert sorted(files) == [f"{ff.name}.mk", f"{ff.name}_ffl.c", f"{ff.name}_ffl.h"]
    header = files[f"{ff.name}_ffl.h"]
    assert f'#include "{ff.name}.h"' in header and f'#include "{ff.name}_lqg.h"' in header
    assert files == render_ffl(ff, design_lqg(ff.plant, FS, name=f"{ff.name}_lqg"))
    with pytest.raises(CodegenError, match="same rate"):
        render_ffl(ff, design_lqg(ff.plant, 4000.0, name="fb"))
    with pytest.raises(CodegenError, match="different names"):
        render_ffl(ff, design_lqg(ff.plant, FS, name=ff.name))
    with pytest.raises(CodegenError, match="precision"):
        render_ffl(ff, feedback, precision="half")


def test_generate_lqg_emits_the_ffl_unit_with_the_c_core(tool, tmp_path, capsys):
    gcc = tool("gcc")
    assert main(["generate", "avgA", "--target", "c", "--lqg", "--out", str(tmp_path)]) == 0
    names = {p.name for p in tmp_path.iterdir()}
    assert {
        f"ff_avgA_bdm2{s}" for s in (".c", ".h", "_lqg.c", "_lqg.h", "_lqg.py", "_ffl.c", "_ffl.h")
    } <= names
    run(
        [
            gcc,
            "-std=c89",
            *STRICT,
            "-c",
            "ff_avgA_bdm2.c",
            "ff_avgA_bdm2_lqg.c",
            "ff_avgA_bdm2_ffl.c",
        ],
        cwd=tmp_path,
    )
    assert (
        main(["generate", "avgA", "--target", "python", "--lqg", "--out", str(tmp_path / "py")])
        == 0
    )
    assert not list((tmp_path / "py").glob("*_ffl.*"))  # no C core: no unit that includes it
    capsys.readouterr()
