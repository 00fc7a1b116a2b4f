"""Controllers on x and its derivatives (SourcedFeedforward) in every code generator.

One controller with one input per derivative: the C core (driven through ctypes), the Python
module, the S-function (a three-port stand-in of Simulink), the MEX gateway (GNU Octave) and
the FMU (FMPy). Expected values come from an independent computation: np.convolve of each
part's exact taps (scipy.signal.lfilter for an IIR part), summed over the inputs.
"""

from __future__ import annotations

import ctypes
import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

from ffgen.backends import c as c_target
from ffgen.backends import fmu as fmu_target
from ffgen.backends import mex as mex_target
from ffgen.backends import python as py_target
from ffgen.backends import sfunction as sfun_target
from ffgen.backends.update_generated import EXTRAS, SOURCES
from ffgen.derive.feedforward import DiscreteFeedforward
from ffgen.derive.plant import Plant
from ffgen.derive.sources import SourcedFeedforward, design_sources

FS = 2000.0
N = 4000
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
SUPPORT = Path(__file__).parents[1] / "support"
GENERATED = Path(__file__).resolve().parents[2] / "generated"


def golden():
    """The design of generated/ff_avgA_bdm2_src2: x, x', x'' of the avgA plant, BDM2 beyond,
    half a sample of lead."""
    return design_sources(Plant.builtin("avgA"), FS, given=2, accuracy=2, lead="1/2")


def hand_made():
    """No input on x, an IIR part on x' and a FIR part on x'': the branches the golden lacks."""
    return SourcedFeedforward(
        (1, 2),
        (
            DiscreteFeedforward(b=(0.02, -0.01), a=(1.0, -0.5), fs=FS, method="fit-iir", name="h"),
            DiscreteFeedforward(b=(3e-4, -2e-4, 5e-5), a=(1.0,), fs=FS, method="fit-fir", name="g"),
        ),
        FS,
        "sources-fit",
        name="hand_src",
    )


DESIGNS = {"golden": golden, "hand": hand_made}


def inputs(ff, n=N, seed=4):
    """Random x, x', x'' (one row per input of ``ff``), scaled like RTHS signals."""
    rng = np.random.default_rng(seed)
    scale = {0: 0.01, 1: 0.3, 2: 10.0}
    return np.array([scale[k] * rng.standard_normal(n) for k in ff.derivatives])


def reference(ff, xs):
    """sum_k G_k x^(k) from each part's exact taps (rounded once to double), independently."""
    total = np.zeros(xs.shape[1])
    for part, x in zip(ff.parts, xs):
        b = [float(v) for v in (part.b_exact or part.b)]
        if len(part.a) == 1:
            total += np.convolve(b, x)[: len(x)]
        else:
            total += lfilter(b, part.a, x)
    return total


def rel(got, ref) -> float:
    return float(np.max(np.abs(np.asarray(got) - ref)) / np.max(np.abs(ref)))


# -- the C core through ctypes ------------------------------------------------------------------


class Core:
    """The compiled core of one design: init, reset, step and process."""

    def __init__(self, lib, ff, real):
        self.lib, self.ff, self.real = lib, ff, real
        self.state = ctypes.create_string_buffer(4096)  # larger than any state here
        name, ptr = ff.name, ctypes.POINTER(real)
        self.step_fn = getattr(lib, f"{name}_step")
        self.step_fn.restype = real
        self.step_fn.argtypes = [ctypes.c_void_p] + [real] * len(ff.parts)
        self.process_fn = getattr(lib, f"{name}_process")
        self.process_fn.argtypes = (
            [ctypes.c_void_p] + [ptr] * (len(ff.parts) + 1) + [ctypes.c_size_t]
        )
        getattr(lib, f"{name}_reset").argtypes = [ctypes.c_void_p, real]
        self.init()

    def init(self):
        getattr(self.lib, f"{self.ff.name}_init")(self.state)

    def reset(self, x0):
        getattr(self.lib, f"{self.ff.name}_reset")(self.state, x0)

    def process(self, xs):
        dtype = np.float64 if self.real is ctypes.c_double else np.float32
        arrays = [np.ascontiguousarray(x, dtype=dtype) for x in xs]
        u = np.zeros(xs.shape[1], dtype=dtype)
        ptrs = [a.ctypes.data_as(ctypes.POINTER(self.real)) for a in arrays + [u]]
        self.process_fn(self.state, *ptrs, xs.shape[1])
        return u.astype(float)

    def step(self, *values):
        return self.step_fn(self.state, *values)


