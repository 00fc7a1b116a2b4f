"""Controller kinds of the benchmark loop (ffgen.rths.kinds): one registry, one name grammar for
the command line and the Python API, a new kind added by one class and one registry line, the
glue from templates/rths/, and Monte Carlo workers started once per run."""

import json
import math
import os
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest

from ffgen import rths
from ffgen.backends.templating import template_root
from ffgen.cli import main
from ffgen.errors import RTHSError
from ffgen.rths import executors, runs
from ffgen.rths.benchmark import make_setup
from ffgen.rths.external import external_feedforward
from ffgen.rths.kinds import KINDS, kind_class
from ffgen.rths.kinds.feedforward import Feedforward
from ffgen.rths.names import parse_name

STEPS_PER_UNIT = 2.0**18
FULL_SCALE = 3.8


@pytest.fixture(scope="module")
def short_motion():
    """The first 7 s of El Centro (5 s at rest, then the start of the strong motion)."""
    full = rths.load_motion("elcentro")
    keep = full.t <= 7.0
    return rths.GroundMotion(full.t[keep], full.ag[keep], name="elcentro-7s")


# -- the grammar -------------------------------------------------------------------------------


@pytest.mark.parametrize(
    "text, kind, argument, feedback",
    [
        ("sample", "sample", None, None),
        (" Ideal ", "ideal", None, None),
        ("bdm2+lqg", "feedforward", "bdm2", "lqg"),
        ("avgA + pi", "feedforward", "avgA", "pi"),
        ("1/(s+1)", "feedforward", "1/(s+1)", None),
        ("1/(s+1)+pi", "feedforward", "1/(s+1)", "pi"),
        ("C:/designs/d.toml", "feedforward", "C:/designs/d.toml", None),
        ("adaptive:avgA", "adaptive", "avgA", None),
        ("Adaptive : 2.5A", "adaptive", "2.5A", None),
        ("auto+pi", "auto", None, "pi"),
        ("feedforward:cdm", "feedforward", "cdm", None),
    ],
)
def test_names_parse_by_one_grammar(text, kind, argument, feedback):
    name = parse_name(text)
    assert (name.kind, name.argument, name.feedback) == (kind, argument, feedback)
    assert name.text == text.strip()


@pytest.mark.parametrize(
    "text, words",
    [
        ("", "unknown controller"),
        ("+pi", "nothing before"),
        ("adaptive:", "after the colon"),
        ("sample+pi", "sample takes no feedback"),
        ("ideal+lqg", "ideal takes no feedback"),
        ("adaptive+pi", "adaptive takes no feedback"),
        ("sample:3", "sample takes no argument"),
        ("auto:x", "auto takes no argument"),
    ],
)
def test_bad_names_are_one_typed_line_in_api_and_cli(text, words, capsys):
    with pytest.raises(RTHSError, match=words) as info:
        rths.controller(text)
    assert "\n" not in str(info.value)
    status = main(["rths", "--controller", text]) if text else 2
    err = capsys.readouterr().err
    assert status == 2
    if text:
        assert err.count("\n") == 1 and words in err, err


def test_default_feedback_applies_to_kinds_that_take_one():
    """``feedback=`` (``--feedback``) adds to feedforwards, not to the sample controller; the
    suffix wins over it; the label says what was added."""
    plain, with_pi = rths.controller("bdm1", "pi"), rths.controller("bdm1+lqg", "pi")
    assert (plain.label, plain.feedback) == ("bdm1+pi", "pi")
    assert (with_pi.label, with_pi.feedback) == ("bdm1+lqg", "lqg")
    assert rths.controller("sample", "pi") == rths.sample()
    with pytest.raises(RTHSError, match="unknown feedback"):
        rths.controller("bdm1", "pd")


def test_cli_and_api_give_the_same_controllers(short_motion, tmp_path, capsys, tool):
    tool("gcc")
    names = ["sample", "avgA+lqg", "avgA", "ideal"]
    api = rths.evaluate(names, motion=short_motion, feedback="pi")
    motion = tmp_path / "m.npy"
    np.save(motion, np.vstack([short_motion.t, short_motion.ag]))
    status = main(
        ["rths", "--compare", ",".join(names), "--feedback", "pi"]
        + ["--motion", str(motion), "--format", "json"]
    )
    cli = json.loads(capsys.readouterr().out)["controllers"]
    assert status == 0
    assert [c["controller"] for c in cli] == ["sample", "avgA+lqg", "avgA+pi", "ideal"]
    for a, c in zip(api.controllers, cli):
        assert (a["controller"], a["structure"]) == (c["controller"], c["structure"])
        assert a["nominal"]["J"] == c["nominal"]["J"]


# -- a new kind: one class and one registry line -------------------------------------------------


@dataclass(frozen=True)
class Gain(Feedforward):
    """A toy kind ``gain:K``: u = DA(K AD(y)), on the feedforward glue."""

    kind: ClassVar[str] = "gain"

    @classmethod
    def accepts(cls, obj):
        return False

    @classmethod
    def from_name(cls, name, options):
        if name.argument is None:
            raise RTHSError(f"controller {name.text!r}: gain needs gain:K")
        feedback = name.feedback or options.feedback
        ff = external_feedforward([float(name.argument)], name="gain")
        return cls.create(ff, feedback, label=name.label(feedback), pi_gains=options.pi_gains)


def _quantize(v):
    """The benchmark's 18-bit rounding, written out: round half away from zero."""
    return math.copysign(math.floor(abs(v) * STEPS_PER_UNIT + 0.5) / STEPS_PER_UNIT, v)


