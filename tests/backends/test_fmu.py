"""FMU export (ffgen.backends.fmu): an FMI 2.0 co-simulation unit that FMPy validates and
simulates to the numbers of the Python model (DiscreteFeedforward.filter), with reproducible
bytes; its sources compile strict and cppcheck clean; missing tools are refused with exit 2.
Also here: ffgen.files.atomic.write_files with bytes (the FMU is the first binary output).
"""

import io
import json
import math
import os
import subprocess
import sys
import zipfile
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest

import ffgen
from ffgen.backends import c as c_backend
from ffgen.backends import fmu
from ffgen.backends.fmu import build
from ffgen.backends.generate import generate
from ffgen.cli import main
from ffgen.errors import CodegenError
from ffgen.files.atomic import write_files

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402  (after the skip: FMPy is optional)
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

# generate() warns about the avgA design's input quantization; not what these tests check
pytestmark = pytest.mark.filterwarnings("ignore::ffgen.errors.FFGenWarning")

FS = 2000.0
EPS = 2.0**-53
STRICT = ["-Wall", "-Wextra", "-Wpedantic", "-Werror"]


def fir_design():
    return ffgen.design("avgA", fs=FS, method="bdm", accuracy=2)


def iir_design():
    return ffgen.design(
        "avgA",
        fs=FS,
        method="lowpass",
        lowpass_order=3,
        lowpass_cutoff_hz=100.0,
        name="ff_avgA_lp3",
    )


_BUILT = {}


@pytest.fixture
def fmus(tool, tmp_path_factory):
    """``{design name: (ff, path of its .fmu)}`` written by ffgen.backends.generate (built
    once per session; the binary is compiled at generation time, hence the compiler)."""
    tool("gcc")
    if not _BUILT:
        out = tmp_path_factory.mktemp("fmu")
        for ff in (fir_design(), iir_design()):
            paths = generate(ff, ["fmu"], out)
            assert [p.name for p in paths] == [f"{ff.name}.fmu"]
            _BUILT[ff.name] = (ff, paths[0])
    return _BUILT


def signal(n=1500, x0=0.0, seed=5):
    """0-20 Hz noise starting at rest at x0 (its first samples equal x0)."""
    rng = np.random.default_rng(seed)
    w = np.fft.rfft(rng.standard_normal(4 * n))
    w[np.fft.rfftfreq(4 * n, 1 / FS) > 20.0] = 0
    x = np.fft.irfft(w, 4 * n)[:n]
    x = 1e-3 * x / np.std(x) * np.minimum(np.arange(n) / 200.0, 1.0) ** 3
    return x0 + x


def fmpy_run(path, x, **kw):
    t = np.arange(len(x)) / FS
    inputs = np.array(list(zip(t, x)), dtype=[("time", float), ("x_desired", float)])
    kw.setdefault("output_interval", 1 / FS)
    return simulate_fmu(
        str(path), start_time=0.0, stop_time=float(t[-1]), input=inputs, output=["u"], **kw
    )


def fir_bound(ff, x):
    """lfilter's direct form within gamma_n sum|b_k x_{i-k}| (Higham, Thm 3.1); the FMU's C
    core allowed three times that."""
    n = len(ff.b)
    return 4 * n * EPS / (1 - n * EPS) * float(np.sum(np.abs(ff.b))) * float(np.max(np.abs(x)))


# -- numbers: FMPy against the Python model -----------------------------------------------------


@pytest.mark.parametrize("which", ["ff_avgA_bdm2", "ff_avgA_lp3"])
def test_fmpy_simulation_equals_the_python_model(fmus, which):
    ff, path = fmus[which]
    x = signal()
    res = fmpy_run(path, x)
    assert len(res) == len(x)
    assert np.allclose(res["time"], np.arange(len(x)) / FS, rtol=0, atol=1e-12)
    ref = ff.filter(x)
    u = res["u"]
    assert u[0] == 0.0  # at rest at 0 before the first step
    # the value recorded at t_{k+1} is the command of x_k (held over the step)
    err = np.max(np.abs(u[1:] - ref[:-1]))
    bound = fir_bound(ff, x) if len(ff.a) == 1 else 1e-12 * np.max(np.abs(ref))
    assert err <= bound, (err, bound)
    assert np.max(np.abs(ref)) > 1e-4


