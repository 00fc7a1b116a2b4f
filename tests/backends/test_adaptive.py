"""Generated adaptive feedforward (ffgen.backends.adaptive): the C compiles clean and links
nothing, and the C (through ctypes), the Python module, the S-function and the MEX gateway
reproduce ffgen.analysis.adaptive_step.AdaptiveRunner on a closed loop (commands and coefficients to
1e-12 relative); freeze, reset, saturation, both laws, three inputs; the same bits on PowerPC."""

import ctypes
import importlib.util
import math
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from ffgen.analysis.adaptive_step import newton_sqrt
from ffgen.backends import adaptive as codegen
from ffgen.cli import main
from ffgen.designers.adaptive import design_adaptive
from ffgen.errors import CodegenError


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


# -- the text ---------------------------------------------------------------------------------


def test_render_gives_every_target_and_refuses_float_and_unknown_targets():
    adf = adf_of("grad")
    files = codegen.render(adf)
    assert sorted(files) == sorted(
        [f"{adf.name}{s}" for s in (".c", ".h", ".mk", ".py", "_sfun.c", "_mex.c")]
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
        CASES_MODULE.act(c, act.get(i), x0)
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


def test_cli_generates_every_file_or_none(tmp_path, capsys):
    out = tmp_path / "out"
    args = ["generate", "avgA", "--adaptive", "--law", "rls", "--target", "c,python,mex"]
    assert main([*args, "--out", str(out)]) == 0
    expected = codegen.render(design_adaptive("avgA", FS, law="rls"), ["c", "python", "mex"])
    assert {p.name: p.read_text() for p in out.iterdir()} == expected
    assert main([*args, "--precision", "float", "--out", str(tmp_path / "f")]) == 2
    assert not (tmp_path / "f").exists()
    assert "double only" in capsys.readouterr().err
