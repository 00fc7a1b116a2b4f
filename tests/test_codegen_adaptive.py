"""Generated adaptive feedforward (ffgen.backends.adaptive): the C compiles clean and links
nothing, and the C (through ctypes), the Python module, the S-function and the MEX gateway
reproduce ffgen.analysis.adaptive.AdaptiveRunner on a closed loop (commands and coefficients to
1e-12 relative); freeze, reset, saturation, both laws, three inputs; the same bits on PowerPC."""

import ctypes
import importlib.util
import math
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ffgen.analysis.adaptive import AdaptiveRunner, design_adaptive, newton_sqrt
from ffgen.analysis.simulate import simulate_tracking
from ffgen.backends import adaptive as codegen
from ffgen.cli import main
from ffgen.derive.plant import Plant
from ffgen.errors import CodegenError

FS = 2000.0
N = 6000
STRICT = ["-pedantic", "-Wall", "-Wextra", "-Werror", "-ffp-contract=off"]
SUPPORT = Path(__file__).parent / "support"

CASES = {
    "grad": {"law": "gradient"},
    "rls": {"law": "rls"},
    "rls_given2": {"law": "rls", "given": 2},
    "clip": {"law": "rls", "u_max": 0.009},
}


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def adf_of(case):
    return design_adaptive("avgA", FS, name=f"ad_{case}", **CASES[case])


@pytest.fixture(scope="module")
def loop():
    """x (with x', x'' analytic) and x_m from a closed loop: the avgA design adapting on the
    2.5A plant (ZOH), with sensor noise, so every law has something to learn."""
    t = np.arange(N) / FS
    w = 2 * math.pi * 3.0
    taper = np.minimum(t / 0.5, 1.0)
    x = 0.01 * np.sin(w * t) * taper
    run_ = simulate_tracking(
        design_adaptive("avgA", FS), Plant.builtin("2.5A"), x, FS, noise_std=1e-6, seed=1
    )
    # derivatives of the product with the ramp (the ramp's kink only changes x')
    xd1 = 0.01 * (w * np.cos(w * t) * taper + np.sin(w * t) * (t < 0.5) / 0.5)
    xd2 = 0.01 * (-(w**2) * np.sin(w * t) * taper + 2 * w * np.cos(w * t) * (t < 0.5) / 0.5)
    return np.vstack([x, xd1, xd2]), np.asarray(run_.sensor)


def reference(adf, xs, xm, x0=0.0, actions=()):
    """u and theta of AdaptiveRunner; ``actions`` maps a sample to "freeze"/"thaw"/"reset"."""
    r = AdaptiveRunner(adf)
    r.reset(x0)
    act = dict(actions)
    u, th = [], []
    for i in range(len(xm)):
        _act(r, act.get(i), x0)
        u.append(r.step(list(xs[: adf.given + 1, i]), float(xm[i])))
        th.append(r.theta)
    return np.array(u), np.array(th), r


def _act(obj, what, x0):
    if what == "freeze":
        obj.freeze(True)
    elif what == "thaw":
        obj.freeze(False)
    elif what == "reset":
        obj.reset(x0)


def rel(a, b):
    return float(np.max(np.abs(np.asarray(a) - b)) / np.max(np.abs(b)))


# -- the text ---------------------------------------------------------------------------------


def test_render_gives_every_target_and_refuses_float_and_unknown_targets():
    adf = adf_of("grad")
    files = codegen.render(adf)
    assert sorted(files) == sorted(
        [f"{adf.name}{s}" for s in (".c", ".h", ".py", "_sfun.c", "_mex.c")]
        + [f"build_{adf.name}_sfun.m", f"build_{adf.name}_mex.m"]
    )
    assert sorted(codegen.render(adf, ["python"])) == [f"{adf.name}.py"]
    with pytest.raises(CodegenError, match="double only"):
        codegen.render(adf, ["c"], precision="float")
    with pytest.raises(CodegenError, match="fmu"):
        codegen.render(adf, ["fmu"])
    assert codegen.render(adf) == codegen.render(adf)  # deterministic


