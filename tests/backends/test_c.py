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

DRIVER = Path(__file__).parents[1] / "drivers" / "driver.c"
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]
PAPER = [(p, m) for p in ("0.0A", "2.5A", "avgA") for m in ("cdm", "bdm")]


def paper_design(plant, method):
    return ffgen.design(plant, fs=2000, method=method, accuracy=2)


def iir_design():
    return ffgen.design(
        "avgA",
        fs=2000,
        method="lowpass",
        lowpass_order=3,
        lowpass_cutoff_hz=100.0,
        name="ff_avgA_lp3",
    )


def all_designs():
    """Paper designs, an IIR, a pure gain and a hand-built 12-tap FIR (no closed forms)."""
    out = [paper_design(p, m) for p, m in PAPER] + [iir_design()]
    out.append(
        DiscreteFeedforward(b=(2.5,), a=(1.0,), fs=1000.0, method="fit-fir", name="gain_only")
    )
    taps = tuple(float(v) for v in np.random.default_rng(3).normal(size=12))
    out.append(DiscreteFeedforward(b=taps, a=(1.0,), fs=4096.0, method="fit-fir", name="fir12"))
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
    run(
        [
            cc,
            "-std=c99",
            *STRICT,
            "-O2",
            f"-DCTRL={ff.name}",
            f'-DCTRL_HEADER="{ff.name}.h"',
            f"-I{folder}",
            *flags,
            DRIVER,
            folder / f"{ff.name}.c",
            "-o",
            out,
        ]
    )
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
    assert set(files) == {"ff_avgA_bdm2.h", "ff_avgA_bdm2.c", "ff_avgA_bdm2.mk"}
    h = files["ff_avgA_bdm2.h"]
    assert "#define FF_AVGA_BDM2_NB 5\n" in h and "#define FF_AVGA_BDM2_NA 0\n" in h
    assert "typedef double ff_avgA_bdm2_real;" in h
    assert "void ff_avgA_bdm2_init(ff_avgA_bdm2_state *state);" in h
    assert "void ff_avgA_bdm2_reset(ff_avgA_bdm2_state *state, ff_avgA_bdm2_real x0);" in h
    assert (
        "ff_avgA_bdm2_real ff_avgA_bdm2_step(ff_avgA_bdm2_state *state, "
        "ff_avgA_bdm2_real x_desired);"
    ) in h
    assert "do not edit" in h and "ffgen " + ffgen.__version__ in h
    assert "Precision report" in h and "cancellation ratio" in h
    iir = cgen.render(iir_design(), precision="float")["ff_avgA_lp3.h"]
    assert "#define FF_AVGA_LP3_NA 3\n" in iir and "typedef float ff_avgA_lp3_real;" in iir


def comment_field(text):
    """A comment field wrapped over several lines, as one line."""
    return re.sub(r"\n \*\s+", " ", text)


def paper_names(text):
    """The comments' plant symbols d_k (of D(s)) and n_k (of N(s)) as the design's a_k, b_k."""
    return re.sub(r"\bn_(\d+)", r"b_\1", re.sub(r"\bd_(\d+)", r"a_\1", text))


