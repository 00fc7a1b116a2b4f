"""ffgen report (ffgen.report, ffgen.config.report_table, ffgen/cli/report.py): content,
virtual Table 3 values, atomic writing, bad input."""

import re
import sys

import numpy as np
import pytest
from scipy import signal

from ffgen import progress as progress_module
from ffgen.analysis.signals import blwn
from ffgen.cli import main
from ffgen.cli.report import write_design_report  # was in ffgen.config.report_table
from ffgen.config.designfile import load_design_file
from ffgen.derive.plant import Plant
from ffgen.errors import DesignFileError, EvaluationError
from ffgen.progress import progress, show_progress
from ffgen.report import document as rep
from ffgen.report import virtual_table3 as t3

SECONDS = 6.0
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory):
    out = tmp_path_factory.mktemp("r") / "paper"
    result = rep.write_report(None, out, seconds=SECONDS)
    return out, result


def links(md: str):
    return re.findall(r"!\[[^\]]*\]\(([^)]+)\)", md)


def test_report_folder_has_markdown_and_every_linked_png(paper_report):
    out, result = paper_report
    md = (out / "report.md").read_text()
    linked = links(md)
    assert linked, "the report links its plots"
    for name in linked:
        assert (out / name).read_bytes()[:8] == PNG_MAGIC
    pngs = sorted(p.name for p in out.glob("*.png"))
    assert sorted(set(linked)) == pngs  # no orphan plot either
    assert sorted(result["files"]) == sorted(pngs + ["report.md"])
    for heading in ("## Design", "## Frequency domain", "## LQG feedback", "## Virtual Table 3"):
        assert heading in md
    assert "| b[4] (E) |" in md  # coefficient table of the 5-tap BDM


def test_paper_setting_rows_and_conditions(paper_report):
    _, result = paper_report
    rows = {(r["condition"], r["row"]) for r in result["table"]}
    for cond, own in (("pulse", "avgA"), ("0.0A", "0.0A"), ("2.5A", "2.5A")):
        for row in (
            "None",
            f"G_FF,{own} CDM",
            f"G_FF,{own} BDM",
            f"G_FF,{own} fitted FIR5",
            "G_FF,avgA CDM + LQG",
            "G_FF,avgA BDM + LQG",
        ):
            assert (cond, row) in rows
    assert ("0.0A", "G_FF,avgA BDM (mismatched)") in rows


def eq41(r, y):
    return 100 * np.sqrt(np.sum((r - y) ** 2) / np.sum(r**2))


@pytest.mark.parametrize("cond", ["0.0A", "2.5A"])
def test_none_row_is_the_plant_alone(paper_report, cond):
    # Independent: the plant driven by the desired signal through scipy's ZOH model.
    _, result = paper_report
    row = next(r for r in result["table"] if r["condition"] == cond and r["row"] == "None")
    plant = Plant.builtin(cond)
    num, den, _ = signal.cont2discrete((plant.num_float, plant.den_float), 1 / 2000.0, "zoh")
    for band, value in zip(t3.BANDS, row["rms"]):
        r = blwn(band, t3.DEFAULT_RMS_M, SECONDS, t3.DEFAULT_SEED, 2000.0)
        y = signal.lfilter(num.ravel(), den, r)
        assert value == pytest.approx(eq41(r, y), rel=1e-9)


def test_matched_bdm_is_near_the_hold_delay_floor(paper_report):
    # On its own model the BDM leaves mainly the ZOH half-sample delay: same order as the floor.
    _, result = paper_report
    row = next(
        r for r in result["table"] if r["condition"] == "0.0A" and r["row"] == "G_FF,0.0A BDM"
    )
    floor = t3.hold_delay_floor_percent((0.0, 5.0), 2000.0)
    assert 0.5 * floor < row["rms"][0] < 2.0 * floor


def test_lqg_cuts_the_mismatched_error_by_30_percent(paper_report):
    _, result = paper_report
    five = [r for r in result["lqg_ratios"] if r["band"] == [0.0, 5.0]]
    assert {r["condition"] for r in five} == {"pulse", "0.0A", "2.5A"}
    assert all(r["ratio"] < 0.7 for r in five)
    assert all(r["ratio"] < 1.0 for r in result["lqg_ratios"])