def compile_core(cc, ff, folder: Path, precision="double", realization=None) -> Core:
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in c_target.render(ff, precision=precision, realization=realization).items():
        (folder / name).write_text(text)
    lib = folder / f"lib{ff.name}.so"
    cmd = [cc, "-std=c99", *STRICT, "-O2", "-ffp-contract=off", "-shared", "-fPIC"]
    done = subprocess.run(
        [*cmd, str(folder / f"{ff.name}.c"), "-o", str(lib)], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    real = ctypes.c_double if precision == "double" else ctypes.c_float
    return Core(ctypes.CDLL(str(lib)), ff, real)


@pytest.fixture
def core(tool, tmp_path):
    gcc = tool("gcc")
    return lambda ff, **kw: compile_core(
        gcc, ff, tmp_path / f"{ff.name}_{'_'.join(map(str, kw.values()))}", **kw
    )


def test_the_golden_is_listed_with_every_target():
    assert SOURCES[0] in EXTRAS
    names = {p.name for p in (GENERATED / SOURCES[0]).iterdir()}
    stem = SOURCES[0]
    assert {f"{stem}.h", f"{stem}.c", f"{stem}.mk", f"{stem}.py", f"{stem}_sfun.c"} <= names
    assert {f"{stem}_mex.c", f"build_{stem}_mex.m", f"build_{stem}_sfun.m"} <= names
    assert golden().name == stem


@pytest.mark.parametrize("key", list(DESIGNS))
@pytest.mark.parametrize("realization", ["direct", "difference"])
def test_c_core_equals_the_sum_of_the_parts(core, key, realization):
    ff = DESIGNS[key]()
    xs = inputs(ff)
    got = core(ff, realization=realization).process(xs)
    assert rel(got, reference(ff, xs)) < 1e-13


@pytest.mark.parametrize("key", list(DESIGNS))
def test_float_core_within_float_rounding(core, key):
    ff = DESIGNS[key]()
    xs = inputs(ff)
    got = core(ff, precision="float").process(xs.astype(np.float32).astype(float))
    assert rel(got, reference(ff, xs)) < 1e-5


@pytest.mark.parametrize("key", list(DESIGNS))
def test_direct_and_difference_agree_to_rounding(core, key):
    ff = DESIGNS[key]()
    xs = inputs(ff, seed=9)
    direct = core(ff, realization="direct").process(xs)
    diff = core(ff, realization="difference").process(xs)
    assert rel(direct, diff) < 1e-13


@pytest.mark.parametrize("key", list(DESIGNS))
def test_step_equals_process_and_init_restarts(core, key):
    ff = DESIGNS[key]()
    xs = inputs(ff, n=500)
    c = core(ff)
    block = c.process(xs)
    c.init()
    steps = [c.step(*map(float, column)) for column in xs.T]
    assert np.array_equal(block, steps)


def test_reset_holds_the_dc_gain_at_rest(core):
    ff = golden()
    c = core(ff, realization="difference")
    x0 = 0.0123
    c.reset(x0)
    rest = np.array([np.full(50, x0), np.zeros(50), np.zeros(50)])
    u = c.process(rest)
    dc = float(sum(ff.parts[0].b_exact))  # only x reaches the command at rest
    assert np.max(np.abs(u - dc * x0)) <= 2 * np.finfo(float).eps * abs(dc * x0)
    c.init()
    assert np.array_equal(c.process(np.zeros((3, 20))), np.zeros(20))


def test_reset_without_an_x_input_rests_at_zero(core):
    ff = hand_made()
    c = core(ff)
    c.reset(5.0)
    assert np.array_equal(c.process(np.zeros((2, 20))), np.zeros(20))


@pytest.mark.parametrize("key", list(DESIGNS))
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("std", ["c89", "c99"])
def test_core_compiles_warning_free(tool, tmp_path, key, compiler, std):
    cc = tool(compiler)
    ff = DESIGNS[key]()
    for realization in ("direct", "difference"):
        for name, text in c_target.render(ff, realization=realization).items():
            (tmp_path / name).write_text(text)
        done = subprocess.run(
            [cc, f"-std={std}", *STRICT, "-O2", "-c", f"{ff.name}.c", "-o", "core.o"],
            cwd=tmp_path,
            capture_output=True,
            text=True,
        )
        assert done.returncode == 0, done.stderr
        symbols = subprocess.run(
            ["nm", "-u", "core.o"], cwd=tmp_path, capture_output=True, text=True
        ).stdout
        assert symbols.strip() == ""  # no library calls


def test_header_lists_each_input_its_taps_and_the_provenance():
    ff = golden()
    files = c_target.render(ff)
    header, source = files[f"{ff.name}.h"], files[f"{ff.name}.c"]
    assert re.search(
        r"_step\(ff_avgA_bdm2_src2_state \*state,\s+ff_avgA_bdm2_src2_real x,\s+"
        r"ff_avgA_bdm2_src2_real x_d1,\s+ff_avgA_bdm2_src2_real x_d2\)",
        header,
    )
    assert "lead_samples: 1/2" in header and "Provenance" in header
    for k, label in ((0, "x"), (1, "x'"), (2, "x''")):
        assert f"Input {'x' if k == 0 else f'x_d{k}'} = {label}" in source or k == 0
        assert f"#define FF_AVGA_BDM2_SRC2_D{k}_B0" in source
    # the closed form of the tap on x' (d_0 dt / (2 n_0) + d_1 / n_0) and its exact value
    assert "d_0*dt/(2*n_0) + d_1/n_0" in source and "59243809/6400000000" in source
    assert "static" not in source.replace("static const", "")
    assert max(map(len, (header + source).splitlines())) <= 100


def test_single_input_api_is_unchanged():
    """A one-input design keeps its step(state, x_desired) and its NB/NA macros."""
    ff = golden().parts[2].with_name("one_part")
    header = c_target.render(ff)["one_part.h"]
    assert "one_part_real one_part_step(one_part_state *state, one_part_real x_desired);" in header
    assert "#define ONE_PART_NB 6" in header and "N_INPUTS" not in header


def test_powerpc_750_bit_identical(tool, tmp_path):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    ff = golden()
    for name, text in c_target.render(ff, realization="difference").items():
        (tmp_path / name).write_text(text)
    xs = inputs(ff, n=2000)
    (tmp_path / "in.txt").write_text(
        "".join(" ".join(repr(float(v)) for v in col) + "\n" for col in xs.T)
    )
    (tmp_path / "drv.c").write_text(DRIVER.format(name=ff.name))
    flags = ["-std=c99", *STRICT, "-O2", "-ffp-contract=off", "drv.c", f"{ff.name}.c"]
    for cc, exe, extra in ((gcc, "x86", []), (ppc_gcc, "ppc", ["-mcpu=750", "-static"])):
        done = subprocess.run(
            [cc, *extra, *flags, "-o", exe], cwd=tmp_path, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
    out = {}
    for exe, cmd in (("x86", ["./x86"]), ("ppc", [qemu, "-cpu", "750gx", "./ppc"])):
        with open(tmp_path / "in.txt") as stdin:
            done = subprocess.run(cmd, cwd=tmp_path, stdin=stdin, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
        out[exe] = done.stdout
    assert len(out["x86"].split()) == 2000 and out["x86"] == out["ppc"]
    got = np.array([float.fromhex(v) for v in out["x86"].split()])
    assert rel(got, reference(ff, xs)) < 1e-13


DRIVER = """#include <stdio.h>
#include "{name}.h"
int main(void)
{{
    {name}_state state;
    double x, v, a;
    {name}_init(&state);
    while (scanf("%lf %lf %lf", &x, &v, &a) == 3) {{
        printf("%a\\n", (double) {name}_step(&state, x, v, a));
    }}
    return 0;
}}
"""


# -- the Python module ----------------------------------------------------------------------------


def load_module(ff, folder: Path, realization=None):
    path = folder / f"{ff.name}.py"
    path.write_text(py_target.render(ff, realization=realization)[path.name])
    spec = importlib.util.spec_from_file_location(f"gen_{ff.name}_{realization}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("key", list(DESIGNS))
@pytest.mark.parametrize("realization", ["direct", "difference"])
def test_python_module_equals_the_sum_and_the_c_core_bit_for_bit(core, tmp_path, key, realization):
    ff = DESIGNS[key]()
    mod = load_module(ff, tmp_path, realization)
    xs = inputs(ff)
    got = mod.Controller().filter(*xs)
    assert isinstance(got, np.ndarray)
    assert rel(got, reference(ff, xs)) < 1e-13
    assert np.array_equal(got, core(ff, realization=realization).process(xs))
    assert mod.DERIVATIVES == ff.derivatives and mod.B == tuple(tuple(p.b) for p in ff.parts)


def test_python_step_reset_and_lengths(tmp_path):
    ff = golden()
    mod = load_module(ff, tmp_path)
    ctrl = mod.Controller()
    ctrl.reset(0.02)
    u = ctrl.filter([0.02] * 5, [0.0] * 5, [0.0] * 5)
    assert isinstance(u, list)
    assert u == [float(sum(ff.parts[0].b_exact)) * 0.02] * 5
    ctrl.init()
    assert ctrl.step(0.0, 0.0, 0.0) == 0.0
    with pytest.raises(ValueError):
        ctrl.filter([0.0, 0.0], [0.0], [0.0, 0.0])


def test_python_doctest_runs(tmp_path):
    ff = golden()
    path = tmp_path / f"{ff.name}.py"
    path.write_text(py_target.render(ff)[path.name])
    done = subprocess.run(
        [shutil.which("python") or "python", "-m", "doctest", str(path)],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stdout + done.stderr


# -- the S-function in a three-port stand-in of Simulink -------------------------------------------


def test_sfunction_has_one_port_per_input_and_equals_the_core(tool, core, tmp_path):
    gcc = tool("gcc")
    ff = golden()
    for name, text in {**c_target.render(ff), **sfun_target.render(ff)}.items():
        (tmp_path / name).write_text(text)
    (tmp_path / "simulink.c").write_text("/* stand-in: empty */\n")
    (tmp_path / "cg_sfun.h").write_text("/* stand-in: empty */\n")
    cmd = [
        gcc,
        "-std=c99",
        *STRICT,
        "-O2",
        "-ffp-contract=off",
        "-DMATLAB_MEX_FILE",
        "-DFFSIM_MAX_PORTS=3",
    ]
    cmd += [
        f'-DSFUN_SOURCE="{ff.name}_sfun.c"',
        f"-I{tmp_path}",
        f"-I{SUPPORT}",
        str(SUPPORT / "multiport_harness.c"),
        f"{ff.name}.c",
    ]
    done = subprocess.run([*cmd, "-o", "harness"], cwd=tmp_path, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    xs = inputs(ff, n=1000)
    xs[0] += 0.02  # away from 0: the block rests at its first x
    text = "".join(" ".join(repr(float(v)) for v in col) + "\n" for col in xs.T)
    for args, rest in (([], float(xs[0, 0])), (["0.015"], 0.015)):
        done = subprocess.run(
            ["./harness", *args], cwd=tmp_path, input=text, capture_output=True, text=True
        )
        assert done.returncode == 0, done.stderr
        head, *values = done.stdout.split("\n")[:-1]
        assert head == "inputs 3 feedthrough 1 1 1"
        got = np.array([float.fromhex(v.split()[0]) for v in values])
        assert {tuple(v.split()[1:]) for v in values} == {("0", "0", "0", "0")}  # output 1
        c = core(ff, realization="direct")
        c.reset(rest)
        assert np.array_equal(got, c.process(xs))


# -- the MEX gateway in GNU Octave ----------------------------------------------------------------

OCTAVE = """
build_{name}_mex();
x = load('x.txt');
write = @(file, v) dlmwrite(file, v(:), 'precision', '%.17g');
write('u_rest.txt', {name}_mex(x(:, 1), x(:, 2), x(:, 3)));
write('u_x0.txt', {name}_mex(x(:, 1), x(:, 2), x(:, 3), 0.02));
fid = fopen('errors.txt', 'w');
bad = {{ {{x(:, 1)}}, {{x(:, 1), x(1:3, 2), x(:, 3)}}, {{x(:, 1), x(:, 2), 'a'}} }};
for k = 1:numel(bad)
  try
    {name}_mex(bad{{k}}{{:}});
    fprintf(fid, 'no error\\n');
  catch err
    fprintf(fid, '%s\\n', err.identifier);
  end
end
fclose(fid);
"""


def test_mex_takes_one_vector_per_input(tool, core, tmp_path):
    octave = shutil.which("octave-cli") or tool("octave")
    tool("mkoctfile")
    ff = golden()
    for name, text in {**c_target.render(ff), **mex_target.render(ff)}.items():
        (tmp_path / name).write_text(text)
    xs = inputs(ff, n=2000)
    (tmp_path / "x.txt").write_text(
        "".join(" ".join(repr(float(v)) for v in col) + "\n" for col in xs.T)
    )
    done = subprocess.run(
        [octave, "--norc", "--no-history", "--quiet", "--eval", OCTAVE.format(name=ff.name)],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    rest = np.loadtxt(tmp_path / "u_rest.txt")
    assert rel(rest, reference(ff, xs)) < 1e-13
    c = core(ff)
    assert np.array_equal(rest, c.process(xs))
    c.init()
    c.reset(0.02)
    assert np.array_equal(np.loadtxt(tmp_path / "u_x0.txt"), c.process(xs))
    errors = (tmp_path / "errors.txt").read_text().split()
    assert errors == [f"ffgen:{ff.name}_mex:{what}" for what in ("nargin", "x_d1", "x_d2")]


# -- the FMU in FMPy ---------------------------------------------------------------------------------


def test_fmu_has_one_input_variable_per_input_and_equals_the_python_model(tool, tmp_path):
    tool("gcc")
    fmpy = pytest.importorskip("fmpy")
    from fmpy.validation import validate_fmu  # FMPy is optional: after the skip

    ff = golden()
    path = tmp_path / f"{ff.name}.fmu"
    path.write_bytes(fmu_target.render(ff)[path.name])
    names = [v.name for v in fmpy.read_model_description(str(path)).modelVariables]
    assert names == [
        "x_desired",
        "u",
        "sample_time",
        "x_desired_d1",
        "x_desired_d2",
        *("bad_inputs", "bad_commands", "clips", "status"),  # docs/safety.md
    ]
    assert validate_fmu(str(path)) == []
    xs = np.concatenate([np.zeros((3, 10)), inputs(ff, n=800)], axis=1)  # from rest at 0
    t = np.arange(xs.shape[1]) / FS
    signals = np.array(
        list(zip(t, *xs)),
        dtype=[
            ("time", float),
            ("x_desired", float),
            ("x_desired_d1", float),
            ("x_desired_d2", float),
        ],
    )
    result = fmpy.simulate_fmu(
        str(path),
        start_time=0.0,
        stop_time=float(t[-1]),
        input=signals,
        output=["u"],
        output_interval=1 / FS,
    )
    # FMPy records the command of the step from t at t + dt (see ffgen.backends.fmu)
    model = load_module(ff, tmp_path)
    expected = model.Controller().filter(*xs)
    assert np.allclose(result["u"][1:], expected[:-1], rtol=0, atol=1e-12 * np.max(abs(expected)))
