"""Standalone C core: compiles clean (gcc/clang, C89/C99, cppcheck), links nothing, equals the
reference (scipy.signal.lfilter, exact rational arithmetic), runs bit-identically on the
DS1103's PowerPC 750 under qemu, and is memcheck/ASan/UBSan clean."""

import re
import subprocess
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
import sympy as sp
from scipy.signal import lfilter

import ffgen
from ffgen import DiscreteFeedforward
from ffgen.backends import c as cgen
from ffgen.errors import CodegenError

DRIVER = Path(__file__).parent / "drivers" / "driver.c"
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
PAPER = [(p, m) for p in ("0.0A", "2.5A", "avgA") for m in ("cdm", "bdm")]


def paper_design(plant, method):
    return ffgen.design(plant, fs=2000, method=method, accuracy=2)


def iir_design():
    return ffgen.design("avgA", fs=2000, method="lowpass", lowpass_order=3,
                        lowpass_cutoff_hz=100.0, name="ff_avgA_lp3")


def all_designs():
    """Paper designs, an IIR, a pure gain and a hand-built 12-tap FIR (no closed forms)."""
    out = [paper_design(p, m) for p, m in PAPER] + [iir_design()]
    out.append(DiscreteFeedforward(b=(2.5,), a=(1.0,), fs=1000.0, method="fit-fir",
                                   name="gain_only"))
    taps = tuple(float(v) for v in np.random.default_rng(3).normal(size=12))
    out.append(DiscreteFeedforward(b=taps, a=(1.0,), fs=4096.0, method="fit-fir",
                                   name="fir12"))
    return out


def write(folder: Path, ff, precision="double"):
    folder.mkdir(parents=True, exist_ok=True)
    for name, text in cgen.render(ff, precision=precision).items():
        (folder / name).write_text(text)
    return folder / f"{ff.name}.c"


def run(cmd, **kw):
    res = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    assert res.returncode == 0, f"{' '.join(map(str, cmd))}\n{res.stdout}\n{res.stderr}"
    return res.stdout


def blwn(n=100_000, fs=2000.0, band=15.0, rms=0.01, seed=0):
    """Band-limited white noise displacement (as in the paper's tracking tests), from rest."""
    rng = np.random.default_rng(seed)
    w = np.fft.rfft(rng.standard_normal(n))
    w[np.fft.rfftfreq(n, 1 / fs) > band] = 0
    x = np.fft.irfft(w, n)
    return x * (rms / np.std(x)) * np.minimum(np.arange(n) / fs, 1.0)


def write_input(path: Path, x) -> Path:
    path.write_text("".join(f"{float(v)!r}\n" for v in x))
    return path


def build_driver(cc, folder: Path, ff, out: Path, flags=()):
    run([cc, "-std=c99", *STRICT, "-O2", f"-DCTRL={ff.name}",
         f'-DCTRL_HEADER="{ff.name}.h"', f"-I{folder}", *flags, DRIVER,
         folder / f"{ff.name}.c", "-o", out])
    return out


def hex_outputs(text):
    return np.array([float.fromhex(line) for line in text.split()])


@pytest.fixture(scope="module")
def sources(tmp_path_factory):
    """Every design rendered in double (folder 'double') and float (folder 'float')."""
    root = tmp_path_factory.mktemp("csrc")
    designs = all_designs()
    for ff in designs:
        write(root / "double", ff)
        write(root / "float", ff, "float")
    return root, designs


# -- the text ---------------------------------------------------------------------------------