def test_hold_delay_floor_formula():
    # A half-sample delay applied exactly (FFT phase shift) to BLWN; error RMS in percent.
    fs = 2000.0
    r = blwn((0.0, 15.0), 1e-3, 40.0, seed=4, fs=fs)
    f = np.fft.rfftfreq(len(r), 1 / fs)
    y = np.fft.irfft(np.fft.rfft(r) * np.exp(-1j * np.pi * f / fs), len(r))
    assert t3.hold_delay_floor_percent((0.0, 15.0), fs) == pytest.approx(eq41(r, y), rel=0.05)


# -- design files --------------------------------------------------------------------------
def design_file(tmp_path, report_table: str):
    path = tmp_path / "d.toml"
    path.write_text('name = "mine"\nfs = 2000.0\n[plant]\nmodel = "avgA"\n' + report_table)
    return load_design_file(path)


def test_design_file_report_table(tmp_path):
    spec = design_file(
        tmp_path,
        '[report]\nplants = ["2.5A", "0.0A"]\nseconds = 3.0\n'
        "fit = false\nlqg = {process_noise = 1e-2}\n",
    )
    result = write_design_report(spec, tmp_path / "out")
    conds = [r["condition"] for r in result["table"]]
    assert conds[0] == "pulse" and set(conds) == {"pulse", "2.5A", "0.0A"}
    assert not any("fitted" in r["row"] for r in result["table"])
    md = (tmp_path / "out" / "report.md").read_text()
    assert "process_noise = 0.01" in md and "3 s" in md


@pytest.mark.parametrize(
    "table, match",
    [
        ("[report]\nbogus = 1\n", "unknown key"),
        ('[report]\nplants = ["2.5A", "0.0A"]\npulse_hz = 1500.0\n', "Nyquist"),
        ('[report]\nplants = ["2.5A"]\npulse = true\n', "two plants"),
        ('[report]\nplants = ["nosuchmodel"]\n', "plants"),
        ("[report]\nseconds = -1.0\n", "seconds"),
        ("[report]\nlqg = {q = 0.0}\n", "q"),
        ("[report]\nlqg = {gain = 1.0}\n", "lqg"),
    ],
)
def test_bad_report_tables(tmp_path, table, match):
    # the strict loader refuses unknown keys on reading; the rest the report checks
    with pytest.raises(DesignFileError, match=match):
        write_design_report(design_file(tmp_path, table), tmp_path / "out")
    assert not (tmp_path / "out").exists()


# -- atomic writing -------------------------------------------------------------------------
def quick_spec(tmp_path):
    return design_file(tmp_path, "[report]\nseconds = 2.0\nfit = false\n")


def test_refuses_non_empty_folder_without_force(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "keep.txt").write_text("mine")
    with pytest.raises(EvaluationError, match="--force"):
        write_design_report(quick_spec(tmp_path), out)
    assert [p.name for p in out.iterdir()] == ["keep.txt"]
    write_design_report(quick_spec(tmp_path), out, force=True)
    assert not (out / "keep.txt").exists() and (out / "report.md").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.toml", "out"]  # no temporaries


