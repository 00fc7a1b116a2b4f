"""Simulink Level-2 S-function target (ffgen.backends.sfunction).

No Simulink here: the generated S-function is compiled against tests/support/simstruc.h, a
small stand-in written for these tests (not from MathWorks), in one translation unit with
tests/support/sfun_harness.c, which plays Simulink (sizes, DWork per block, sample times,
initial conditions, then mdlOutputs/mdlUpdate per sample, terminate) and can also drive the
standalone C core (target "c") directly. Expected values come from scipy.signal.lfilter and
from independent runs of the core, never from the S-function itself.
"""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

import ffgen
from ffgen.backends import c as c_target
from ffgen.backends import sfunction
from ffgen.errors import CodegenError, FFGenError

SUPPORT = Path(__file__).parents[1] / "support"
N_SAMPLES = 20000
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror", "-ffp-contract=off", "-O2"]


# -- designs and inputs ----------------------------------------------------------------------
_DESIGNS = {}


def design(kind: str):
    """The paper's avgA BDM2 FIR, or an IIR design of a plant with a zero."""
    if kind not in _DESIGNS:
        if kind == "fir":
            _DESIGNS[kind] = ffgen.design("avgA", fs=2000, method="bdm", accuracy=2)
        else:
            _DESIGNS[kind] = ffgen.design(
                "1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))", fs=2000, name="ff_zero_bdm2"
            )
    return _DESIGNS[kind]


