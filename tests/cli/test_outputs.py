"""Outputs never replace what they should not: an existing file without --force, anything that
is not a regular file (FIFO, symbolic link, folder) even with it, or the command's own input;
each refusal is one line, exit 2, and the target is left as it was."""

import os

import numpy as np
import pytest

from ffgen.cli import main
from ffgen.errors import CodegenError
from ffgen.files.atomic import check_output, write_atomic

MODEL = "1/(1e-6*s^2 + 2e-3*s + 1)"


@pytest.fixture
def reference(tmp_path):
    t = np.arange(2000) / 1000.0
    x = 1e-3 * np.sin(np.pi * t / t[-1]) ** 4 * np.sin(2 * np.pi * 3 * t)
    path = tmp_path / "ref.csv"
    np.savetxt(path, x)
    return path


def _command(reference, out):
    return main(["command", str(reference), "--model", MODEL, "--fs", "1000", "--out", str(out)])


def _one_line_refusal(capsys, match):
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and match in err, err


def test_command_refuses_an_existing_file_without_force(reference, tmp_path, capsys):
    out = tmp_path / "cmd.csv"
    out.write_text("keep me\n")
    assert _command(reference, out) == 2
    _one_line_refusal(capsys, "exists; use --force")
    assert out.read_text() == "keep me\n"
    args = ["command", str(reference), "--model", MODEL, "--fs", "1000", "--out", str(out)]
    assert main([*args, "--force"]) == 0
    assert out.read_text() != "keep me\n"


def test_command_never_replaces_its_own_input(reference, capsys):
    before = reference.read_bytes()
    args = ["command", str(reference), "--model", MODEL, "--fs", "1000", "--out", str(reference)]
    assert main([*args, "--force"]) == 2
    _one_line_refusal(capsys, "is an input of this command")
    assert reference.read_bytes() == before


@pytest.mark.parametrize("kind", ["fifo", "symlink", "folder"])
def test_nothing_but_a_regular_file_is_replaced(kind, reference, tmp_path, capsys):
    target = tmp_path / "cmd.csv"
    if kind == "fifo":
        os.mkfifo(target)
    elif kind == "symlink":
        (tmp_path / "elsewhere.csv").write_text("other\n")
        target.symlink_to(tmp_path / "elsewhere.csv")
    else:
        target.mkdir()
    args = ["command", str(reference), "--model", MODEL, "--fs", "1000", "--out", str(target)]
    assert main([*args, "--force"]) == 2
    _one_line_refusal(capsys, "ffgen replaces only regular files")
    assert os.path.lexists(target)
    if kind == "symlink":
        assert target.is_symlink() and (tmp_path / "elsewhere.csv").read_text() == "other\n"
    # the library writer refuses it too, whatever a caller checked before
    with pytest.raises(CodegenError, match="only regular files"):
        write_atomic(target, b"x")


@pytest.mark.parametrize("option, name", [("--save", "run.csv"), ("--plot", "fig.png")])
def test_track_outputs_need_force(option, name, tmp_path, capsys):
    out = tmp_path / name
    out.write_bytes(b"keep")
    args = ["track", "avgA", "--plant", "avgA", "--blwn", "0-5,0.0001,0.2,0", option, str(out)]
    assert main(args) == 2
    _one_line_refusal(capsys, "exists; use --force")
    assert out.read_bytes() == b"keep"
    assert main([*args, "--force"]) == 0
    assert out.read_bytes() != b"keep"


def test_check_output_accepts_a_new_file_and_refuses_a_missing_folder(tmp_path):
    assert check_output(tmp_path / "new.csv") == tmp_path / "new.csv"
    with pytest.raises(CodegenError, match="does not exist"):
        check_output(tmp_path / "no" / "new.csv")


def test_command_csv_streams_in_blocks_with_the_same_bytes(tmp_path, monkeypatch):
    """The command file is written block by block (bounded memory for a 5e7-sample record),
    byte for byte what one savetxt of the whole table gives."""
    import io
    from types import SimpleNamespace

    from ffgen.cli import command

    monkeypatch.setattr(command, "CSV_BLOCK", 1000)
    n = 2500
    rng = np.random.default_rng(1)
    cmd = SimpleNamespace(
        t=np.arange(n) / 1000.0,
        x=rng.normal(size=n),
        derivatives=rng.normal(size=(2, n)),
        u=rng.normal(size=n),
    )
    chunks = list(command._csv(cmd))
    assert len(chunks) == 1 + 3  # the header, then ceil(2500 / 1000) blocks
    whole = io.StringIO()
    whole.write("t_s,x_m,dx1,dx2,u\n")
    np.savetxt(
        whole, np.column_stack([cmd.t, cmd.x, *cmd.derivatives, cmd.u]), delimiter=",", fmt="%.17g"
    )
    write_atomic(tmp_path / "c.csv", iter(chunks))
    assert (tmp_path / "c.csv").read_text() == whole.getvalue()