def test_start_at_rest_at_the_first_value(fmus):
    """A record starting at x0 != 0: the FMU leaves initialization at rest there, which is
    ff.filter(x - x0) + DC x0 (linearity; no derivative spike at t = 0)."""
    ff, path = fmus["ff_avgA_bdm2"]
    x0 = 0.0125
    x = signal(800, x0=x0)
    u = fmpy_run(path, x)["u"]
    dc = float(np.sum(ff.b) / np.sum(ff.a))
    ref = ff.filter(x - x0) + dc * x0
    assert abs(u[0] - dc * x0) <= 1e-12 * abs(dc * x0)
    assert np.max(np.abs(u[1:] - ref[:-1])) <= fir_bound(ff, x)


def test_fmi_calls_one_by_one(fmus, tmp_path):
    """The FMI functions through FMPy's low-level class: steps equal the Python model, a
    wrong step size or a write to the output is an error, sample_time only takes dt."""
    ff, path = fmus["ff_avgA_bdm2"]
    folder = fmpy.extract(str(path), str(tmp_path / "x"))
    md = fmpy.read_model_description(folder)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=folder,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="one",
    )
    x = signal(60)
    try:
        slave.instantiate()
        slave.setReal([vr["sample_time"]], [ff.dt])  # the design's value: accepted
        with pytest.raises(FMICallException, match="fmi2SetReal"):
            slave.setReal([vr["sample_time"]], [2 * ff.dt])
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        got = []
        for k, xk in enumerate(x):
            slave.setReal([vr["x_desired"]], [float(xk)])
            slave.doStep(currentCommunicationPoint=k * ff.dt, communicationStepSize=ff.dt)
            got.append(slave.getReal([vr["u"]])[0])
        assert np.max(np.abs(np.array(got) - ff.filter(x))) <= fir_bound(ff, x)
        assert slave.getReal([vr["sample_time"]]) == [ff.dt]
        with pytest.raises(FMICallException, match="fmi2DoStep"):
            slave.doStep(
                currentCommunicationPoint=len(x) * ff.dt, communicationStepSize=1.5 * ff.dt
            )
        with pytest.raises(FMICallException, match="fmi2SetReal"):
            slave.setReal([vr["u"]], [1.0])
        with pytest.raises(FMICallException, match="fmi2SetReal"):
            slave.setReal([vr["sample_time"]], [ff.dt])  # fixed after initialization
        slave.terminate()
    finally:
        slave.freeInstance()


class Slave:
    """An instantiated FMU2Slave of ``path`` with its value references (``vr``); freed by
    ``with``."""

    def __init__(self, path, folder):
        folder = fmpy.extract(str(path), str(folder))
        md = fmpy.read_model_description(folder)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(
            guid=md.guid,
            unzipDirectory=folder,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName="slave",
        )

    def __enter__(self):
        self.fmu.instantiate()
        return self

    def __exit__(self, *exc):
        self.fmu.freeInstance()

    def get(self, name):
        return self.fmu.getReal([self.vr[name]])[0]

    def set(self, name, value):
        self.fmu.setReal([self.vr[name]], [float(value)])


@pytest.mark.parametrize("which", ["ff_avgA_bdm2", "ff_avgA_lp3"])
def test_u_in_initialization_mode_is_the_command_at_rest(fmus, which, tmp_path):
    """u is declared calculated with x_desired as its initial dependency: in initialization
    mode it reads as the command at rest at the x_desired set so far, DC gain * x0 (from the
    exact taps), and the same value after leaving initialization."""
    ff, path = fmus[which]
    dc = float(sum(Fraction(b) for b in ff.b) / sum(Fraction(a) for a in ff.a))
    with Slave(path, tmp_path) as slave:
        slave.fmu.setupExperiment(startTime=0.0)
        slave.fmu.enterInitializationMode()
        for x0 in (0.0125, -0.003):
            slave.set("x_desired", x0)
            assert slave.get("u") == pytest.approx(dc * x0, rel=1e-12, abs=0.0)
        slave.fmu.exitInitializationMode()
        assert slave.get("u") == pytest.approx(dc * -0.003, rel=1e-12, abs=0.0)


