"""MATLAB/GNU Octave MEX gateway target (ffgen.backends.mex).

The gateway is built in GNU Octave with the generated build script (Octave's ``mex`` runs
``mkoctfile --mex``) and run in octave-cli over vectors read from files; expected values come
from scipy.signal.lfilter.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from scipy.signal import lfilter

import ffgen
from ffgen.backends import c as c_target
from ffgen.backends import mex
from ffgen.errors import CodegenError, FFGenError

N_SAMPLES = 20000
X0 = 0.0125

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


def desired(seed: int, n: int = N_SAMPLES) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 2000.0
    return 0.01 + 0.01 * np.sin(2 * np.pi * 0.7 * t) + 1e-4 * rng.standard_normal(n)


def rel_error(y, ref) -> float:
    return float(np.max(np.abs(np.asarray(y) - ref)) / np.max(np.abs(ref)))


# -- rendering ---------------------------------------------------------------------------------
def test_render_gives_the_gateway_and_its_build_script():
    assert sorted(mex.render(design("fir"))) == ["build_ff_avgA_bdm2_mex.m", "ff_avgA_bdm2_mex.c"]


def test_gateway_wraps_the_core_api():
    src = mex.render(design("iir"))["ff_zero_bdm2_mex.c"]
    includes = re.findall(r'^#include "([^"]+)"', src, re.M)
    assert includes == ["mex.h", "ff_zero_bdm2.h"]
    assert re.search(
        r"^void mexFunction\(int nlhs, mxArray \*plhs\[\], int nrhs, "
        r"const mxArray \*prhs\[\]\)$",
        src,
        re.M,
    )
    for call in (
        "ff_zero_bdm2_init(&state)",
        "ff_zero_bdm2_reset(&state,",
        "ff_zero_bdm2_process(&state,",
    ):
        assert call in src
    assert "malloc" not in src


def test_build_script_compiles_the_gateway_with_the_core():
    ff = design("fir")
    files = {**c_target.render(ff), **mex.render(ff)}
    script = files["build_ff_avgA_bdm2_mex.m"]
    assert script.startswith("function build_ff_avgA_bdm2_mex()")
    sources = re.findall(r"^sources = \{ (.*) \};$", script, re.M)
    assert sources == ["'ff_avgA_bdm2_mex.c', 'ff_avgA_bdm2.c'"]
    assert all(name.strip("'") in files for name in sources[0].split(", "))
    assert "flags = '-std=c99 -ffp-contract=off';" in script.splitlines()


def test_render_is_deterministic_and_marked_generated():
    ff = design("fir")
    first = mex.render(ff)
    assert first == mex.render(ff)
    for text in first.values():
        assert "do not edit" in text
        assert not re.search(r"\d{4}-\d\d-\d\d|\d\d:\d\d:\d\d", text)


@pytest.mark.parametrize("name", ["9lives", "int", "_x", "a b"])
def test_bad_design_names_are_refused(name):
    with pytest.raises(CodegenError):
        mex.render(design("fir").with_name(name))


def test_unknown_precision_is_refused():
    with pytest.raises(FFGenError):
        mex.render(design("fir"), precision="long double")


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_gateway_compiles_warning_free(tool, tmp_path, compiler):
    cc = tool(compiler)
    mkoctfile = tool("mkoctfile")
    includes = subprocess.run(
        [mkoctfile, "-p", "INCFLAGS"], capture_output=True, text=True, check=True
    ).stdout.split()
    ff = design("iir")
    for name, text in {**c_target.render(ff), **mex.render(ff)}.items():
        (tmp_path / name).write_text(text)
    # Octave's mex.h is not C89 (// comments, bool), so C99 is the strictest check here.
    done = subprocess.run(
        [
            cc,
            "-std=c99",
            "-Wall",
            "-Wextra",
            "-Wpedantic",
            "-Werror",
            *includes,
            "-c",
            str(tmp_path / "ff_zero_bdm2_mex.c"),
            "-o",
            str(tmp_path / "gateway.o"),
        ],
        capture_output=True,
        text=True,
    )
    assert done.returncode == 0, done.stderr


# -- in GNU Octave -------------------------------------------------------------------------------
OCTAVE_SCRIPT = """
build_{name}_mex();
x = load('x.txt');
write = @(file, v) dlmwrite(file, v(:), 'precision', '%.17g');
write('u_rest.txt', {name}_mex(x));
write('u_x0.txt', {name}_mex(x, {x0!r}));
row = {name}_mex(x.');
write('u_row.txt', row);
fid = fopen('shapes.txt', 'w');
fprintf(fid, '%d %d\\n', size(row), size({name}_mex([])), size({name}_mex(zeros(0, 1))));
fclose(fid);
bad = {{ {{}}, {{ones(2, 2)}}, {{complex(x, x)}}, {{single(x)}}, {{x, [1 2]}}, ...
        {{x, 'a'}}, {{x, 0, 1}} }};
fid = fopen('errors.txt', 'w');
for k = 1:numel(bad)
  try
    {name}_mex(bad{{k}}{{:}});
    fprintf(fid, 'no error\\n');
  catch err
    fprintf(fid, '%s\\n', err.identifier);
  end
end
try
  [u1, u2, u3] = {name}_mex(x);
  fprintf(fid, 'no error\\n');
catch err
  fprintf(fid, '%s\\n', err.identifier);
end
fclose(fid);
xb = x;
xb(3) = NaN;
xb(5) = Inf;
[ub, counts] = {name}_mex(xb);
write('u_bad.txt', ub);
write('counts.txt', [counts.bad_inputs, counts.bad_commands, counts.clips, counts.status]);
"""

_OCTAVE_RUNS = {}


@pytest.fixture
def octave_run(tool, tmp_path_factory):
    """octave_run(kind) -> (design, x, folder with the results of OCTAVE_SCRIPT)."""
    octave = tool("octave")
    octave = shutil.which("octave-cli") or octave  # the same interpreter without GUI code
    tool("mkoctfile")

    def _run(kind):
        if kind not in _OCTAVE_RUNS:
            ff = design(kind)
            folder = tmp_path_factory.mktemp(f"mex_{kind}")
            for name, text in {**c_target.render(ff), **mex.render(ff)}.items():
                (folder / name).write_text(text)
            x = desired(11 if kind == "fir" else 12)
            (folder / "x.txt").write_text("".join(f"{float(v)!r}\n" for v in x))
            script = OCTAVE_SCRIPT.format(name=ff.name, x0=X0)
            done = subprocess.run(
                [octave, "--norc", "--no-history", "--quiet", "--eval", script],
                cwd=folder,
                capture_output=True,
                text=True,
                timeout=300,
            )
            assert done.returncode == 0, done.stdout + done.stderr
            _OCTAVE_RUNS[kind] = (ff, x, folder)
        return _OCTAVE_RUNS[kind]

    return _run


def _load(path: Path) -> np.ndarray:
    return np.loadtxt(path, ndmin=1)


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_octave_mex_from_rest_equals_lfilter(octave_run, kind):
    ff, x, folder = octave_run(kind)
    u = _load(folder / "u_rest.txt")
    assert u.shape == (N_SAMPLES,)
    assert rel_error(u, lfilter(ff.b, ff.a, x)) <= 1e-12


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_octave_mex_from_rest_at_x0_equals_lfilter_after_holding_x0(octave_run, kind):
    ff, x, folder = octave_run(kind)
    held = 4000  # samples at x0 before x starts: the IIR part has settled to rest by then
    ref = lfilter(ff.b, ff.a, np.concatenate([np.full(held, X0), x]))[held:]
    u = _load(folder / "u_x0.txt")
    assert rel_error(u, ref) <= 1e-12
    assert rel_error(u, lfilter(ff.b, ff.a, x)) > 1e-6  # the rest position matters


def test_octave_mex_keeps_the_shape_of_its_input(octave_run):
    ff, x, folder = octave_run("fir")
    assert (folder / "shapes.txt").read_text().split() == ["1", str(N_SAMPLES), "0", "0", "0", "1"]
    assert np.array_equal(_load(folder / "u_row.txt"), _load(folder / "u_rest.txt"))


def test_octave_mex_rejects_bad_arguments(octave_run):
    ff, x, folder = octave_run("iir")
    prefix = f"ffgen:{ff.name}_mex:"
    assert (folder / "errors.txt").read_text().split() == [
        prefix + what for what in ("nargin", "x", "x", "x", "x0", "x0", "nargin", "nargout")
    ]


# -- the build script's flags, the float gateway, the difference form ----------------------------
def test_octave_build_passes_the_flags_that_keep_the_bits(tool, tmp_path):
    """Octave's mex runs mkoctfile with $CC: a logging wrapper shows -std=c99
    -ffp-contract=off on both compilations; the script leaves CFLAGS as it found it."""
    octave = shutil.which("octave-cli") or tool("octave")
    tool("mkoctfile")
    gcc = tool("gcc")
    ff = design("fir")
    for name, text in {**c_target.render(ff), **mex.render(ff)}.items():
        (tmp_path / name).write_text(text)
    wrapper = tmp_path / "logcc"
    wrapper.write_text(f'#!/bin/sh\necho "$@" >> "{tmp_path}/cc.log"\nexec {gcc} "$@"\n')
    wrapper.chmod(0o755)
    script = (
        "build_ff_avgA_bdm2_mex(); fid = fopen('env.txt', 'w'); "
        "fprintf(fid, '[%s]', getenv('CFLAGS')); fclose(fid);"
    )
    env = {k: v for k, v in os.environ.items() if k != "CFLAGS"}
    done = subprocess.run(
        [octave, "--norc", "--no-history", "--quiet", "--eval", script],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
        env={**env, "CC": str(wrapper)},
    )
    assert done.returncode == 0, done.stdout + done.stderr
    compiles = (tmp_path / "cc.log").read_text().splitlines()
    assert len(compiles) == 2
    assert all(" -std=c99 -ffp-contract=off " in f" {line} " for line in compiles)
    assert sorted(line.split()[-3] for line in compiles) == ["ff_avgA_bdm2.c", "ff_avgA_bdm2_mex.c"]
    assert (tmp_path / "env.txt").read_text() == "[]"


def test_octave_float_gateway_equals_the_float_core(tool, tmp_path):
    """A float core: the gateway converts block by block (256 samples) and equals the
    standalone float core driven sample by sample (the test driver, %.17g)."""
    octave = shutil.which("octave-cli") or tool("octave")
    tool("mkoctfile")
    gcc = tool("gcc")
    ff = design("iir")
    files = {
        **c_target.render(ff, precision="float", realization="difference"),
        **mex.render(ff, precision="float", realization="difference"),
    }
    assert "core arithmetic in float, difference form" in files["ff_zero_bdm2_mex.c"]
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    x = desired(14, n=1000)
    (tmp_path / "x.txt").write_text("".join(f"{float(v)!r}\n" for v in x))
    script = (
        "build_ff_zero_bdm2_mex(); x = load('x.txt'); "
        "dlmwrite('u.txt', ff_zero_bdm2_mex(x), 'precision', '%.17g');"
    )
    done = subprocess.run(
        [octave, "--norc", "--no-history", "--quiet", "--eval", script],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stdout + done.stderr
    driver = Path(__file__).parents[1] / "drivers" / "driver.c"
    exe = tmp_path / "drv"
    subprocess.run(
        [
            gcc,
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            "-DCTRL=ff_zero_bdm2",
            '-DCTRL_HEADER="ff_zero_bdm2.h"',
            f"-I{tmp_path}",
            str(driver),
            str(tmp_path / "ff_zero_bdm2.c"),
            "-o",
            str(exe),
        ],
        check=True,
    )
    core = subprocess.run(
        [str(exe), str(tmp_path / "x.txt"), "g"], capture_output=True, text=True, check=True
    ).stdout.split()
    assert np.array_equal(_load(tmp_path / "u.txt"), np.array(core, dtype=float))


@pytest.mark.parametrize("kind", ["fir", "iir"])
def test_octave_mex_holds_bad_samples_and_returns_the_counts(octave_run, kind):
    """docs/safety.md: NaN and Inf are replaced by the previous sample, the command held."""
    ff, x, folder = octave_run(kind)
    u = _load(folder / "u_bad.txt")
    assert np.all(np.isfinite(u))
    substituted = np.array(x, dtype=float)
    substituted[2], substituted[4] = substituted[1], substituted[3]
    ref = lfilter(ff.b, ff.a, substituted)
    ref[2], ref[4] = ref[1], ref[3]  # the held commands
    assert rel_error(u, ref) <= 1e-12
    assert _load(folder / "counts.txt").tolist() == [2.0, 0.0, 0.0, 0.0]