def test_literals_round_trip_and_comments_carry_exact_values():
    """Each tap's literal parses back to the same double; its exact-value comment (parsed by
    SymPy) rounds to it too, and its closed form with the symbols substituted equals it."""
    for ff in (paper_design("avgA", "bdm"), iir_design()):
        text = cgen.render(ff)[f"{ff.name}.c"]
        symbols = {sp.Symbol(k): v for k, v in ff.symbols}
        names = {str(s): s for s in symbols}
        common = {}  # the common subexpressions r_k of the comment, in the design's symbols
        block = re.search(r"Common subexpressions:\n(.*?) \*/", text, re.S)
        for name, expr in re.findall(
            r" \*   (r_\d+) = (.*?)(?=\n \*   r_|\n$)", block.group(1) if block else "", re.S
        ):
            common[sp.Symbol(name)] = sp.sympify(
                paper_names(comment_field(expr)), locals=names
            ).xreplace(common)
        for kind, values in (("B", ff.b), ("A", ff.a)):
            for k, value in enumerate(values):
                if kind == "A" and k == 0:
                    continue
                m = re.search(
                    rf"/\* {kind.lower()}\[{k}\] = (.*?)\n \*      = (.*?)\n \*/\n"
                    rf"#define {ff.name.upper()}_{kind}{k} \((.*?)\)\n",
                    text,
                    re.S,
                )
                assert m, f"{kind}{k} missing"
                closed, exact, literal = (comment_field(g) for g in m.groups())
                assert float(literal) == value
                exact_expr = sp.sympify(exact.split(" = ")[0])
                assert float(sp.N(exact_expr, 30)) == value
                closed_expr = sp.sympify(paper_names(closed), locals=names).xreplace(common)
                assert sp.N(closed_expr.subs(symbols) - exact_expr, 40) == pytest.approx(
                    0, abs=1e-25 * max(1.0, abs(value))
                )


def test_float_literals_are_single_precision():
    text = cgen.render(paper_design("avgA", "cdm"), precision="float", realization="direct")[
        "ff_avgA_cdm.c"
    ]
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


@pytest.mark.parametrize(
    "name",
    ["2fast", "ff-avgA", "", "int", "double", "restrict", "_Bool", "_private", "class", "a" * 49],
)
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
        run(
            [
                cc,
                f"-std={std}",
                *STRICT,
                "-O2",
                "-c",
                *[root / precision / f"{ff.name}.c" for ff in designs],
            ],
            cwd=tmp_path,
        )


def test_compiles_as_cpp(tool, sources, tmp_path):
    """The header is usable from C++ (extern "C"), as an S-function build may need."""
    gxx = tool("g++")
    root, designs = sources
    main = tmp_path / "main.cpp"
    main.write_text(
        "".join(f'#include "{ff.name}.h"\n' for ff in designs)
        + "int main() { ff_avgA_bdm2_state s; ff_avgA_bdm2_init(&s);"
        " return ff_avgA_bdm2_step(&s, 0.0) != 0.0; }\n"
    )
    run([gxx, "-std=c++11", *STRICT, f"-I{root / 'double'}", "-c", main, "-o", tmp_path / "m.o"])


@pytest.mark.parametrize("std", ["c89", "c99"])
def test_cppcheck_clean(tool, sources, std):
    cppcheck = tool("cppcheck")
    root, _ = sources
    run(
        [
            cppcheck,
            "--error-exitcode=1",
            "--enable=warning,style,performance,portability",
            f"--std={std}",
            "--quiet",
            root / "double",
            root / "float",
        ]
    )


@pytest.mark.parametrize("opt", ["-O0", "-O2", "-O3", "-Os"])
def test_object_is_self_contained_and_prefixed(tool, sources, opt, tmp_path):
    """No undefined symbols (no libc/libm, no memset/memcpy from loop idioms), no writable data
    (no static state), every global symbol behind the design name."""
    gcc, nm = tool("gcc"), tool("nm")
    root, designs = sources
    for precision in ("double", "float"):
        out = tmp_path / precision
        out.mkdir()
        run(
            [gcc, "-std=c89", opt, "-c", *[root / precision / f"{ff.name}.c" for ff in designs]],
            cwd=out,
        )
        for ff in designs:
            obj = out / f"{ff.name}.o"
            assert run([nm, "-u", obj]).strip() == ""
            table = [line.split() for line in run([nm, obj]).splitlines()]
            kinds = {row[-2] for row in table}
            assert not kinds & set("dDbBCgGsS"), f"writable data in {ff.name}: {table}"
            exported = {row[-1] for row in table if row[-2].isupper()}
            assert exported == {
                f"{ff.name}_init",
                f"{ff.name}_reset",
                f"{ff.name}_step",
                f"{ff.name}_process",
            }