def test_a_jump_in_the_communication_point_is_refused(fmus, tmp_path):
    """fmi2DoStep runs only at the point where the last step ended (the start time first):
    a jump forward, a repeated step and a step before the start are errors that leave the FMU
    where it was, so the step at the right point still gives the Python model's command."""
    ff, path = fmus["ff_avgA_bdm2"]
    x = signal(40)
    start = 0.25
    with Slave(path, tmp_path) as slave:
        slave.fmu.setupExperiment(startTime=start)
        slave.fmu.enterInitializationMode()
        slave.fmu.exitInitializationMode()
        with pytest.raises(FMICallException, match="fmi2DoStep"):
            slave.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=ff.dt)
        got, t = [], start
        for k, xk in enumerate(x):
            slave.set("x_desired", xk)
            if k == 10:
                for wrong in (t + ff.dt, t - ff.dt, t + 3 * ff.dt):
                    with pytest.raises(FMICallException, match="fmi2DoStep"):
                        slave.fmu.doStep(
                            currentCommunicationPoint=wrong, communicationStepSize=ff.dt
                        )
            # the master's point, computed from the start as FMPy does: within an ulp of the sum
            t = start + k * ff.dt
            slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=ff.dt)
            t = start + (k + 1) * ff.dt
            got.append(slave.get("u"))
        assert np.max(np.abs(np.array(got) - ff.filter(x))) <= fir_bound(ff, x)
        with pytest.raises(FMICallException, match="fmi2DoStep"):
            slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=2 * ff.dt)


def test_other_step_sizes_are_refused(fmus):
    ff, path = fmus["ff_avgA_bdm2"]
    x = signal(200)
    with pytest.raises(FMICallException, match="fmi2DoStep"):
        fmpy_run(path, x, output_interval=2 * ff.dt)
    with pytest.raises(FMICallException, match="fmi2SetReal"):
        fmpy_run(path, x, start_values={"sample_time": 1e-3})
    assert len(fmpy_run(path, x, start_values={"sample_time": ff.dt})) == len(x)


def test_wrong_guid_is_refused(fmus, tmp_path):
    _, path = fmus["ff_avgA_bdm2"]
    folder = fmpy.extract(str(path), str(tmp_path / "x"))
    md = fmpy.read_model_description(folder)
    slave = FMU2Slave(
        guid="{00000000-0000-0000-0000-000000000000}",
        unzipDirectory=folder,
        modelIdentifier=md.coSimulation.modelIdentifier,
    )
    with pytest.raises(Exception, match="instantiate"):
        slave.instantiate()
    slave.freeLibrary()


# -- the archive ------------------------------------------------------------------------------


def test_fmpy_validation_passes(fmus):
    for _, path in fmus.values():
        assert validate_fmu(str(path)) == []
        md = fmpy.read_model_description(str(path), validate=True)
        assert md.fmiVersion == "2.0" and md.coSimulation is not None
        assert md.modelExchange is None
        by_name = {v.name: v for v in md.modelVariables}
        assert (
            by_name["x_desired"].causality,
            by_name["u"].causality,
            by_name["sample_time"].causality,
        ) == ("input", "output", "parameter")
        assert float(by_name["sample_time"].start) == 1 / FS
        assert float(md.defaultExperiment.stepSize) == 1 / FS


def test_archive_layout_and_reproducible_bytes(fmus, tmp_path):
    ff, path = fmus["ff_avgA_bdm2"]
    data = path.read_bytes()
    with zipfile.ZipFile(io.BytesIO(data)) as archive:
        infos = archive.infolist()
        names = [i.filename for i in infos]
        assert (
            names
            == sorted(names)
            == sorted(
                [
                    "modelDescription.xml",
                    f"binaries/linux64/{ff.name}.so",
                    f"sources/{ff.name}.c",
                    f"sources/{ff.name}.h",
                    f"sources/{ff.name}_fmi2.c",
                ]
            )
        )
        assert {i.date_time for i in infos} == {(1980, 1, 1, 0, 0, 0)}
        text = {n: archive.read(n).decode() for n in names if not n.endswith(".so")}
        assert archive.read(f"binaries/linux64/{ff.name}.so")[:4] == b"\x7fELF"
    assert text == fmu.sources(ff)  # the text files, as sources() gives them
    # a second generation elsewhere (other temporary folders, other cwd): the same bytes
    other = generate(ff, ["fmu"], tmp_path / "again")[0]
    assert other.read_bytes() == data
    assert write_files(path.parent, {path.name: data}).unchanged == (path,)