def test_api_and_macros_as_documented():
    ff = paper_design("avgA", "bdm")
    files = cgen.render(ff)
    assert set(files) == {"ff_avgA_bdm2.h", "ff_avgA_bdm2.c"}
    h = files["ff_avgA_bdm2.h"]
    assert "#define FF_AVGA_BDM2_NB 5\n" in h and "#define FF_AVGA_BDM2_NA 0\n" in h
    assert "typedef double ff_avgA_bdm2_real;" in h
    assert "void ff_avgA_bdm2_init(ff_avgA_bdm2_state *state);" in h
    assert "void ff_avgA_bdm2_reset(ff_avgA_bdm2_state *state, ff_avgA_bdm2_real x0);" in h
    assert ("ff_avgA_bdm2_real ff_avgA_bdm2_step(ff_avgA_bdm2_state *state, "
            "ff_avgA_bdm2_real x_desired);") in h
    assert "do not edit" in h and "ffgen " + ffgen.__version__ in h
    assert "Precision report" in h and "cancellation ratio" in h
    iir = cgen.render(iir_design(), precision="float")["ff_avgA_lp3.h"]
    assert "#define FF_AVGA_LP3_NA 3\n" in iir and "typedef float ff_avgA_lp3_real;" in iir


def test_literals_round_trip_and_comments_carry_exact_values():
    """Each tap's literal parses back to the same double; its exact-value comment (parsed by
    SymPy) rounds to it too, and its closed form with the symbols substituted equals it."""
    for ff in (paper_design("avgA", "bdm"), iir_design()):
        text = cgen.render(ff)[f"{ff.name}.c"]
        symbols = {sp.Symbol(k): v for k, v in ff.symbols}
        for kind, values in (("B", ff.b), ("A", ff.a)):
            for k, value in enumerate(values):
                if kind == "A" and k == 0:
                    continue
                m = re.search(rf"/\* {kind.lower()}\[{k}\] = (.*?)\n \*      = (.*?)\n \*/\n"
                              rf"#define {ff.name.upper()}_{kind}{k} \((.*?)\)\n", text, re.S)
                assert m, f"{kind}{k} missing"
                closed, exact, literal = m.groups()
                assert float(literal) == value
                exact_expr = sp.sympify(exact.split(" = ")[0])
                assert float(sp.N(exact_expr, 30)) == value
                closed_expr = sp.sympify(closed.replace("pow(", "Pow("),
                                         locals={"Pow": sp.Pow, **{str(s): s for s in symbols}})
                closed_expr = sp.nsimplify(closed_expr, rational=True)  # ccode's 3.0/2.0
                assert sp.N(closed_expr.subs(symbols) - exact_expr, 40) == pytest.approx(
                    0, abs=1e-25 * max(1.0, abs(value)))


def test_float_literals_are_single_precision():
    text = cgen.render(paper_design("avgA", "cdm"), precision="float")["ff_avgA_cdm.c"]
    literals = re.findall(r"#define FF_AVGA_CDM_\w+ \((.*?)\)", text)
    assert literals and all(lit.endswith("f") for lit in literals)
    ff = paper_design("avgA", "cdm")
    b0 = float(re.search(r"FF_AVGA_CDM_B0 \((.*?)f\)", text).group(1))
    assert np.float32(b0) == np.float32(ff.b[0])


def test_deterministic_and_no_timestamp():
    ff = paper_design("2.5A", "bdm")
    first, second = cgen.render(ff), cgen.render(paper_design("2.5A", "bdm"))
    assert first == second
    assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", "".join(first.values()))


@pytest.mark.parametrize("name", ["2fast", "ff-avgA", "", "int", "double", "restrict",
                                  "_Bool", "_private", "class", "a" * 49])
def test_bad_names_refused(name):
    ff = paper_design("avgA", "cdm").with_name(name)
    with pytest.raises(CodegenError):
        cgen.render(ff)


# -- compilers and static checks ----------------------------------------------------------------

@pytest.mark.parametrize("compiler", ["gcc", "clang"])
@pytest.mark.parametrize("std", ["c89", "c99"])
def test_compiles_warning_free(tool, sources, compiler, std, tmp_path):
    cc = tool(compiler)
    root, designs = sources
    for precision in ("double", "float"):
        run([cc, f"-std={std}", *STRICT, "-O2", "-c",
             *[root / precision / f"{ff.name}.c" for ff in designs]], cwd=tmp_path)