def test_two_designs_link_together(tool, sources, tmp_path):
    gcc = tool("gcc")
    root, designs = sources
    ff = designs[0]
    # the link fails (build_driver raises) if two designs export a clashing symbol
    exe = build_driver(
        gcc,
        root / "double",
        ff,
        tmp_path / "both",
        flags=[root / "double" / f"{other.name}.c" for other in designs[1:]],
    )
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

PPC_CASES = [
    ("double", ("avgA", "bdm")),
    ("double", ("0.0A", "cdm")),
    ("double", "iir"),
    ("float", ("avgA", "bdm")),
    ("float", "iir"),
]


@pytest.mark.parametrize("precision,which", PPC_CASES)
def test_powerpc_750_bit_identical(tool, sources, signal_file, precision, which, tmp_path):
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    root, designs = sources
    ff = designs[len(PAPER)] if which == "iir" else designs[PAPER.index(which)]
    folder = root / precision
    path, _ = signal_file
    flags = ["-ffp-contract=off"]
    ppc = tmp_path / "drv_ppc"
    run(
        [
            ppc_gcc,
            "-mcpu=750",
            "-static",
            "-std=c99",
            *STRICT,
            "-O2",
            *flags,
            f"-DCTRL={ff.name}",
            f'-DCTRL_HEADER="{ff.name}.h"',
            f"-I{folder}",
            DRIVER,
            folder / f"{ff.name}.c",
            "-o",
            ppc,
        ]
    )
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
    run([valgrind, "-q", "--error-exitcode=1", "--leak-check=full", exe, path, "sum", "1000000"])


def test_sanitizers_clean(tool, sources, signal_file, tmp_path):
    gcc = tool("gcc")
    root, designs = sources
    path, _ = signal_file
    for precision in ("double", "float"):
        for ff in designs:
            exe = build_driver(
                gcc,
                root / precision,
                ff,
                tmp_path / f"{ff.name}_{precision}",
                ["-g", "-fsanitize=address,undefined", "-fno-sanitize-recover=all"],
            )
            steps = "1000000" if ff.name in ("ff_avgA_bdm2", "ff_avgA_lp3") else "20000"
            run([exe, path, "sum", steps, "reset"])


# -- the difference realization, process, banks, build files ------------------------------------