def test_sources_are_the_c_target_and_a_wrapper():
    ff = fir_design()
    files = fmu.sources(ff)
    core = {k: v for k, v in c_backend.render(ff).items() if k.endswith((".c", ".h"))}
    assert sorted(core) == [f"{ff.name}.c", f"{ff.name}.h"]
    for name, body in core.items():
        assert files[f"sources/{name}"] == body  # the C target's files, unchanged
    wrapper = files[f"sources/{ff.name}_fmi2.c"]
    assert "do not edit" in wrapper.splitlines()[1]
    assert "20" + "26" not in wrapper and "20" + "26" not in files["modelDescription.xml"]
    assert files == fmu.sources(fir_design())  # deterministic
    guid = fmu.guid(ff, core, "double")
    assert f'guid="{guid}"' in files["modelDescription.xml"] and f'"{guid}"' in wrapper
    assert fmu.guid(iir_design(), core, "double") != guid
    assert (
        fmu.sources(ff, precision="float")["modelDescription.xml"] != files["modelDescription.xml"]
    )  # another binary, another GUID


@pytest.mark.parametrize("compiler", ["gcc", "clang"])
def test_wrapper_compiles_strict(tool, tmp_path, compiler):
    cc = tool(compiler)
    include = build.fmi2_headers()
    for precision in ("double", "float"):
        folder = tmp_path / precision
        folder.mkdir()
        for name, body in fmu.sources(fir_design(), precision=precision).items():
            (folder / Path(name).name).write_text(body)
        for std in ("c89", "c99"):
            subprocess.run(
                [
                    cc,
                    f"-std={std}",
                    *STRICT,
                    "-O2",
                    "-fPIC",
                    "-c",
                    "-I",
                    str(include),
                    f"{fir_design().name}_fmi2.c",
                    f"{fir_design().name}.c",
                ],
                cwd=folder,
                check=True,
                capture_output=True,
            )


def test_wrapper_cppcheck_clean(tool, tmp_path):
    cppcheck = tool("cppcheck")
    for name, body in fmu.sources(fir_design()).items():
        (tmp_path / Path(name).name).write_text(body)
    for std in ("c89", "c99"):
        res = subprocess.run(
            [
                cppcheck,
                "--error-exitcode=1",
                "--quiet",
                f"--std={std}",
                "--enable=warning,style,performance,portability",
                f"-I{build.fmi2_headers()}",
                f"-I{tmp_path}",
                str(tmp_path),
            ],
            capture_output=True,
            text=True,
        )
        assert res.returncode == 0, res.stderr


def test_only_fmi_functions_are_exported(tool, fmus, tmp_path):
    nm = tool("nm")
    ff, path = fmus["ff_avgA_bdm2"]
    with zipfile.ZipFile(path) as archive:
        lib = tmp_path / "lib.so"
        lib.write_bytes(archive.read(f"binaries/linux64/{ff.name}.so"))
    rows = [
        line.split()
        for line in subprocess.run(
            [nm, "-D", "--defined-only", str(lib)], capture_output=True, text=True, check=True
        ).stdout.splitlines()
    ]
    exported = {row[-1] for row in rows if row[-2] == "T"}
    assert {"fmi2Instantiate", "fmi2DoStep", "fmi2GetReal", "fmi2SetReal"} <= exported
    assert all(name.startswith("fmi2") for name in exported)  # the core stays hidden


# -- the command line and refusals -------------------------------------------------------------


def test_cli_target_fmu(fmus, tmp_path, capsys):
    assert (
        main(["generate", "avgA", "--target", "fmu", "--out", str(tmp_path), "--format", "json"])
        == 0
    )
    data = json.loads(capsys.readouterr().out)
    assert data["targets"] == ["fmu"]
    assert [Path(p).name for p in data["written"]] == ["ff_avgA_bdm2.fmu"]
    assert (tmp_path / "ff_avgA_bdm2.fmu").read_bytes() == fmus["ff_avgA_bdm2"][1].read_bytes()
    assert main(["generate", "avgA", "--target", "fmu", "--out", str(tmp_path)]) == 0
    assert "unchanged" in capsys.readouterr().out