def test_empty_existing_folder_is_fine(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    write_design_report(quick_spec(tmp_path), out)
    assert (out / "report.md").is_file()


def test_out_is_a_file(tmp_path):
    (tmp_path / "f").write_text("x")
    with pytest.raises(EvaluationError, match="not a folder"):
        write_design_report(quick_spec(tmp_path), tmp_path / "f")


def test_failure_midway_leaves_nothing(tmp_path, monkeypatch):
    def boom(*args, **kwargs):
        raise EvaluationError("simulated failure")

    monkeypatch.setattr(rep, "_explanations", boom)
    with pytest.raises(EvaluationError, match="simulated"):
        write_design_report(quick_spec(tmp_path), tmp_path / "out")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.toml"]


def test_failure_with_force_keeps_the_old_report(tmp_path, monkeypatch):
    out = tmp_path / "out"
    out.mkdir()
    (out / "old.md").write_text("old")
    monkeypatch.setattr(
        rep, "_explanations", lambda *a: (_ for _ in ()).throw(EvaluationError("simulated failure"))
    )
    with pytest.raises(EvaluationError):
        write_design_report(quick_spec(tmp_path), out, force=True)
    assert [p.name for p in out.iterdir()] == ["old.md"]


# -- CLI ------------------------------------------------------------------------------------
def test_cli_report(tmp_path, capsys):
    path = tmp_path / "d.toml"
    path.write_text('[plant]\nmodel = "avgA"\n[report]\nplants = ["2.5A"]\nfit = false\n')
    assert main(["report", str(path), "--out", str(tmp_path / "o"), "--seconds", "2"]) == 0
    assert "report written" in capsys.readouterr().out
    assert main(["report", str(path), "--out", str(tmp_path / "o"), "--seconds", "2"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("ffgen: error:") and err.count("\n") == 1


@pytest.mark.parametrize(
    "argv",
    [
        ["report", "missing.toml", "--out", "o"],
        ["report", "s^2+", "--out", "o"],
        ["report", "--out", "o", "--seconds", "-3"],
    ],
)
def test_cli_bad_input(tmp_path, monkeypatch, capsys, argv):
    monkeypatch.chdir(tmp_path)
    try:
        status = main(argv)
    except SystemExit as exc:  # argparse rejects bad option values itself
        status = exc.code
    assert status == 2
    assert capsys.readouterr().err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


# -- work limits, figure options, progress -----------------------------------------------------
@pytest.mark.parametrize(
    "seconds, match", [("1e9", "more than the 5e+07 samples"), ("20000", "lower --seconds")]
)
def test_cli_runaway_report_is_refused_at_once(tmp_path, monkeypatch, capsys, seconds, match):
    from ffgen.report import virtual_table3

    monkeypatch.chdir(tmp_path)
    # refused before any simulation or noise record is made (no time bound: bench/ times)
    for name in ("simulate_tracking", "blwn"):
        monkeypatch.setattr(virtual_table3, name, lambda *a, **k: pytest.fail("work started"))
    assert main(["report", "--out", "o", "--seconds", seconds]) == 2
    err = capsys.readouterr().err
    assert match in err and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []


def test_report_work_counts_every_simulation():
    conditions = t3.paper_conditions()
    model = Plant.builtin("avgA")
    settings = t3.TableSettings(seconds=1.0)
    table = t3.virtual_table3(conditions, model, settings)
    assert t3.simulations(conditions, model, settings) >= 2 * len(table.rows)


def test_report_figures_in_svg_bode_style(tmp_path):
    path = tmp_path / "d.toml"
    path.write_text(
        '[plant]\nmodel = "avgA"\n[report]\nplants = ["2.5A", "0.0A"]\n'
        "fit = false\nnoise_std = 1e-6\n"
    )
    out = tmp_path / "o"
    assert (
        main(
            [
                "report",
                str(path),
                "--out",
                str(out),
                "--seconds",
                "2",
                "--plot-format",
                "svg",
                "--plot-style",
                "bode",
                "--dpi",
                "80",
            ]
        )
        == 0
    )
    md = (out / "report.md").read_text()
    linked = links(md)
    assert linked and all(name.endswith(".svg") for name in linked)
    assert sorted(linked) == sorted(p.name for p in out.glob("*.svg"))
    assert not list(out.glob("*.png"))
    for name in linked:
        assert (out / name).read_bytes()[:5] == b"<?xml"
    assert "µm RMS noise" in md and " um " not in md


def test_bad_plot_options_write_nothing(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["report", "--out", "o", "--seconds", "2", "--dpi", "0"]) == 2
    assert "dpi" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


def test_show_progress_only_on_a_terminal_and_not_for_json():
    class Stream:
        def __init__(self, tty):
            self.tty = tty

        def isatty(self):
            return self.tty

    assert show_progress("text", Stream(True))
    assert not show_progress("json", Stream(True))
    assert not show_progress("text", Stream(False))
    assert not show_progress("text", object())  # no isatty at all
    assert list(progress(range(3), 3, "x", enabled=False)) == [0, 1, 2]


@pytest.mark.parametrize("fmt", ["text", "json"])
def test_cli_report_bar_on_a_terminal_only(tmp_path, monkeypatch, capsys, fmt):
    monkeypatch.setattr(progress_module, "DELAY_S", 0.0)  # draw at once, however short
    monkeypatch.setattr(sys.stderr, "isatty", lambda: True, raising=False)
    path = tmp_path / "d.toml"
    path.write_text('[plant]\nmodel = "avgA"\n[report]\nplants = ["2.5A"]\nfit = false\n')
    assert (
        main(["report", str(path), "--out", str(tmp_path / "o"), "--seconds", "2", "--format", fmt])
        == 0
    )
    err = capsys.readouterr().err
    assert ("virtual Table 3" in err) == (fmt == "text")
    if fmt == "json":
        assert err == ""
