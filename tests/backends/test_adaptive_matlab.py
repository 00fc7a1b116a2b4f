"""The generated adaptive S-function in a stand-in of Simulink (tests/support/simstruc.h,
tests/support/multiport_harness.c) and the MEX gateway in GNU Octave reproduce
ffgen.analysis.adaptive_step.AdaptiveRunner on a closed loop (commands and coefficients to 1e-12)."""

import importlib.util
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ffgen.backends import adaptive as codegen


def _support(module):
    """A module of tests/support (the tests run with --import-mode=importlib)."""
    path = Path(__file__).parents[1] / "support" / f"{module}.py"
    spec = importlib.util.spec_from_file_location(f"ffgen_tests_{module}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


CASES_MODULE = _support("adaptive_cases")
FS, N, STRICT, SUPPORT, CASES = (
    CASES_MODULE.FS,
    CASES_MODULE.N,
    CASES_MODULE.STRICT,
    CASES_MODULE.SUPPORT,
    CASES_MODULE.CASES,
)
run, adf_of, reference, rel = (
    CASES_MODULE.run,
    CASES_MODULE.adf_of,
    CASES_MODULE.reference,
    CASES_MODULE.rel,
)


@pytest.fixture(scope="module")
def loop():
    """x, x', x'' and x_m of the closed loop (tests/support/adaptive_cases.py)."""
    return CASES_MODULE.loop_signals()


# -- the S-function in a stand-in of Simulink, the MEX gateway in GNU Octave ---------------------


def _rows(adf, xs, xm) -> str:
    n_in = adf.given + 1
    return "".join(
        " ".join(repr(float(v)) for v in [*xs[:n_in, i], xm[i]]) + "\n" for i in range(len(xm))
    )


def _sfun_rows(adf, xs, xm, freeze=None) -> str:
    """The S-function's ports per sample: the inputs, x_m and the freeze input (0 unless
    given)."""
    freeze = np.zeros(len(xm)) if freeze is None else freeze
    lines = _rows(adf, xs, xm).splitlines()
    return "".join(f"{line} {float(f)!r}\n" for line, f in zip(lines, freeze))


def _harness(gcc, adf, tmp_path):
    """The multiport stand-in of Simulink around the adaptive S-function of ``adf``."""
    for name, text in codegen.render(adf, ["sfunction"]).items():
        (tmp_path / name).write_text(text)
    (tmp_path / "simulink.c").write_text("/* stand-in: empty */\n")
    (tmp_path / "cg_sfun.h").write_text("/* stand-in: empty */\n")
    cmd = [gcc, "-std=c99", *STRICT, "-O2", "-DMATLAB_MEX_FILE", "-DFFSIM_MAX_PORTS=5"]
    cmd += [
        f'-DSFUN_SOURCE="{adf.name}_sfun.c"',
        f"-I{tmp_path}",
        f"-I{SUPPORT}",
        str(SUPPORT / "multiport_harness.c"),
        f"{adf.name}.c",
    ]
    run([*cmd, "-o", "harness"], cwd=tmp_path)
    return tmp_path / "harness"


def _drive(harness, rows, *args):
    done = subprocess.run(
        [str(harness), *args], cwd=harness.parent, input=rows, capture_output=True, text=True
    )
    return done


@pytest.mark.parametrize("case", ["rls", "rls_given2"])
def test_sfunction_has_a_port_per_input_and_equals_the_reference(tool, loop, case, tmp_path):
    """Ports x (and x', x''), x_m, freeze; only the feedforward's inputs have direct
    feedthrough (u_i does not depend on x_m,i: the harness gives mdlOutputs NaN for the
    others), and the commands are the reference's."""
    gcc = tool("gcc")
    adf = adf_of(case)
    xs, xm = loop
    done = _drive(_harness(gcc, adf, tmp_path), _sfun_rows(adf, xs, xm))
    assert done.returncode == 0, done.stderr
    head, *values = done.stdout.split("\n")[:-1]
    assert head == f"inputs {adf.given + 3} feedthrough" + " 1" * (adf.given + 1) + " 0 0"
    u_ref, _, _ = reference(adf, xs, xm)  # rest at the first x: 0 here
    assert rel([float.fromhex(v.split()[0]) for v in values], u_ref) <= 1e-12
    # output 1: no bad data, so no counts (docs/safety.md)
    assert {tuple(v.split()[1:3]) for v in values} == {("0", "0")}


def test_sfunction_freeze_input_stops_the_adaptation(tool, loop, tmp_path):
    """Freeze = 1 over samples 600..1399 holds theta there (the reference frozen and thawed
    at those samples), and the commands differ from those of the block that adapts."""
    gcc = tool("gcc")
    adf = adf_of("rls")
    xs, xm = loop
    n = 2000
    xs, xm = xs[:, :n], xm[:n]
    freeze = np.zeros(n)
    freeze[600:1400] = 1.0
    done = _drive(_harness(gcc, adf, tmp_path), _sfun_rows(adf, xs, xm, freeze))
    assert done.returncode == 0, done.stderr
    # each line: u, then output 1 (the bad-data counts and status)
    u = np.array([float.fromhex(v.split()[0]) for v in done.stdout.split("\n")[1:-1]])
    u_frozen, _, _ = reference(adf, xs, xm, actions={600: "freeze", 1400: "thaw"})
    u_adapting, _, _ = reference(adf, xs, xm)
    assert rel(u, u_frozen) <= 1e-12
    assert rel(u, u_adapting) > 1e-9


def test_sfunction_inherited_sample_time_is_checked(tool, loop, tmp_path):
    """Ts = -1 (the harness's parameter): the design's rate from propagation, or -1 (a
    triggered subsystem), runs; another inherited rate sets the error status in mdlStart."""
    gcc = tool("gcc")
    adf = adf_of("rls")
    xs, xm = loop
    harness = _harness(gcc, adf, tmp_path)
    rows = _sfun_rows(adf, xs[:, :50], xm[:50])
    for inherited in ((), (repr(adf.dt),)):
        assert _drive(harness, rows, "[]", *inherited).returncode == 0
    for inherited in ("0.001", "0"):
        done = _drive(harness, rows, "[]", inherited)
        assert done.returncode == 3
        assert "inherits a sample time other than the design's" in done.stderr


OCTAVE = """
build_{name}_mex();
d = load('in.txt');
args = num2cell(d, 1);
[u, theta] = {name}_mex(args{{:}});
dlmwrite('u.txt', u(:), 'precision', '%.17g');
bad = args;
bad{{end}}(100) = Inf;
bad{{1}}(200) = NaN;
[ub, thb, counts] = {name}_mex(bad{{:}});
dlmwrite('u_bad.txt', ub(:), 'precision', '%.17g');
dlmwrite('theta_bad.txt', thb, 'precision', '%.17g');
dlmwrite('counts.txt', [counts.bad_inputs, counts.bad_commands, counts.skipped_updates], ...
         'precision', '%.17g');
dlmwrite('theta.txt', theta, 'precision', '%.17g');
fid = fopen('errors.txt', 'w');
try
  {name}_mex(d(:, 1));
  fprintf(fid, 'no error\\n');
catch err
  fprintf(fid, '%s\\n', err.identifier);
end
fclose(fid);
"""


def test_mex_over_vectors_equals_the_reference(tool, loop, tmp_path):
    octave = shutil.which("octave-cli") or tool("octave")
    tool("mkoctfile")
    adf = adf_of("rls")
    xs, xm = loop
    for name, text in codegen.render(adf, ["mex"]).items():
        (tmp_path / name).write_text(text)
    (tmp_path / "in.txt").write_text(_rows(adf, xs[:, :2000], xm[:2000]))
    (tmp_path / "drive.m").write_text(OCTAVE.format(name=adf.name))
    run([octave, "--no-gui", "--quiet", "--eval", "drive"], cwd=tmp_path, timeout=600)
    u = np.loadtxt(tmp_path / "u.txt")
    theta = np.loadtxt(tmp_path / "theta.txt", delimiter=",")
    u_ref, th_ref, _ = reference(adf, xs[:, :2000], xm[:2000])
    assert rel(u, u_ref) <= 1e-12 and rel(theta, th_ref) <= 1e-12
    assert (tmp_path / "errors.txt").read_text().strip() == f"ffgen:{adf.name}_mex:nargin"
    # bad data (docs/safety.md): x = NaN held, x_m = +inf counted but not held (u does not
    # read x_m), theta finite, the same as the reference run on the same bad data, and the
    # counts as a third output
    xs_bad, xm_bad = xs[:, :2000].copy(), xm[:2000].copy()
    xm_bad[99], xs_bad[0, 199] = np.inf, np.nan
    u_bad = np.loadtxt(tmp_path / "u_bad.txt")
    theta_bad = np.loadtxt(tmp_path / "theta_bad.txt", delimiter=",")
    ub_ref, thb_ref, _ = reference(adf, xs_bad, xm_bad)
    assert np.all(np.isfinite(u_bad)) and np.all(np.isfinite(theta_bad))
    assert u_bad[199] == u_bad[198]
    assert rel(u_bad, ub_ref) <= 1e-12 and rel(theta_bad, thb_ref) <= 1e-12
    assert np.loadtxt(tmp_path / "counts.txt", delimiter=",").tolist() == [2.0, 0.0, 0.0]