def desired(seed: int, n: int = N_SAMPLES, start: float = 0.02) -> np.ndarray:
    """A desired displacement in m: offset, slow sine and small noise (not at rest at 0)."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 2000.0
    return start + 0.01 * np.sin(2 * np.pi * 1.3 * t) + 1e-4 * rng.standard_normal(n)


def rel_error(y, ref) -> float:
    return float(np.max(np.abs(np.asarray(y) - ref)) / np.max(np.abs(ref)))


def lfilter_from_rest_at(ff, x, x0, settle=4000):
    """lfilter over x after `settle` samples held at x0 (rest at x0 when x starts)."""
    ref = lfilter(ff.b, ff.a, np.concatenate([np.full(settle, x0), x]))
    return ref[settle:]


# -- building and running the harness --------------------------------------------------------
_BUILDS = {}


def write_sources(folder: Path, ff, precision="double") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    files = dict(c_target.render(ff, precision=precision))
    files.update(sfunction.render(ff, precision=precision))
    for name, text in files.items():
        (folder / name).write_text(text)
    # Empty stand-ins of the two files the S-function's standard ending includes.
    (folder / "simulink.c").write_text("/* test stand-in of simulink.c: empty */\n")
    (folder / "cg_sfun.h").write_text("/* test stand-in of cg_sfun.h: empty */\n")


def compile_harness(folder: Path, ff, compiler: str, std: str, mexfile: bool, extra=()) -> Path:
    exe = folder / f"harness_{Path(compiler).name}_{std}_{int(mexfile)}_{len(extra)}"
    cmd = [
        compiler,
        f"-std={std}",
        *STRICT,
        *extra,
        f"-I{folder}",
        f"-I{SUPPORT}",
        f"-DFF_NAME={ff.name}",
        f'-DSFUN_SOURCE="{ff.name}_sfun.c"',
        str(SUPPORT / "sfun_harness.c"),
        str(folder / f"{ff.name}.c"),
        "-o",
        str(exe),
    ]
    if mexfile:
        cmd.insert(1, "-DMATLAB_MEX_FILE")
    done = subprocess.run(cmd, capture_output=True, text=True)
    assert done.returncode == 0, f"{' '.join(cmd)}\n{done.stderr}"
    return exe


@pytest.fixture
def build(tool, tmp_path_factory):
    """build(kind, precision=..., compiler=..., std=..., mexfile=..., extra=()) -> harness."""
    gcc = tool("gcc")

    def _build(kind, *, precision="double", compiler=None, std="c99", mexfile=True, extra=()):
        key = (kind, precision, compiler or gcc, std, mexfile, tuple(extra))
        if key not in _BUILDS:
            ff = design(kind)
            folder = tmp_path_factory.mktemp(f"sfun_{kind}_{precision}")
            write_sources(folder, ff, precision)
            _BUILDS[key] = compile_harness(folder, ff, compiler or gcc, std, mexfile, tuple(extra))
        return _BUILDS[key]

    return _build


def run(exe: Path, *args, check=True) -> subprocess.CompletedProcess:
    done = subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True)
    if check:
        assert done.returncode == 0, done.stderr
    return done


def lines(exe, *args) -> list[str]:
    return run(exe, *args).stdout.split("\n")[:-1]


def write_input(folder: Path, name: str, x) -> Path:
    path = folder / name
    path.write_text("".join(f"{float(v)!r}\n" for v in x))
    return path


def info(exe, *args) -> dict:
    out = {}
    for line in run(exe, "info", *args).stdout.splitlines():
        key, _, value = line.partition(" ")
        out.setdefault(key, []).append(value)
    return {k: v[0] if len(v) == 1 else v for k, v in out.items()}


# -- rendering ---------------------------------------------------------------------------------
def test_render_gives_the_sfunction_and_its_build_script():
    ff = design("fir")
    files = sfunction.render(ff)
    assert sorted(files) == ["build_ff_avgA_bdm2_sfun.m", "ff_avgA_bdm2_sfun.c"]


def test_source_has_the_level2_structure():
    src = sfunction.render(design("fir"))["ff_avgA_bdm2_sfun.c"]
    assert re.search(r"^#define S_FUNCTION_NAME\s+ff_avgA_bdm2_sfun$", src, re.M)
    assert re.search(r"^#define S_FUNCTION_LEVEL 2$", src, re.M)
    includes = re.findall(r'^#include "([^"]+)"', src, re.M)
    assert includes[:2] == ["simstruc.h", "ff_avgA_bdm2.h"]
    for method in (
        "mdlInitializeSizes",
        "mdlInitializeSampleTimes",
        "mdlInitializeConditions",
        "mdlOutputs",
        "mdlUpdate",
        "mdlTerminate",
    ):
        assert re.search(rf"^static void {method}\(SimStruct \*S", src, re.M), method
    ending = '#ifdef MATLAB_MEX_FILE\n#include "simulink.c"\n#else\n#include "cg_sfun.h"\n#endif\n'
    assert src.endswith(ending)
    # The S-function defines the defines Simulink looks for before each optional method.
    assert src.index("#define MDL_UPDATE") < src.index("static void mdlUpdate")
    assert src.index("#define MDL_INITIALIZE_CONDITIONS") < src.index(
        "static void mdlInitializeConditions"
    )


def file_scope_text(src: str) -> str:
    """The source outside comments, preprocessor lines and function bodies."""
    src = re.sub(r"/\*.*?\*/", " ", src, flags=re.S)
    src = "\n".join(line for line in src.splitlines() if not line.lstrip().startswith("#"))
    depth, out = 0, []
    for ch in src:
        depth += ch == "{"
        if depth == 0:
            out.append(ch)
        depth -= ch == "}"
    return "".join(out)


def test_source_has_no_static_or_global_data():
    src = sfunction.render(design("iir"))["ff_zero_bdm2_sfun.c"]
    outside = file_scope_text(src)
    # Only function definitions at file scope: no object (or prototype) ends with ';'.
    assert ";" not in outside, outside
    assert re.findall(r"\bstatic\b", outside) and "mdlOutputs" in outside
    # 'static' only on function definitions, never on an object in a function body.
    code = re.sub(r"/\*.*?\*/", " ", src, flags=re.S)
    for line in code.splitlines():
        if re.search(r"\bstatic\b", line):
            assert re.match(r"static [\w\s\*]+\(", line), line
    assert "malloc" not in src and "calloc" not in src


def test_render_is_deterministic_and_marked_generated():
    ff = design("fir")
    first, second = sfunction.render(ff), sfunction.render(ff)
    assert first == second
    for text in first.values():
        assert "do not edit" in text
        assert not re.search(r"\d{4}-\d\d-\d\d|\d\d:\d\d:\d\d", text)


def test_build_script_compiles_the_sfunction_with_the_core():
    ff = design("fir")
    files = {**c_target.render(ff), **sfunction.render(ff)}
    script = files["build_ff_avgA_bdm2_sfun.m"]
    assert script.startswith("function build_ff_avgA_bdm2_sfun()")
    sources = re.findall(r"^sources = \{ (.*) \};$", script, re.M)
    assert sources == ["'ff_avgA_bdm2_sfun.c', 'ff_avgA_bdm2.c'"]
    assert all(name.strip("'") in files for name in sources[0].split(", "))
    assert "flags = '-std=c99 -ffp-contract=off';" in script.splitlines()


@pytest.mark.parametrize("name", ["2fast", "double", "_hidden", "a-b", ""])
def test_bad_design_names_are_refused(name):
    ff = design("fir").with_name(name)
    with pytest.raises(CodegenError):
        sfunction.render(ff)


def test_unknown_precision_is_refused():
    with pytest.raises(FFGenError):
        sfunction.render(design("fir"), precision="half")


def test_float_source_differs_only_in_its_record_of_the_precision():
    ff = design("fir")
    dbl = sfunction.render(ff)["ff_avgA_bdm2_sfun.c"].splitlines()
    flt = sfunction.render(ff, precision="float")["ff_avgA_bdm2_sfun.c"].splitlines()
    differing = [(a, b) for a, b in zip(dbl, flt) if a != b]
    assert len(dbl) == len(flt) and len(differing) == 1
    assert "in float" in differing[0][1]


# -- compiling -----------------------------------------------------------------------------
@pytest.mark.parametrize("std", ["c89", "c99"])
@pytest.mark.parametrize("mexfile", [False, True], ids=["cg_sfun", "simulink"])
@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_compiles_warning_free(tool, build, compiler, std, mexfile):
    exe = build("iir", compiler=tool(compiler), std=std, mexfile=mexfile)
    assert exe.exists()


# -- the block as Simulink sees it -------------------------------------------------------------
def test_block_sizes_ports_and_dwork(build):
    ff = design("fir")
    blk = info(build("fir"))
    assert blk["name"] == "ff_avgA_bdm2_sfun" and blk["level"] == "2"
    assert (blk["inputs"], blk["input_width"], blk["feedthrough"]) == ("1", "1", "1")
    assert (blk["outputs"], blk["output_width"], blk["counts_width"]) == ("2", "1", "4")
    assert (blk["cont_states"], blk["disc_states"], blk["work"]) == ("0", "0", "0 0 0 0 0")
    assert blk["sample_times"] == "1"
    assert float(blk["sample_time"]) == 1.0 / 2000.0 == ff.dt
    assert float(blk["offset_time"]) == 0.0
    state_bytes = int(blk["state_bytes"])
    dwork0 = int(blk["dwork_bytes"][0].split()[1])
    assert state_bytes <= dwork0 < state_bytes + 8


@pytest.mark.parametrize(
    "params, expected",
    [
        ((), 0.0005),
        (("-1",), -1.0),  # Simulink's inherited sample time (a triggered subsystem keeps it)
        (("[]",), 0.0005),
        (("0.0005",), 0.0005),
        (("0.0005", "[]"), 0.0005),
        (("-1", "0.5"), -1.0),
    ],
)
def test_sample_time_from_design_or_parameter(build, params, expected):
    args = [a for p in params for a in ("-p", p)]
    blk = info(build("fir"), *args)
    assert float(blk["sample_time"]) == expected
    assert blk["params"] == str(len(params))
    tunable = blk.get("param_tunable", [])
    tunable = [tunable] if isinstance(tunable, str) else tunable
    assert [t.split()[1] for t in tunable] == ["0"] * len(params)


@pytest.mark.parametrize(
    "params",
    [["0"], ["-2"], ["1,2"], ["inf"], ["nan"], ["-1", "1,2"], ["-1", "inf"], ["-1", "0", "0"]],
)
def test_bad_parameters_set_the_error_status(build, tmp_path, params):
    x = write_input(tmp_path, "x.txt", [0.0, 1.0])
    done = run(build("fir"), "run", x, *[a for p in params for a in ("-p", p)], check=False)
    assert done.returncode == 3
    assert "error status after mdlInitializeSizes: ff_avgA_bdm2_sfun:" in done.stderr


@pytest.mark.parametrize(
    "mexfile, where", [(True, "mdlInitializeSizes"), (False, "mdlInitializeSampleTimes")]
)
@pytest.mark.parametrize("ts", ["0.001", "0.00025", "0.00050001"])
def test_a_sample_time_other_than_the_designs_is_refused(build, tmp_path, mexfile, where, ts):
    """The coefficients hold at the design's rate only: another Ts sets one clear message,
    in the simulation build (mdlCheckParameters) and in generated code (sample times)."""
    x = write_input(tmp_path, "x.txt", [0.0, 1.0])
    done = run(build("fir", mexfile=mexfile), "run", x, "-p", ts, check=False)
    assert done.returncode == 3
    message = done.stderr.strip().splitlines()
    assert message == [
        f"harness: error status after {where}: ff_avgA_bdm2_sfun: Ts must be "
        "-1, [] or the design's sample time 0.0005 s (fs = 2000 Hz): the "
        "coefficients hold at that rate only"
    ]


def test_inherited_sample_time_is_checked_after_propagation(build, tmp_path):
    """Ts = -1 is Simulink's inherited sample time: the block takes the rate propagation gives
    it when that is the design's, runs with -1 (a triggered or function-call subsystem, where
    the trigger sets the rate), and refuses any other inherited rate (discrete, continuous or
    constant) in mdlStart with one message."""
    exe = build("fir")
    assert float(info(exe, "-p", "-1", "-inherit", "0.0005")["sample_time"]) == 0.0005
    x = desired(4, 300)
    xin = write_input(tmp_path, "x.txt", x)
    x0 = float(x[0])
    ff = design("fir")
    for extra in ((), ("-inherit", "0.0005")):  # triggered, then the design's rate inherited
        block = [float(v) for v in lines(exe, "run", xin, "-p", "-1", "-p", repr(x0), *extra)]
        assert rel_error(block, lfilter_from_rest_at(ff, x, x0)) <= 1e-12
    for ts in ("0.001", "0.00025", "0", "inf"):
        done = run(exe, "run", xin, "-p", "-1", "-inherit", ts, check=False)
        assert done.returncode == 3, ts
        assert done.stderr.strip().splitlines() == [
            "harness: error status after mdlStart: ff_avgA_bdm2_sfun: Ts = -1 inherits a "
            "sample time other than the design's 0.0005 s (fs = 2000 Hz): the coefficients "
            "hold at that rate only"
        ]


def test_block_declares_operating_point_thread_safety_and_no_constant_rate(build):
    """The DWork is the whole state (the default operating point saves it), there is no static
    data (thread safe), and an inherited constant sample time is disallowed."""
    blk = info(build("fir"))
    assert (blk["operating_point"], blk["thread_safety"]) == ("1", "1")
    assert int(blk["options"]) & 0x4  # SS_OPTION_DISALLOW_CONSTANT_SAMPLE_TIME (stand-in)


def test_difference_form_block_equals_its_core_and_lfilter(tool, tmp_path):
    """An S-function over the difference-form core gives the core's bits (same compiler and
    flags), and the filter."""
    gcc = tool("gcc")
    ff = design("iir")
    folder = tmp_path / "diff"
    folder.mkdir()
    files = {
        **c_target.render(ff, realization="difference"),
        **sfunction.render(ff, realization="difference"),
    }
    assert "core arithmetic in double, difference form" in files["ff_zero_bdm2_sfun.c"]
    for name, text in files.items():
        (folder / name).write_text(text)
    (folder / "simulink.c").write_text("/* test stand-in of simulink.c: empty */\n")
    (folder / "cg_sfun.h").write_text("/* test stand-in of cg_sfun.h: empty */\n")
    exe = compile_harness(folder, ff, gcc, "c99", True)
    x = desired(13)
    xin = write_input(tmp_path, "x.txt", x)
    block = lines(exe, "run", xin, "-p", "-1", "-p", "0")
    assert block == lines(exe, "core", xin, "0")
    assert rel_error(np.array(block, dtype=float), lfilter(ff.b, ff.a, x)) <= 1e-12


def test_every_function_has_doxygen():
    src = sfunction.render(design("fir"))["ff_avgA_bdm2_sfun.c"]
    functions = re.findall(r"^static \w[\w\s\*]*?\b(\w+)\(", src, re.M)
    assert len(functions) >= 12
    for fn in functions:
        head = src[: src.index(f" {fn}(") if f" *{fn}(" not in src else src.index(f"*{fn}(")]
        block = head.rsplit("*/", 1)
        assert block[0].rsplit("/**", 1)[1].strip().startswith("* @brief"), fn
        assert block[1].strip().startswith("static"), fn


# -- outputs ------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_outputs_from_rest_equal_the_core_and_lfilter(build, tmp_path, kind):
    ff, exe = design(kind), build(kind)
    x = desired(1)
    xin = write_input(tmp_path, "x.txt", x)
    block = lines(exe, "run", xin, "-p", "-1", "-p", "0")
    core = lines(exe, "core", xin, "0")
    assert len(block) == N_SAMPLES
    assert block == core  # bit-identical (same compiler, same flags)
    assert rel_error(np.array(block, dtype=float), lfilter(ff.b, ff.a, x)) <= 1e-12


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_without_rest_parameter_the_block_starts_at_rest_at_its_first_input(build, tmp_path, kind):
    ff, exe = design(kind), build(kind)
    x = desired(2, start=0.03)
    xin = write_input(tmp_path, "x.txt", x)
    block = lines(exe, "run", xin)
    assert block == lines(exe, "core", xin, repr(float(x[0])))
    y = np.array(block, dtype=float)
    assert rel_error(y, lfilter_from_rest_at(ff, x, x[0])) <= 1e-12
    # no start-up spike: the first command is the steady command DC * x0 (b0 * x0 from 0)
    assert abs(y[0] - sum(ff.b) / sum(ff.a) * x[0]) <= 1e-10 * abs(x[0])


def test_rest_parameter_sets_the_initial_history(build, tmp_path):
    ff, exe = design("iir"), build("iir")
    x = desired(3, start=0.01)
    xin = write_input(tmp_path, "x.txt", x)
    block = lines(exe, "run", xin, "-p", "-1", "-p", "0.004")
    assert block == lines(exe, "core", xin, "0.004")
    assert rel_error(np.array(block, dtype=float), lfilter_from_rest_at(ff, x, 0.004)) <= 1e-12


def test_outputs_are_repeatable_within_a_step(build, tmp_path):
    exe = build("iir")
    xin = write_input(tmp_path, "x.txt", desired(4))
    assert lines(exe, "run", xin, "-twice") == lines(exe, "run", xin)


def test_reinitialising_the_conditions_restarts_the_block(build, tmp_path):
    exe, x, k = build("iir"), desired(5), 7000
    whole = lines(exe, "run", write_input(tmp_path, "x.txt", x), "-reinit", k)
    tail = lines(exe, "run", write_input(tmp_path, "tail.txt", x[k:]))
    assert whole[k:] == tail
    assert whole[:k] == lines(exe, "run", write_input(tmp_path, "head.txt", x[:k]))


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_two_blocks_interleaved_equal_two_separate_runs(build, tmp_path, kind):
    exe = build(kind)
    xa, xb = desired(6, start=0.02), desired(7, start=-0.015)
    fa, fb = write_input(tmp_path, "a.txt", xa), write_input(tmp_path, "b.txt", xb)
    pair = [line.split() for line in lines(exe, "pair", fa, fb, "-q", "-1", "-q", "0")]
    alone_a = lines(exe, "run", fa)
    alone_b = lines(exe, "run", fb, "-p", "-1", "-p", "0")
    assert [p[0] for p in pair] == alone_a
    assert [p[1] for p in pair] == alone_b
    assert alone_a != lines(exe, "run", fa, "-p", "-1", "-p", "0")  # the runs differ


def test_float_core_gives_the_float_core_sequence(build, tmp_path):
    exe = build("fir", precision="float")
    x = desired(8)
    xin = write_input(tmp_path, "x.txt", x)
    block = lines(exe, "run", xin, "-p", "-1", "-p", "0")
    assert block == lines(exe, "core", xin, "0")
    # float arithmetic, so close to but not equal to the double reference
    y, ref = np.array(block, dtype=float), lfilter(design("fir").b, design("fir").a, x)
    assert 1e-12 < rel_error(y, ref) < 1e-2


def test_sanitizers_find_nothing(tool, build, tmp_path):
    exe = build(
        "iir",
        extra=(
            "-fsanitize=address,undefined",
            "-fno-sanitize-recover=all",
            "-fno-omit-frame-pointer",
        ),
    )
    xa, xb = desired(9, n=10000), desired(10, n=10000)
    fa, fb = write_input(tmp_path, "a.txt", xa), write_input(tmp_path, "b.txt", xb)
    pair = lines(exe, "pair", fa, fb, "-p", "-1", "-p", "[]", "-q", "0.0005", "-q", "0.01")
    assert len(pair) == 10000


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_bad_samples_are_held_and_reported_on_output_1(build, tmp_path, kind):
    """docs/safety.md in the block: NaN, +-inf and 1e300 give the held command; output 1
    carries bad_inputs, bad_commands, clips and the step's status; later commands are the
    filter on the input with each bad sample replaced by the previous good one."""
    ff = design(kind)
    t = np.arange(400) / ff.fs
    x = 0.01 * np.sin(2 * np.pi * 5 * t)
    bad = {100: "nan", 150: "inf", 151: "-inf", 200: "1e300"}
    path = tmp_path / "bad.txt"
    path.write_text("".join(f"{bad.get(k, repr(float(v)))}\n" for k, v in enumerate(x)))
    rows = [r.split() for r in lines(build(kind), "run", path, "-p", "-1", "-p", "0", "-counts")]
    u = np.array([float(r[0]) for r in rows])
    substituted = x.copy()
    for k in sorted(bad):
        substituted[k] = substituted[k - 1]
    ref = lfilter(ff.b, ff.a, substituted)
    for k in sorted(bad):
        ref[k] = ref[k - 1]  # held
    assert np.all(np.isfinite(u))
    assert rel_error(u, ref) <= 1e-12
    assert [k for k, r in enumerate(rows) if int(r[4]) & 1] == sorted(bad)
    assert rows[-1][1:4] == [str(len(bad)), "0", "0"]