def _clip(v):
    return min(max(v, -FULL_SCALE), FULL_SCALE)


@pytest.mark.parametrize("code", ["python", "c"])
def test_a_toy_kind_needs_one_class_and_one_registry_line(code, short_motion, monkeypatch, tool):
    if code == "c":
        tool("gcc")
    monkeypatch.setitem(KINDS, "gain", Gain)
    ctrl = rths.controller("Gain:0.99")
    assert isinstance(ctrl, Gain) and ctrl.label == "Gain:0.99" and kind_class("gain") is Gain
    result = rths.evaluate([ctrl], motion=short_motion, code=code)
    entry = result.controllers[0]
    assert (entry["code"], entry["structure"]) == (code, "ff")
    # u_k = DA(0.99 AD(y_k)) from the recorded desired displacement, independently
    trace = result.traces["Gain:0.99"]
    y = trace["y"][:, trace["floor"]]
    want = [_clip(_quantize(0.99 * _quantize(_clip(v)))) for v in y]
    assert np.array_equal(trace["u"], want)
    with pytest.raises(RTHSError, match="gain needs gain:K"):
        rths.controller("gain")


def test_a_toy_kind_on_the_command_line(short_motion, tmp_path, monkeypatch, capsys):
    monkeypatch.setitem(KINDS, "gain", Gain)
    motion = tmp_path / "m.npy"
    np.save(motion, np.vstack([short_motion.t, short_motion.ag]))
    argv = ["rths", "--controller", "gain:0.99+pi", "--motion", str(motion), "--format", "json"]
    assert main([*argv, "--code", "python"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert (data["controller"], data["structure"]) == ("gain:0.99+pi", "ff+pi")


# -- the glue templates --------------------------------------------------------------------------


def test_every_kind_has_its_glue_template():
    folder = template_root() / "rths"
    for name in KINDS:
        cls = kind_class(name)
        assert cls.kind == name
        assert (folder / f"{cls.glue}.j2").is_file(), name


def test_glue_is_rendered_not_printed_in_python():
    """The C of the glue lives in templates/rths/; glue.py and the kinds hold no C."""
    from pathlib import Path

    package = Path(rths.__file__).parent
    for path in [package / "glue.py", *sorted((package / "kinds").glob("*.py"))]:
        text = path.read_text()
        for c_text in ("rths_ctrl_state", "#include", "return rths_da(", "_init(&s->"):
            assert c_text not in text, (path.name, c_text)


# -- Monte Carlo workers -------------------------------------------------------------------------


def test_monte_carlo_workers_start_once_per_run(short_motion, monkeypatch, tool):
    """Two controllers x 4 perturbed plants on 2 local processes: one pool for the whole
    evaluation, each worker started once (its initializer records its process id)."""
    tool("gcc")
    pools = []

    class Recorded(executors.WorkerPool):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            pools.append(self)

    monkeypatch.setattr(executors, "WorkerPool", Recorded)
    kwargs = dict(motion=short_motion, perturbed=4, seed=3)
    parallel = rths.evaluate(["sample", "bdm1"], jobs=2, **kwargs)
    assert len(pools) == 1
    pids = pools[0].worker_pids
    assert 1 <= len(pids) <= 2 and len(set(pids)) == len(pids) and os.getpid() not in pids
    serial = rths.evaluate(["sample", "bdm1"], **kwargs)
    assert json.dumps(parallel.to_dict()) == json.dumps(serial.to_dict())


def test_primed_inputs_are_not_recomputed(short_motion, monkeypatch):
    """A worker primed with the parent's reference response does not compute it again."""
    setup = make_setup(motion=short_motion)
    ag, xr = np.arange(5.0), np.ones((4, 3))
    runs.prime_inputs(setup, ag, xr)

    def refuse(*args, **kwargs):
        raise AssertionError("reference response recomputed")

    monkeypatch.setattr(runs, "reference_response", refuse)
    got = runs.shared_inputs(make_setup(motion=short_motion))
    assert got[0] is ag and got[1] is xr
    runs._INPUTS.clear()


def test_local_workers_are_capped_by_cores_and_tasks(monkeypatch):
    """--jobs 10000 starts no more processes than the machine has cores or the run has tasks."""
    from ffgen.rths import executors

    monkeypatch.setattr(executors.os, "cpu_count", lambda: 2)
    assert executors.local_workers(10000) == 2
    assert executors.local_workers(10000, tasks=1) == 1
    assert executors.local_workers(1, tasks=40) == 1
    monkeypatch.setattr(executors.os, "cpu_count", lambda: None)
    assert executors.local_workers(8) == 1


def test_a_compiler_past_the_time_limit_is_killed_with_its_children(monkeypatch, tmp_path):
    """The build runs in its own process group: at the limit the group is killed (a plain
    timeout left the compiler's children running) and the error says what to do."""
    import time

    from ffgen.errors import RTHSError
    from ffgen.rths import native

    monkeypatch.setattr(native, "BUILD_TIMEOUT_S", 1)
    pidfile = tmp_path / "child.pid"
    script = f"sleep 60 & echo $! > {pidfile}; wait"
    with pytest.raises(RTHSError, match="took more than 1 s"):
        native._compile(["sh", "-c", script], tmp_path, "slow")
    child = int(pidfile.read_text())
    time.sleep(0.2)
    try:  # gone, or a zombie waiting for init to reap it: not running either way
        state = open(f"/proc/{child}/stat").read().rsplit(")", 1)[1].split()[0]
    except FileNotFoundError:
        state = "gone"
    assert state in ("gone", "Z", "X"), state
