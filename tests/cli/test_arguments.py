"""The command line's argparse types: one comma-pair type for every ``A,B`` option."""

from __future__ import annotations

import argparse

import pytest

from ffgen.cli import build_parser
from ffgen.cli.arguments import comma_list, comma_pair


def test_comma_pair_converts_each_part():
    assert comma_pair(float)(" 0.2, 5") == (0.2, 5.0)
    assert comma_pair(int)("3,2") == (3, 2)


@pytest.mark.parametrize("text", ["1", "1,2,3", "a,b", "1,", ""])
def test_comma_pair_refuses_what_is_not_two_values(text):
    with pytest.raises(argparse.ArgumentTypeError, match="LO,HI"):
        comma_pair(float, "LO,HI")(text)


def test_comma_pair_alone_stands_for_a_pair():
    parse = comma_pair(float, "LOW,HIGH or HIGH", alone=lambda high: (0.0, high))
    assert parse("20") == (0.0, 20.0)
    assert parse("5,20") == (5.0, 20.0)
    with pytest.raises(argparse.ArgumentTypeError):
        parse("1,2,3")


def test_comma_list_keeps_every_value():
    assert comma_list(int)("0,1,2") == (0, 1, 2)
    with pytest.raises(argparse.ArgumentTypeError, match="orders"):
        comma_list(int, "orders")("0,x")


def _parse(argv):
    return build_parser(argv).parse_args(argv)


@pytest.mark.parametrize(
    "argv, dest, expected",
    [
        (["fit", "avgA", "--iir", "2,3"], "iir", (2, 3)),
        (["fit", "avgA", "--taps", "5", "--band", "0,50"], "band", (0.0, 50.0)),
        (["identify", "r.csv", "--fs", "1e3", "--poles", "3", "--band", "1,40"], "band", (1, 40)),
        (
            ["identify", "r.csv", "--fs", "1e3", "--poles", "3", "--columns", "cmd,2"],
            "columns",
            ("cmd", 2),
        ),
        (["rths", "--pi", "2,95"], "pi", (2.0, 95.0)),
        (["rths", "--bounds", "0.2,5"], "bounds", (0.2, 5.0)),
        (["track", "avgA", "--adapt", "0,1,2"], "adapt", (0, 1, 2)),
        (["design", "avgA", "--noise-band", "20"], "band_hz", (0.0, 20.0)),
        (["design", "avgA", "--noise-band", "1,20"], "band_hz", (1.0, 20.0)),
        (["design", "avgA", "--input-noise-rms", "1e-6,2e-5"], "input_noise_rms", (1e-6, 2e-5)),
    ],
)
def test_every_pair_option_parses_to_a_tuple(argv, dest, expected):
    assert getattr(_parse(argv), dest) == expected


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["fit", "avgA", "--iir", "2.5,2"], "NB,NA"),
        (["identify", "r.csv", "--fs", "1e3", "--poles", "3", "--band", "forty"], "LOW,HIGH"),
        (["identify", "r.csv", "--fs", "1e3", "--poles", "3", "--columns", "1,"], "COMMAND"),
        (["rths", "--pi", "2"], "KP,KI"),
        (["design", "avgA", "--noise-band", "1,2,3"], "LOW,HIGH"),
        (["design", "avgA", "--input-noise-rms", "-1"], ">= 0"),
    ],
)
def test_a_bad_pair_is_one_line_and_status_2(argv, needle, capsys):
    with pytest.raises(SystemExit) as exc:
        _parse(argv)
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert needle in err and err.count("\n") == 1