def test_c_has_no_library_call_and_the_documented_api():
    adf = adf_of("rls_given2")
    files = codegen.render(adf, ["c"])
    h, c = files[f"{adf.name}.h"], files[f"{adf.name}.c"]
    assert "#include" not in c.replace(f'#include "{adf.name}.h"', "")
    code = re.sub(r"/\*.*?\*/", "", c, flags=re.S)
    assert not re.search(r"(?<![\w])(sqrt|fabs|memcpy|memmove|memset|malloc)\s*\(", code)
    for sig in (
        f"void {adf.name}_init({adf.name}_state *state);",
        f"void {adf.name}_reset({adf.name}_state *state, double x0);",
        f"void {adf.name}_freeze({adf.name}_state *state, int on);",
        f"void {adf.name}_theta(const {adf.name}_state *state, double *theta);",
    ):
        assert sig in h
    assert "double x, double x_d1, double x_d2, double xm);" in h
    assert max(len(line) for text in files.values() for line in text.splitlines()) <= 100


def test_newton_sqrt_is_within_an_ulp_of_sqrt():
    rng = np.random.default_rng(0)
    for y in 10.0 ** rng.uniform(-300, 300, 20000):
        assert abs(newton_sqrt(float(y)) - math.sqrt(y)) <= math.ulp(math.sqrt(y))
    assert newton_sqrt(0.0) == 0.0 and newton_sqrt(math.inf) == math.inf
    assert math.isnan(newton_sqrt(math.nan))


# -- the Python module -------------------------------------------------------------------------