def test_compiles_as_cpp(tool, sources, tmp_path):
    """The header is usable from C++ (extern "C"), as an S-function build may need."""
    gxx = tool("g++")
    root, designs = sources
    main = tmp_path / "main.cpp"
    main.write_text("".join(f'#include "{ff.name}.h"\n' for ff in designs)
                    + "int main() { ff_avgA_bdm2_state s; ff_avgA_bdm2_init(&s);"
                      " return ff_avgA_bdm2_step(&s, 0.0) != 0.0; }\n")
    run([gxx, "-std=c++11", *STRICT, f"-I{root / 'double'}", "-c", main, "-o", tmp_path / "m.o"])


@pytest.mark.parametrize("std", ["c89", "c99"])
def test_cppcheck_clean(tool, sources, std):
    cppcheck = tool("cppcheck")
    root, _ = sources
    run([cppcheck, "--error-exitcode=1", "--enable=warning,style,performance,portability",
         f"--std={std}", "--quiet", root / "double", root / "float"])


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-O3", "-Os"])
def test_object_is_self_contained_and_prefixed(tool, sources, opt, tmp_path):
    """No undefined symbols (no libc/libm, no memset/memcpy from loop idioms), no writable data
    (no static state), every global symbol behind the design name."""
    gcc, nm = tool("gcc"), tool("nm")
    root, designs = sources
    for precision in ("double", "float"):
        out = tmp_path / precision
        out.mkdir()
        run([gcc, "-std=c89", opt, "-c", *[root / precision / f"{ff.name}.c" for ff in designs]],
            cwd=out)
        for ff in designs:
            obj = out / f"{ff.name}.o"
            assert run([nm, "-u", obj]).strip() == ""
            table = [line.split() for line in run([nm, obj]).splitlines()]
            kinds = {row[-2] for row in table}
            assert not kinds & set("dDbBCgGsS"), f"writable data in {ff.name}: {table}"
            exported = {row[-1] for row in table if row[-2].isupper()}
            assert exported == {f"{ff.name}_init", f"{ff.name}_reset", f"{ff.name}_step"}


def test_two_designs_link_together(tool, sources, tmp_path):
    gcc = tool("gcc")
    root, designs = sources
    ff = designs[0]
    # the link fails (build_driver raises) if two designs export a clashing symbol
    exe = build_driver(gcc, root / "double", ff, tmp_path / "both",
                       flags=[root / "double" / f"{other.name}.c" for other in designs[1:]])
    assert exe.exists()


# -- numbers: driver over a file of samples -----------------------------------------------------

@pytest.fixture(scope="module")
def signal_file(tmp_path_factory):
    x = blwn()
    return write_input(tmp_path_factory.mktemp("input") / "blwn.txt", x), x


