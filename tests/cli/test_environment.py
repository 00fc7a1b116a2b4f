"""The CLI in a hostile environment: closed pipes, full disks, FIFOs, devices, read-only folders.

Each case is one line on stderr and exit 2 (a quiet exit 0 for a closed pipe), no traceback and
nothing written; the JSON on stdout is whole or absent.
"""

import json
import os
import subprocess
import sys

import pytest

FFGEN = [sys.executable, "-m", "ffgen"]


def run(*args, timeout=60, **kwargs):
    return subprocess.run(
        [*FFGEN, *map(str, args)], capture_output=True, text=True, timeout=timeout, **kwargs
    )


def one_line_error(out, *needles):
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr and out.stderr.count("\n") == 1, out.stderr
    assert out.stderr.startswith("ffgen: error:")
    for needle in needles:
        assert needle in out.stderr


def test_json_with_non_finite_values_is_valid_json():
    # an integrator: the inverse is zero at DC, so the relative errors there are not finite
    out = run("design", "1/(s*(s+10))", "--format", "json")
    assert out.returncode == 0, out.stderr
    data = json.loads(out.stdout)  # strict JSON: NaN would not parse with allow_nan=False
    json.dumps(data, allow_nan=False)
    assert all(v in ("nan", "inf", "-inf") for v in data.get("not_finite", {}).values())
    for place in data.get("not_finite", {}):
        node = data
        for key in place.split("."):
            node = node[key]
        assert node is None


def test_closed_pipe_is_a_quiet_exit():
    ffgen = subprocess.Popen(
        [*FFGEN, "table", "--derivatives", "1-10", "--accuracy", "1-10"],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    ffgen.stdout.read(10)
    ffgen.stdout.close()  # like `| head -c 10`
    assert ffgen.wait(timeout=60) == 0
    assert b"Traceback" not in ffgen.stderr.read()


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full on this system")
def test_stdout_on_a_full_device():
    with open("/dev/full", "w") as full:
        out = subprocess.run(
            [*FFGEN, "design", "avgA"], stdout=full, stderr=subprocess.PIPE, text=True, timeout=60
        )
    one_line_error(out, "No space left")


def test_design_file_that_is_a_fifo_does_not_hang(tmp_path):
    fifo = tmp_path / "d.toml"
    os.mkfifo(fifo)
    one_line_error(run("design", fifo, timeout=30), "not a regular file")


def test_plant_file_on_dev_zero_is_refused_unread(tmp_path):
    (tmp_path / "d.toml").write_text('[plant]\nfile = "/dev/zero"\n')
    one_line_error(run("design", tmp_path / "d.toml", timeout=30), "not a regular file")


def test_binary_design_file(tmp_path):
    (tmp_path / "d.toml").write_bytes(bytes(range(256)))
    one_line_error(run("design", tmp_path / "d.toml"), "not UTF-8")


def test_permission_denied_while_writing(tmp_path, monkeypatch, capsys):
    """As root every folder is writable, so the refusal of the OS is simulated where it comes."""
    import tempfile

    from ffgen.cli import main

    def denied(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(tempfile, "mkstemp", denied)
    assert main(["generate", "avgA", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Permission denied" in err
    assert not (tmp_path / "out").exists()  # the folder it created is gone again


def test_identify_does_not_overwrite_without_force(tmp_path):
    import numpy as np

    from ffgen import Plant
    from ffgen.analysis.signals import blwn
    from ffgen.analysis.simulate import simulate_tracking

    x = blwn((0, 40), 1e-3, 20.0, seed=2, fs=2000.0)
    run_ = simulate_tracking(None, Plant.builtin("avgA"), x, 2000.0)
    np.save(tmp_path / "r.npy", np.column_stack([run_.command, run_.measured]))
    existing = tmp_path / "p.toml"
    existing.write_text("# mine\n")
    out = run("identify", tmp_path / "r.npy", "--fs", 2000, "--poles", 3, "--plant-out", existing)
    one_line_error(out, "exists", "--force")
    assert existing.read_text() == "# mine\n"
    out = run(
        "identify",
        tmp_path / "r.npy",
        "--fs",
        2000,
        "--poles",
        3,
        "--plant-out",
        existing,
        "--force",
    )
    assert out.returncode == 0, out.stderr
    assert "[plant]" in existing.read_text()