def load_python(adf, folder: Path):
    path = folder / f"{adf.name}.py"
    path.write_text(codegen.render(adf, ["python"])[path.name])
    spec = importlib.util.spec_from_file_location(adf.name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module, path


@pytest.mark.parametrize("case", list(CASES))
def test_python_module_equals_the_reference(case, loop, tmp_path):
    adf = adf_of(case)
    xs, xm = loop
    module, _ = load_python(adf, tmp_path)
    u_ref, th_ref, r = reference(adf, xs, xm)
    ctrl = module.Controller()
    u, th = [], []
    for i in range(len(xm)):
        u.append(ctrl.step(*xs[: adf.given + 1, i], xm[i]))
        th.append(ctrl.theta())
    assert rel(u, u_ref) <= 1e-12 and rel(th, th_ref) <= 1e-12
    assert (ctrl.updates, ctrl.clipped) == (r.updates, r.clipped)
    assert r.updates > 1000  # the loop adapts
    ctrl.reset(0.0)
    assert np.array_equal(ctrl.process(*xs[: adf.given + 1], xm), u_ref)


def test_python_module_doctest_runs(tmp_path):
    _, path = load_python(adf_of("rls"), tmp_path)
    run([shutil.which("python") or "python", "-m", "doctest", path])


# -- the C through ctypes ---------------------------------------------------------------------

HELPER = """#include "{name}.h"
size_t {name}_size(void) {{ return sizeof({name}_state); }}
"""


_LIBS = {}


@pytest.fixture
def clib(tool, tmp_path_factory):
    """case -> (ctypes library, state buffer factory), built with gcc -O2 -std=c89."""
    gcc = tool("gcc")
    root = tmp_path_factory.getbasetemp() / "adaptive_c"
    root.mkdir(exist_ok=True)
    libs = _LIBS

    def _lib(case):
        if case not in libs:
            adf = adf_of(case)
            for name, text in codegen.render(adf, ["c"]).items():
                (root / name).write_text(text)
            (root / f"{adf.name}_size.c").write_text(HELPER.format(name=adf.name))
            so = root / f"lib{adf.name}.so"
            run(
                [
                    gcc,
                    "-std=c89",
                    *STRICT,
                    "-O2",
                    "-shared",
                    "-fPIC",
                    f"-I{root}",
                    root / f"{adf.name}.c",
                    root / f"{adf.name}_size.c",
                    "-o",
                    so,
                ]
            )
            lib = ctypes.CDLL(str(so))
            n_args = adf.given + 2
            getattr(lib, f"{adf.name}_step").restype = ctypes.c_double
            getattr(lib, f"{adf.name}_step").argtypes = [ctypes.c_void_p] + [
                ctypes.c_double
            ] * n_args
            getattr(lib, f"{adf.name}_reset").argtypes = [ctypes.c_void_p, ctypes.c_double]
            getattr(lib, f"{adf.name}_size").restype = ctypes.c_size_t
            libs[case] = (adf, lib)
        return libs[case]

    return _lib


class CController:
    """The generated C of one instance, through ctypes."""

    def __init__(self, adf, lib):
        self.adf, self.lib, self.n = adf, lib, adf.name
        self.state = ctypes.create_string_buffer(getattr(lib, f"{self.n}_size")())
        getattr(lib, f"{self.n}_init")(self.state)

    def step(self, *args):
        return getattr(self.lib, f"{self.n}_step")(self.state, *args)

    def theta(self):
        out = (ctypes.c_double * len(self.adf.orders))()
        getattr(self.lib, f"{self.n}_theta")(self.state, out)
        return list(out)

    def freeze(self, on=True):
        getattr(self.lib, f"{self.n}_freeze")(self.state, int(on))

    def reset(self, x0):
        getattr(self.lib, f"{self.n}_reset")(self.state, x0)


def c_run(adf, lib, xs, xm, x0=0.0, actions=()):
    c = CController(adf, lib)
    c.reset(x0)
    act = dict(actions)
    u, th = [], []
    for i in range(len(xm)):
        _act(c, act.get(i), x0)
        u.append(c.step(*xs[: adf.given + 1, i], xm[i]))
        th.append(c.theta())
    return np.array(u), np.array(th)


@pytest.mark.parametrize("case", list(CASES))
def test_c_equals_the_reference_on_a_closed_loop(case, clib, loop):
    adf, lib = clib(case)
    xs, xm = loop
    u_ref, th_ref, r = reference(adf, xs, xm)
    u, th = c_run(adf, lib, xs, xm)
    assert rel(u, u_ref) <= 1e-12 and rel(th, th_ref) <= 1e-12
    print(
        case,
        "updates",
        r.updates,
        "clipped",
        r.clipped,
        "bit-identical",
        np.array_equal(u, u_ref) and np.array_equal(th, th_ref),
    )


def test_freeze_keeps_theta_and_reset_returns_to_the_design(clib, loop):
    adf, lib = clib("rls")
    xs, xm = loop
    actions = {3000: "freeze", 4000: "thaw", 5000: "reset"}
    u_ref, th_ref, _ = reference(adf, xs, xm, actions=actions)
    u, th = c_run(adf, lib, xs, xm, actions=actions)
    assert rel(u, u_ref) <= 1e-12 and rel(th, th_ref) <= 1e-12
    assert np.all(th[3000:4000] == th[2999])  # frozen: no change
    assert not np.all(th[4000:5000] == th[2999])  # thawed: adapts again
    # reset: theta0 again (the first sample after it is in the warm-up: no update)
    assert np.array_equal(th[5000], np.abs(adf.theta0))


def test_reset_theta_equals_theta0_before_any_update(clib, loop):
    adf, lib = clib("rls")
    xs, xm = loop
    c = CController(adf, lib)
    for i in range(3000):
        c.step(xs[0, i], xm[i])
    assert c.theta() != list(adf.theta0)
    c.reset(0.0)
    assert c.theta() == [abs(t) for t in adf.theta0]


def test_saturation_clips_the_command_and_stops_the_adaptation(clib, loop):
    adf, lib = clib("clip")
    xs, xm = loop
    u, th = c_run(adf, lib, xs, xm)
    assert np.max(np.abs(u)) == adf.u_max
    clipped = np.abs(u) == adf.u_max
    assert 100 < clipped.sum() < len(u) - 100
    # theta changes only at samples whose command was not clipped
    changed = np.any(np.diff(th, axis=0) != 0, axis=1)
    assert not np.any(changed & clipped[1:])
    assert np.any(changed)


def test_object_is_self_contained(tool, tmp_path):
    gcc, nm = tool("gcc"), tool("nm")
    for case in CASES:
        adf = adf_of(case)
        for name, text in codegen.render(adf, ["c"]).items():
            (tmp_path / name).write_text(text)
        for opt in ("-O0", "-O2", "-O3", "-Os"):
            obj = tmp_path / f"{adf.name}{opt}.o"
            run([gcc, "-std=c89", *STRICT, opt, "-c", tmp_path / f"{adf.name}.c", "-o", obj])
            assert run([nm, "-u", obj]).strip() == ""
            table = [line.split() for line in run([nm, obj]).splitlines()]
            assert not {row[-2] for row in table} & set("dDbBCgGsS")
            exported = {row[-1] for row in table if row[-2].isupper()}
            assert exported == {
                f"{adf.name}_{f}" for f in ("init", "reset", "freeze", "step", "process", "theta")
            }
        run(
            [
                gcc,
                "-std=c99",
                *STRICT,
                "-O2",
                "-c",
                tmp_path / f"{adf.name}.c",
                "-o",
                tmp_path / "c99.o",
            ]
        )


# -- PowerPC 750 under qemu ----------------------------------------------------------------------

DRIVER = """#include <stdio.h>
#include <stdlib.h>
#include "{name}.h"
/* Reads lines of {n_in} inputs then xm; prints u and theta per sample (%a). */
int main(int argc, char **argv)
{{
    {name}_state s;
    double in[4], th[{NAME}_N_TERMS];
    int k;
    FILE *f = fopen(argv[1], "r");
    if (argc < 2 || f == NULL) return 2;
    {name}_init(&s);
    for (;;) {{
        for (k = 0; k < {n_in} + 1; k++) if (fscanf(f, "%lf", &in[k]) != 1) return 0;
        printf("%a", {name}_step(&s, {call}));
        {name}_theta(&s, th);
        for (k = 0; k < {NAME}_N_TERMS; k++) printf(" %a", th[k]);
        printf("\\n");
    }}
}}
"""


@pytest.mark.parametrize("case", ["grad", "rls_given2"])
def test_powerpc_750_bit_identical(tool, loop, case, tmp_path):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    adf = adf_of(case)
    xs, xm = loop
    for name, text in codegen.render(adf, ["c"]).items():
        (tmp_path / name).write_text(text)
    n_in = adf.given + 1
    call = ", ".join(f"in[{k}]" for k in range(n_in + 1))
    (tmp_path / "drv.c").write_text(
        DRIVER.format(name=adf.name, NAME=adf.name.upper(), n_in=n_in, call=call)
    )
    data = tmp_path / "in.txt"
    data.write_text(
        "".join(" ".join(repr(float(v)) for v in [*xs[:n_in, i], xm[i]]) + "\n" for i in range(N))
    )
    srcs = [tmp_path / "drv.c", tmp_path / f"{adf.name}.c"]
    run(
        [
            gcc,
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            f"-I{tmp_path}",
            *srcs,
            "-o",
            tmp_path / "x86",
        ]
    )
    run(
        [
            ppc_gcc,
            "-mcpu=750",
            "-static",
            "-std=c99",
            "-O2",
            "-ffp-contract=off",
            f"-I{tmp_path}",
            *srcs,
            "-o",
            tmp_path / "ppc",
        ]
    )
    on_x86 = run([tmp_path / "x86", data])
    on_ppc = run([qemu, "-cpu", "750gx", tmp_path / "ppc", data])
    assert len(on_x86.splitlines()) == N
    assert on_ppc == on_x86
    u_ref, th_ref, _ = reference(adf, xs, xm)
    got = np.array([[float.fromhex(v) for v in line.split()] for line in on_x86.splitlines()])
    assert rel(got[:, 0], u_ref) <= 1e-12 and rel(got[:, 1:], th_ref) <= 1e-12


# -- the S-function in a stand-in of Simulink, the MEX gateway in GNU Octave ---------------------

SFUN_HARNESS = """#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include SFUN_SOURCE

/* Plays Simulink for one block: one line of port values per sample, prints u (%a). */
int main(void)
{
    SimStruct S;
    double in[FFSIM_MAX_PORTS], u = 0.0;
    int_T i, k;
    memset(&S, 0, sizeof S);
    for (i = 0; i < FFSIM_MAX_PORTS; i++) {
        S.input_ptrs[i][0] = &in[i];
    }
    S.output[0] = &u;
    mdlInitializeSizes(&S);
    if (ssGetErrorStatus(&S) != NULL) {
        return 3;
    }
    printf("inputs %d\\n", (int) S.n_inputs);
    for (i = 0; i < S.n_dwork; i++) {
        S.dwork[i] = calloc((size_t) S.dwork_width[i], sizeof(real_T));
    }
    mdlInitializeSampleTimes(&S);
    mdlInitializeConditions(&S);
    for (;;) {
        for (k = 0; k < S.n_inputs; k++) {
            if (scanf("%lf", &in[k]) != 1) {
                mdlTerminate(&S);
                return 0;
            }
        }
        mdlOutputs(&S, 0);
        mdlOutputs(&S, 0);
        printf("%a\\n", u);
        mdlUpdate(&S, 0);
    }
}
"""


def _rows(adf, xs, xm) -> str:
    n_in = adf.given + 1
    return "".join(
        " ".join(repr(float(v)) for v in [*xs[:n_in, i], xm[i]]) + "\n" for i in range(len(xm))
    )


@pytest.mark.parametrize("case", ["rls", "rls_given2"])
def test_sfunction_has_a_port_per_input_and_equals_the_reference(tool, loop, case, tmp_path):
    gcc = tool("gcc")
    adf = adf_of(case)
    xs, xm = loop
    for name, text in codegen.render(adf, ["sfunction"]).items():
        (tmp_path / name).write_text(text)
    (tmp_path / "simulink.c").write_text("/* stand-in: empty */\n")
    (tmp_path / "cg_sfun.h").write_text("/* stand-in: empty */\n")
    stand_in = (SUPPORT / "simstruc.h").read_text()
    (tmp_path / "simstruc.h").write_text(
        stand_in.replace("#define FFSIM_MAX_PORTS  1", "#define FFSIM_MAX_PORTS  4")
    )
    (tmp_path / "harness.c").write_text(SFUN_HARNESS)
    cmd = [gcc, "-std=c99", *STRICT, "-O2", "-DMATLAB_MEX_FILE"]
    cmd += [f'-DSFUN_SOURCE="{adf.name}_sfun.c"', f"-I{tmp_path}", "harness.c", f"{adf.name}.c"]
    run([*cmd, "-o", "harness"], cwd=tmp_path)
    done = subprocess.run(
        ["./harness"], cwd=tmp_path, input=_rows(adf, xs, xm), capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    head, *values = done.stdout.split("\n")[:-1]
    assert head == f"inputs {adf.given + 2}"
    u_ref, _, _ = reference(adf, xs, xm)  # rest at the first x: 0 here
    assert rel([float.fromhex(v) for v in values], u_ref) <= 1e-12


OCTAVE = """
build_{name}_mex();
d = load('in.txt');
args = num2cell(d, 1);
[u, theta] = {name}_mex(args{{:}});
dlmwrite('u.txt', u(:), 'precision', '%.17g');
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


def test_cli_generates_every_file_or_none(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["generate", "avgA", "--adaptive", "--law", "rls", "--target", "c,python,mex"]
    assert main([*args, "--out", str(out)]) == 0
    expected = codegen.render(design_adaptive("avgA", FS, law="rls"), ["c", "python", "mex"])
    assert {p.name: p.read_text() for p in out.iterdir()} == expected
    assert main([*args, "--precision", "float", "--out", str(tmp_path / "f")]) == 2
    assert not (tmp_path / "f").exists()
    assert "double only" in capsys.readouterr().err