@pytest.mark.parametrize("index", range(len(PAPER) + 1))
def test_driver_equals_lfilter(tool, sources, signal_file, index, tmp_path):
    """10^5 samples of 0-15 Hz BLWN: max|u - lfilter| <= 1e-12 max|lfilter| in double."""
    gcc = tool("gcc")
    root, designs = sources
    ff = designs[index]
    path, x = signal_file
    exe = build_driver(gcc, root / "double", ff, tmp_path / "drv")
    u = hex_outputs(run([exe, path, "a"]))
    ref = lfilter(ff.b, ff.a, x)
    assert len(u) == len(x) == 100_000
    assert np.max(np.abs(u - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_driver_within_dot_product_bound_of_exact(tool, sources, signal_file, tmp_path):
    """Against exact rational arithmetic on the same doubles: per sample within the classical
    bound |fl(b.x) - b.x| <= gamma_n sum|b_k x_k|, gamma_n = n u / (1 - n u) (Higham, Thm 3.1)."""
    gcc = tool("gcc")
    root, designs = sources
    ff = designs[PAPER.index(("avgA", "bdm"))]
    path, x = signal_file
    exe = build_driver(gcc, root / "double", ff, tmp_path / "drv")
    n = 4000
    u = hex_outputs(run([exe, path, "a"]))[:n]
    b = [Fraction(v) for v in ff.b]
    xs = [Fraction(float(v)) for v in x[:n]]
    nb = len(b)
    gamma = nb * 2.0**-53 / (1 - nb * 2.0**-53)
    for i in range(n):
        terms = [b[k] * xs[i - k] for k in range(nb) if i - k >= 0]
        exact = sum(terms)
        bound = gamma * float(sum(abs(t) for t in terms))
        assert abs(Fraction(u[i]) - exact) <= Fraction(bound)


def test_reset_starts_at_rest_and_init_from_zero(tool, sources, tmp_path):
    """After reset(x0) a constant x0 gives the DC command at once (no derivative spike); after
    init the first command is b0 * x exactly."""
    gcc = tool("gcc")
    root, designs = sources
    for ff in (designs[PAPER.index(("avgA", "bdm"))], designs[len(PAPER)]):
        x0 = 0.0123
        path = write_input(tmp_path / f"{ff.name}_const.txt", [x0] * 50)
        exe = build_driver(gcc, root / "double", ff, tmp_path / f"{ff.name}_drv")
        dc = float(sum(Fraction(v) for v in ff.b) / sum(Fraction(v) for v in ff.a))
        held = hex_outputs(run([exe, path, "a", "50", "reset"]))
        assert np.max(np.abs(held - dc * x0)) <= 1e-9 * abs(dc * x0)
        cold = hex_outputs(run([exe, path, "a", "1"]))
        assert cold[0] == ff.b[0] * x0


# -- the DS1103's CPU: PowerPC 750 under qemu -----------------------------------------------------

PPC_CASES = [("double", ("avgA", "bdm")), ("double", ("0.0A", "cdm")), ("double", "iir"),
             ("float", ("avgA", "bdm")), ("float", "iir")]


@pytest.mark.parametrize("precision,which", PPC_CASES)
def test_powerpc_750_bit_identical(tool, sources, signal_file, precision, which, tmp_path):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    root, designs = sources
    ff = designs[len(PAPER)] if which == "iir" else designs[PAPER.index(which)]
    folder = root / precision
    path, _ = signal_file
    flags = ["-ffp-contract=off"]
    ppc = tmp_path / "drv_ppc"
    run([ppc_gcc, "-mcpu=750", "-static", "-std=c99", *STRICT, "-O2", *flags,
         f"-DCTRL={ff.name}", f'-DCTRL_HEADER="{ff.name}.h"', f"-I{folder}", DRIVER,
         folder / f"{ff.name}.c", "-o", ppc])
    native = build_driver(gcc, folder, ff, tmp_path / "drv_x86", flags)
    on_ppc = run([qemu, "-cpu", "750gx", ppc, path, "a"])
    on_x86 = run([native, path, "a"])
    assert len(on_x86.split()) == 100_000
    assert on_ppc == on_x86


# -- memory and undefined behaviour over 10^6 steps -----------------------------------------------

@pytest.mark.parametrize("which", ["fir", "iir"])
def test_valgrind_memcheck_clean(tool, sources, signal_file, which, tmp_path):
    valgrind, gcc = tool("valgrind"), tool("gcc")
    root, designs = sources
    ff = designs[len(PAPER)] if which == "iir" else designs[PAPER.index(("avgA", "bdm"))]
    path, _ = signal_file
    exe = build_driver(gcc, root / "double", ff, tmp_path / "drv", ["-g"])
    run([valgrind, "-q", "--error-exitcode=1", "--leak-check=full", exe, path, "sum",
         "1000000"])


def test_sanitizers_clean(tool, sources, signal_file, tmp_path):
    gcc = tool("gcc")
    root, designs = sources
    path, _ = signal_file
    for precision in ("double", "float"):
        for ff in designs:
            exe = build_driver(gcc, root / precision, ff, tmp_path / f"{ff.name}_{precision}",
                               ["-g", "-fsanitize=address,undefined",
                                "-fno-sanitize-recover=all"])
            steps = "1000000" if ff.name in ("ff_avgA_bdm2", "ff_avgA_lp3") else "20000"
            run([exe, path, "sum", steps, "reset"])