def _support(module):
    """A module of tests/support (the tests run with --import-mode=importlib)."""
    import importlib.util

    path = Path(__file__).parents[1] / "support" / f"{module}.py"
    spec = importlib.util.spec_from_file_location(f"ffgen_tests_{module}", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


REFERENCE = _support("reference")


def slow_signal(n, fs, magnitude=0.01, taper_s=0.5):
    """Near ``magnitude``, varying slowly (2 Hz + 7 Hz): the RTHS regime of the report. The
    motion fades in over ``taper_s`` (a smoothstep of a raised cosine), so a start at rest at
    x[0] has no derivative spike to dominate the largest command."""
    t = np.arange(n) / fs
    ramp = np.where(t < taper_s, 0.5 * (1 - np.cos(np.pi * t / taper_s)), 1.0)
    ramp = ramp * ramp * (3 - 2 * ramp)
    return magnitude * (
        1 + ramp * (0.5 * np.sin(2 * np.pi * 2 * t) + 0.25 * np.sin(2 * np.pi * 7 * t))
    )


def difference_designs():
    """FIR (paper, benchmark plant, ten poles at accuracy 6), IIR low-pass, matched, fit."""
    return [
        paper_design("avgA", "bdm"),
        paper_design("0.0A", "cdm"),
        iir_design(),
        ffgen.design(
            "1.6e7*(s+300)/((s+151.7)*(s^2+250.4*s+1.061e5))",
            fs=2000,
            discretization="matched",
            name="ff_zero_matched",
        ),
        ffgen.design(REFERENCE.benchmark_plant(), fs=4096, accuracy=3, name="rths_bdm3"),
        ffgen.design(REFERENCE.ten_pole_plant(), fs=4096, accuracy=6, name="poles10_bdm6"),
    ]


def exact_taps_of(ff):
    from ffgen.analysis.precision import exact_taps

    return exact_taps(ff)


def run_driver(gcc, folder, ff, x, tmp_path, *args, flags=()):
    path = write_input(tmp_path / f"{ff.name}_x.txt", x)
    exe = build_driver(gcc, folder, ff, tmp_path / f"{ff.name}_drv", flags)
    return hex_outputs(run([exe, path, "a", str(len(x)), *args]))


@pytest.mark.parametrize("index", range(6))
def test_difference_form_within_1e13_of_the_exact_filter(tool, tmp_path, index):
    """Same double inputs, from rest at x0: the difference form within 1e-13 (relative to the
    largest command) of the exact filter of the exact taps; the direct form is printed beside
    it and, for the cancelling designs, far worse."""
    gcc = tool("gcc")
    ff = difference_designs()[index]
    x = slow_signal(int(2 * ff.fs), ff.fs)
    exact = REFERENCE.exact_filter(*exact_taps_of(ff), x, x0=x[0])
    errors = {}
    for realization in ("direct", "difference"):
        folder = tmp_path / realization
        folder.mkdir()
        for name, text in cgen.render(ff, realization=realization).items():
            (folder / name).write_text(text)
        u = run_driver(
            gcc,
            folder,
            ff,
            x,
            tmp_path / realization,
            "reset",
            "process",
            flags=["-ffp-contract=off"],
        )
        errors[realization] = REFERENCE.relative_error(u, exact)
    print(ff.name, errors)
    assert errors["difference"] <= 1e-13
    if ff.name in ("rths_bdm3", "poles10_bdm6"):
        assert errors["direct"] > 1e3 * errors["difference"]


@pytest.mark.parametrize("precision", ["double", "float"])
def test_constant_input_gives_exactly_the_dc_gain(tool, tmp_path, precision):
    """From rest at x0, a constant x0 gives w[0] * x0 in every step: the DC gain rounded once
    (to the code's precision), times x0, rounded once. The direct form of the ten-pole design
    misses it by orders of magnitude (its rounded taps sum to about 4e9, not 1)."""
    gcc = tool("gcc")
    x0 = 0.0123
    for ff in (paper_design("avgA", "bdm"), difference_designs()[5]):
        files = cgen.render(ff, precision=precision, realization="difference")
        for name, text in files.items():
            (tmp_path / name).write_text(text)
        u = run_driver(gcc, tmp_path, ff, [x0] * 64, tmp_path, "reset")
        b, a = exact_taps_of(ff)
        dc = sum(b) / sum(a)
        if precision == "double":
            expected = float(dc) * x0
        else:
            expected = float(np.float32(np.float32(float(dc)) * np.float32(x0)))
        assert np.all(u == expected)
    files = cgen.render(ff, realization="direct")
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    u = run_driver(gcc, tmp_path, ff, [x0] * 64, tmp_path, "reset")
    assert abs(u[-1] / x0 - 1.0) > 1.0


def _ppc_build(ppc_gcc, folder, ff, out, obj=None):
    sources = [obj] if obj is not None else [folder / f"{ff.name}.c"]
    run(
        [
            ppc_gcc,
            "-mcpu=750",
            "-static",
            "-std=c99",
            *STRICT,
            "-O2",
            "-ffp-contract=off",
            f"-DCTRL={ff.name}",
            f'-DCTRL_HEADER="{ff.name}.h"',
            f"-I{folder}",
            DRIVER,
            *sources,
            "-o",
            out,
        ]
    )
    return out


@pytest.mark.parametrize(
    "precision,which", [("double", 0), ("double", 2), ("double", 4), ("float", 0), ("float", 2)]
)
def test_difference_form_bit_identical_on_powerpc_750(
    tool, signal_file, precision, which, tmp_path
):
    """Built with the generated makefile (target ppc) and linked with the driver under
    qemu-ppc -cpu 750gx, the difference form gives the %a outputs of x86-64 gcc -std=c99
    -ffp-contract=off, through _step and through _process."""
    ppc_gcc, qemu, gcc, make = (
        tool("powerpc-linux-gnu-gcc"),
        tool("qemu-ppc"),
        tool("gcc"),
        tool("make"),
    )
    ff = difference_designs()[which]
    for name, text in cgen.render(ff, precision=precision, realization="difference").items():
        (tmp_path / name).write_text(text)
    run([make, "-f", f"{ff.name}.mk", "ppc"], cwd=tmp_path)
    ppc = _ppc_build(ppc_gcc, tmp_path, ff, tmp_path / "drv_ppc", tmp_path / f"{ff.name}_ppc.o")
    native = build_driver(gcc, tmp_path, ff, tmp_path / "drv_x86", ["-ffp-contract=off"])
    path, _ = signal_file
    on_ppc = run([qemu, "-cpu", "750gx", ppc, path, "a", "100000", "init", "process"])
    on_x86 = run([native, path, "a", "100000", "init", "step"])
    assert len(on_x86.split()) == 100_000
    assert on_ppc == on_x86


def test_clang_honours_the_pragma_without_flags(tool, signal_file, tmp_path):
    """clang contracts a*b + c into fmadd on PowerPC by default (-ffp-contract=on); the
    generated #pragma STDC FP_CONTRACT OFF keeps it from doing so without any flag, so the
    object gives the bits of x86-64. Removing the pragma from a copy brings fmadd back."""
    clang, objdump = tool("clang"), tool("powerpc-linux-gnu-objdump")
    ppc_gcc, qemu, gcc = tool("powerpc-linux-gnu-gcc"), tool("qemu-ppc"), tool("gcc")
    ff = paper_design("avgA", "bdm")
    for name, text in cgen.render(ff, realization="direct").items():
        (tmp_path / name).write_text(text)
    source = tmp_path / f"{ff.name}.c"
    bare = tmp_path / "bare" / source.name
    bare.parent.mkdir()
    bare.write_text(source.read_text().replace("#pragma STDC FP_CONTRACT OFF", ""))
    (bare.parent / f"{ff.name}.h").write_text((tmp_path / f"{ff.name}.h").read_text())
    objects = {}
    for label, src in (("pragma", source), ("bare", bare)):
        obj = tmp_path / f"{label}.o"
        run(
            [
                clang,
                "--target=powerpc-linux-gnu",
                "-mcpu=750",
                "-O2",
                "-std=c99",
                *STRICT,
                "-c",
                src,
                "-o",
                obj,
            ]
        )
        objects[label] = run([objdump, "-d", obj])
    assert not re.search(r"\bfn?m(add|sub)s?\b", objects["pragma"])
    assert re.search(r"\bfn?m(add|sub)s?\b", objects["bare"])
    exe = _ppc_build(ppc_gcc, tmp_path, ff, tmp_path / "drv", tmp_path / "pragma.o")
    path, _ = signal_file
    native = build_driver(gcc, tmp_path, ff, tmp_path / "drv_x86", ["-ffp-contract=off"])
    assert run([qemu, "-cpu", "750gx", exe, path, "a"]) == run([native, path, "a"])


def test_makefile_builds_with_the_flags_that_keep_the_bits(tool, tmp_path):
    """make -f <name>.mk passes -std=c99 -ffp-contract=off to $(CC) and the cross-compiler."""
    make = tool("make")
    tool("gcc")
    ff = paper_design("avgA", "bdm")
    for name, text in cgen.render(ff).items():
        (tmp_path / name).write_text(text)
    dry = run([make, "-n", "-f", f"{ff.name}.mk", "all", "ppc"], cwd=tmp_path)
    commands = [line for line in dry.splitlines() if f"{ff.name}.c" in line]
    assert len(commands) == 2 and commands[1].startswith("powerpc-linux-gnu-gcc -mcpu=750")
    assert all("-std=c99 -ffp-contract=off" in line for line in commands)
    run(
        [make, "-f", f"{ff.name}.mk", "CC=gcc", "CFLAGS=-O2 -Wall -Wextra -pedantic -Werror"],
        cwd=tmp_path,
    )
    assert (tmp_path / f"{ff.name}.o").is_file()


@pytest.mark.parametrize("realization", ["direct", "difference"])
def test_process_equals_step_for_every_design(tool, sources, signal_file, realization, tmp_path):
    """The driver runs one instance through _step and one through _process on blocks of 1 to
    16 samples and stops at the first differing bit (exit 3)."""
    gcc = tool("gcc")
    path, _ = signal_file
    for ff in all_designs():
        folder = tmp_path / ff.name
        folder.mkdir()
        for name, text in cgen.render(ff, realization=realization).items():
            (folder / name).write_text(text)
        exe = build_driver(gcc, folder, ff, folder / "drv")
        out = run([exe, path, "a", "20000", "reset", "process"])
        assert len(out.split()) == 20000


def bank_designs():
    return [paper_design("0.0A", "bdm"), paper_design("2.5A", "bdm"), iir_design()]


@pytest.mark.parametrize("realization", ["direct", "difference"])
def test_bank_switches_like_the_reference_model(tool, tmp_path, realization):
    """A bank (two FIR and an IIR design) switched between samples equals the time-varying
    reference filter (the selected design's exact taps over the common history): within
    1e-13 of the largest command in the difference form, within the direct form's own
    rounding (1e-11: the taps cancel 1.7e4-fold) in the direct form; selecting an index out
    of range is refused."""
    gcc = tool("gcc")
    designs = bank_designs()
    files = cgen.render_bank("ffbank", designs, ["low", "high", "lp"], realization=realization)
    for name, text in files.items():
        (tmp_path / name).write_text(text)
    header = files["ffbank.h"]
    assert "#define FFBANK_LOW 0\n" in header and "#define FFBANK_LP 2\n" in header
    assert "int ffbank_select(ffbank_state *state, unsigned int design);" in header
    x = slow_signal(6000, 2000.0)
    schedule = {0: 0, 1500: 1, 2600: 2, 3900: 0, 5000: 1}
    path = write_input(tmp_path / "x.txt", x)
    exe = tmp_path / "drv"
    run(
        [
            gcc,
            "-std=c99",
            *STRICT,
            "-O2",
            "-DCTRL=ffbank",
            '-DCTRL_HEADER="ffbank.h"',
            "-DCTRL_BANK",
            f"-I{tmp_path}",
            DRIVER,
            tmp_path / "ffbank.c",
            "-o",
            exe,
        ]
    )
    switches = ",".join(f"{k}:{i}" for k, i in schedule.items())
    u = hex_outputs(run([exe, path, "a", str(len(x)), "reset", "process", switches]))
    ref = REFERENCE.exact_filter(
        [exact_taps_of(ff) for ff in designs], None, x, x0=x[0], switches=schedule
    )
    assert REFERENCE.relative_error(u, ref) <= {"direct": 1e-11, "difference": 1e-13}[realization]
    bad = subprocess.run(
        [str(exe), str(path), "a", "10", "init", "step", "5:3"], capture_output=True, text=True
    )
    assert bad.returncode == 3 and "select 3 refused" in bad.stderr


def test_bank_switch_at_rest_moves_by_the_dc_gains_only(tool, tmp_path):
    """At rest at x0 a switch between the two FIR designs moves the command from DC_old x0 to
    DC_new x0 in one step and nothing else (no derivative spike: the history is kept); each
    design of the bank from rest gives the bits of its single-design code (zero padding adds
    exactly 0)."""
    gcc = tool("gcc")
    designs = bank_designs()
    for name, text in cgen.render_bank(
        "ffbank", designs, ["low", "high", "lp"], realization="difference"
    ).items():
        (tmp_path / name).write_text(text)
    x0 = 0.02
    path = write_input(tmp_path / "rest.txt", [x0] * 40)
    exe = tmp_path / "drv"
    run(
        [
            gcc,
            "-std=c99",
            *STRICT,
            "-O2",
            "-ffp-contract=off",
            "-DCTRL=ffbank",
            '-DCTRL_HEADER="ffbank.h"',
            "-DCTRL_BANK",
            f"-I{tmp_path}",
            DRIVER,
            tmp_path / "ffbank.c",
            "-o",
            exe,
        ]
    )
    u = hex_outputs(run([exe, path, "a", "40", "reset", "step", "20:1"]))
    dc = [float(sum(b) / sum(a)) for b, a in map(exact_taps_of, designs)]
    assert np.all(u[:20] == u[0]) and u[0] == pytest.approx(dc[0] * x0, rel=1e-15)
    assert np.all(u[20:] == u[20]) and u[20] == pytest.approx(dc[1] * x0, rel=1e-15)
    x = slow_signal(2000, 2000.0)
    signal = write_input(tmp_path / "x.txt", x)
    for index, ff in enumerate(designs):
        single = tmp_path / ff.name
        single.mkdir()
        for name, text in cgen.render(ff, realization="difference").items():
            (single / name).write_text(text)
        alone = hex_outputs(
            run([build_driver(gcc, single, ff, single / "drv", ["-ffp-contract=off"]), signal, "a"])
        )
        banked = hex_outputs(run([exe, signal, "a", str(len(x)), "init", "step", f"0:{index}"]))
        assert np.array_equal(alone, banked)


def test_bank_refuses_bad_members():
    designs = bank_designs()
    with pytest.raises(CodegenError, match="differ"):
        cgen.render_bank("b", designs[:2], ["same", "SAME"])
    with pytest.raises(CodegenError, match="sampling rate"):
        cgen.render_bank("b", [designs[0], ffgen.design("avgA", fs=4096)], ["x", "y"])
    with pytest.raises(CodegenError):
        cgen.render_bank("b", designs[:2], ["ok", "2bad"])


def test_comments_read_as_mathematics_within_100_columns():
    """Closed forms as mathematics (dt^3, 3/2; no pow() or 3.0/2.0), plant coefficients named
    d_k and n_k (never b_0 beside the taps b[k]), common sums named r_k, Doxygen on every
    function, the version macro, and no line over 100 columns."""
    ff = iir_design()
    files = cgen.render(ff)
    text = files["ff_avgA_lp3.c"]
    assert "pow(" not in text and ".0/" not in text and "dt^3" in text
    assert not re.search(r"\b[ab]_\d", text)
    assert "r_1 = dt^3*n_0 + 2*dt^2*n_1 + 4*dt*n_2 + 8*n_3" in text
    assert "(d_0*dt^3 + 2*d_1*dt^2 + 4*d_2*dt + 8*d_3)/r_1" in text
    header = files["ff_avgA_lp3.h"]
    assert f'#define FF_AVGA_LP3_FFGEN_VERSION "{ffgen.__version__}"' in header
    prototypes = re.findall(r"^\S[^\n;]*\([^;]*\);", header, re.M | re.S)
    assert len(prototypes) == 4
    for proto in prototypes:
        block = header[: header.index(proto)].rsplit("/**", 1)[1]
        assert "@brief" in block and block.count("@param") == proto.count(",") + 1
    for ff in difference_designs():
        for realization in ("direct", "difference"):
            for name, body in cgen.render(ff, realization=realization).items():
                assert max(map(len, body.splitlines())) <= 100, name