def _cli_in(env, tmp_path):
    return subprocess.run(
        [sys.executable, "-m", "ffgen", "generate", "avgA", "--target", "fmu", "--out", "o"],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


def test_no_compiler_exit_2(tmp_path):
    empty = tmp_path / "bin"
    empty.mkdir()
    env = {k: v for k, v in os.environ.items() if k != "CC"}
    env["PATH"] = str(empty)
    res = _cli_in(env, tmp_path)
    assert res.returncode == 2, res.stderr
    assert "C compiler" in res.stderr and len(res.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "o").exists()
    env["CC"] = "no-such-cc"
    res = _cli_in(env, tmp_path)
    assert res.returncode == 2 and "CC='no-such-cc'" in res.stderr
    assert not (tmp_path / "o").exists()


def test_missing_fmpy_and_failing_compiler_are_refused(tool, monkeypatch):
    tool("gcc")
    monkeypatch.setattr(build.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(CodegenError, match="FMPy"):
        fmu.render(fir_design())
    monkeypatch.undo()
    with pytest.raises(CodegenError, match="failed"):
        build.compile_shared({"x.c": "int f(void) { return }\n"}, "x.so")


def test_deterministic_zip_is_order_independent():
    a = build.deterministic_zip({"b.txt": b"2", "a.txt": b"1"})
    b = build.deterministic_zip({"a.txt": b"1", "b.txt": b"2"})
    assert a == b
    with zipfile.ZipFile(io.BytesIO(a)) as archive:
        assert [i.filename for i in archive.infolist()] == ["a.txt", "b.txt"]
        assert archive.read("b.txt") == b"2"
        assert (archive.getinfo("a.txt").external_attr >> 16) & 0o777 == 0o644


# -- write_files with bytes ---------------------------------------------------------------------


def test_write_files_writes_bytes_as_they_are(tmp_path):
    blob = bytes(range(256)) + b"\r\n\x00"
    result = write_files(tmp_path, {"a.bin": blob, "b.txt": "text\n"})
    assert [p.name for p in result.written] == ["a.bin", "b.txt"]
    assert (tmp_path / "a.bin").read_bytes() == blob
    assert (tmp_path / "b.txt").read_bytes() == b"text\n"
    again = write_files(tmp_path, {"a.bin": blob})
    assert again.written == () and [p.name for p in again.unchanged] == ["a.bin"]
    with pytest.raises(CodegenError, match="differs"):
        write_files(tmp_path, {"a.bin": blob[:-1]})
    assert (tmp_path / "a.bin").read_bytes() == blob
    write_files(tmp_path, {"a.bin": b"new"}, force=True)
    assert (tmp_path / "a.bin").read_bytes() == b"new"


def test_bad_samples_are_held_and_counted_in_the_outputs(fmus, tmp_path):
    """docs/safety.md through FMI calls: NaN, +inf, -inf and 1e300 as x_desired give the held
    command, the outputs bad_inputs and status report them, and the later commands are the
    filter on the input with each bad sample replaced by the previous good one."""
    ff, path = fmus["ff_avgA_lp3"]
    folder = fmpy.extract(str(path), str(tmp_path / "bad"))
    md = fmpy.read_model_description(folder)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(
        guid=md.guid,
        unzipDirectory=folder,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName="bad",
    )
    x = list(signal(300))
    bad = {100: math.nan, 150: math.inf, 151: -math.inf, 200: 1e300}
    fed = [bad.get(k, v) for k, v in enumerate(x)]
    substituted = list(x)
    for k in sorted(bad):
        substituted[k] = substituted[k - 1]
    ref = ff.filter(np.array(substituted))
    for k in sorted(bad):
        ref[k] = ref[k - 1]  # the held command
    try:
        slave.instantiate()
        slave.setupExperiment(startTime=0.0)
        slave.enterInitializationMode()
        slave.exitInitializationMode()
        got, status = [], []
        for k, xk in enumerate(fed):
            slave.setReal([vr["x_desired"]], [xk])
            slave.doStep(currentCommunicationPoint=k * ff.dt, communicationStepSize=ff.dt)
            u, flags = slave.getReal([vr["u"], vr["status"]])
            got.append(u)
            status.append(int(flags))
        counts = slave.getReal([vr["bad_inputs"], vr["bad_commands"], vr["clips"]])
        slave.terminate()
    finally:
        slave.freeInstance()
    assert np.all(np.isfinite(got))
    assert np.max(np.abs(np.array(got) - ref)) <= 1e-12 * np.max(np.abs(ref))
    assert [k for k, f in enumerate(status) if f & 1] == sorted(bad)
    assert counts == [float(len(bad)), 0.0, 0.0]
