"""Every numeric option, ``NAME=VALUE`` option and file name of every ``auvtrack``
command, given hostile values: ``nan``, ``inf``, ``1e400``, 400-digit integers, zero,
negative numbers, empty strings, text. The options are found by walking the parser, so
an option added later is covered without touching this file.

A non-finite or non-numeric value, and a value <= 0 for an option that must be > 0, is
a usage error: exit status 2, one line on stderr naming the option, no traceback, and
nothing run. A finite value runs the command (with a short horizon) and ends with 0 or a
one-line error (status 1 or 2), never a traceback, a hang or an internal error.
The commands run in-process through ``auvtrack.cli.main(argv)``.
"""

from __future__ import annotations

import argparse
from typing import Dict, List, Tuple

import pytest
from cli_robustness import FAILURE, OK, USAGE, assert_one_line_error, run_in_process

from auvtrack.cli import build_parser
from auvtrack.cli.options import PARAM_NAMES, RIGID_BODY_NAMES
from auvtrack.cli.values import FINITE, POSITIVE, file_name

NON_FINITE = ["nan", "-nan", "NaN", "inf", "-inf", "Infinity", "1e400", "-1e400",
              "1" + "0" * 400, "-" + "9" * 400]
NOT_A_NUMBER = ["", " ", "abc", "1,5", "0x10", "1e", "--"]
NOT_POSITIVE = ["0", "-0", "-0.0", "-1", "1e-400", "-1e-300", "-" + "1" * 30]
FINITE_EXTREMES = ["-1", "0", "1e-300", "1e308", "-1e308", str(2**64), "-" + str(2**64)]
ASSIGNMENTS = {"--param": PARAM_NAMES + RIGID_BODY_NAMES,
               "--plant-param": PARAM_NAMES + RIGID_BODY_NAMES,
               "--set": ("m11", "x_e0")}


def _subparsers(parser: argparse.ArgumentParser, prefix: Tuple[str, ...] = ()):
    """(command words, parser) of every command that runs something."""
    found = False
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sub in action.choices.items():
                found = True
                yield from _subparsers(sub, prefix + (name,))
    if not found:
        yield prefix, parser


COMMANDS = dict(_subparsers(build_parser()))


def _base(command: Tuple[str, ...], option: str) -> List[str]:
    """Arguments that make ``command`` valid and short apart from ``option``."""
    base = list(command)
    if command == ("fmu", "check"):
        base.append("AUVPlant")
        if option != "--stop-time":
            base += ["--stop-time", "0.5"]
    if command == ("fmu", "export"):
        base.append("AUVPlant")
    if command == ("campaign",):
        base += ["study.toml"] + (["--out", "study"] if option != "--out" else [])
    if command[0] in ("simulate", "reference"):
        base += {"--amplitude": ["--path", "figure-eight"], "--start": ["--path", "line"],
                 "--heading": ["--path", "line"], "--speed": ["--path", "line"],
                 "--initial-velocity": ["--initial-error", "0", "0", "0"]}.get(option, [])
        if option not in ("--t-end", "--dt"):
            base += ["--t-end", "1"]
    return base


def _numeric_options() -> Dict[str, Tuple[Tuple[str, ...], str, object, int]]:
    """id -> (command, option, kind, number of values) of every numeric option."""
    out = {}
    for command, parser in COMMANDS.items():
        for action in parser._actions:
            if action.type in (FINITE, POSITIVE) and action.option_strings:
                option = max(action.option_strings, key=len)
                n = action.nargs if isinstance(action.nargs, int) else 1
                out[f"{' '.join(command)} {option}"] = (command, option, action.type, n)
    return out


NUMERIC = _numeric_options()


def test_the_walk_finds_every_numeric_option():
    # the parser walk must see the options this suite is about (else it tests nothing)
    names = {key for key in NUMERIC}
    for expected in ("simulate --radius", "simulate --kp", "simulate --t-end",
                     "simulate --initial-state", "reference --dt", "reference --u-R0",
                     "fmu check --stop-time"):
        assert expected in names, expected
    assert all(kind in (FINITE, POSITIVE) for _, _, kind, _ in NUMERIC.values())
    assert {c[0] for c in COMMANDS} == {"paper", "simulate", "reference", "fmu", "compare",
                                        "campaign"}


@pytest.mark.parametrize("key", sorted(NUMERIC))
def test_non_finite_and_non_numeric_values_are_usage_errors(key):
    command, option, kind, n = NUMERIC[key]
    bad = NON_FINITE + NOT_A_NUMBER + (NOT_POSITIVE if kind is POSITIVE else [])
    for value in bad:
        values = ["1"] * (n - 1) + [value]
        argv = _base(command, option) + [option, *values]
        status, out, err = run_in_process(argv)
        assert_one_line_error(status, err, [USAGE], argv, [option])
        assert out == "", argv  # nothing ran
        if n == 1 and value:
            argv = _base(command, option) + [f"{option}={value}"]
            status, out, err = run_in_process(argv)
            assert_one_line_error(status, err, [USAGE], argv, [option])


@pytest.mark.parametrize("option", sorted(ASSIGNMENTS))
def test_assignments_with_bad_numbers_are_usage_errors(option):
    command = ("fmu", "check") if option == "--set" else ("simulate",)
    for name in ASSIGNMENTS[option]:
        for value in NON_FINITE + NOT_A_NUMBER:
            argv = _base(command, option) + [option, f"{name}={value}"]
            status, out, err = run_in_process(argv)
            assert_one_line_error(status, err, [USAGE], argv, [option, name])
            assert out == "", argv
    for item in ("", "=", "=1", "m11", " =2"):
        argv = _base(command, option) + [option, item]
        status, _, err = run_in_process(argv)
        assert_one_line_error(status, err, [USAGE], argv, [option])


def test_initial_velocity_numbers_are_checked():
    for values in (["nan", "0", "0"], ["0", "inf", "0"], ["0", "0", "1e400"], ["a", "b", "c"]):
        argv = ["simulate", "--t-end", "1", "--initial-error", "0", "0", "0",
                "--initial-velocity", *values]
        status, _, err = run_in_process(argv)
        assert_one_line_error(status, err, [USAGE], argv, ["--initial-velocity"])


def test_empty_file_names_are_usage_errors():
    found = 0
    for command, parser in COMMANDS.items():
        for action in parser._actions:
            if action.type is not file_name:
                continue
            found += 1
            base = _base(command, "")
            if action.option_strings:
                argv = base + [action.option_strings[-1], ""]
                name = action.option_strings[-1]
            else:  # the positional FILE / NAME: replace the one _base added
                argv = list(command) + [""]
                name = action.metavar
            status, out, err = run_in_process(argv)
            assert_one_line_error(status, err, [USAGE], argv, [name, "empty"])
    assert found >= 7  # --params (2), --out (3), --plot, -o, FILE, NAME


@pytest.mark.parametrize("key", sorted(k for k in NUMERIC if not k.startswith("fmu")))
def test_finite_extremes_run_or_fail_cleanly(key, tmp_path, monkeypatch):
    # Finite values the option's type accepts: the library runs or rejects them; either
    # way a clean end (0, or a one-line error with status 1 or 2), never a traceback.
    monkeypatch.chdir(tmp_path)
    command, option, kind, n = NUMERIC[key]
    values = FINITE_EXTREMES if kind is FINITE else [v for v in FINITE_EXTREMES
                                                   if not v.startswith("-") and v != "0"]
    for value in values:
        if option == "--dt" and value == "1e-300":
            continue  # 1e300 samples: the grid check of the library (tested there)
        argv = _base(command, option) + [option, *([value] * n)]
        if option in ("--t-end", "--dt"):
            argv += ["--t-end", "1"] if option == "--dt" else ["--dt", "0.5"]
        status, _, err = run_in_process(argv)
        assert_one_line_error(status, err, [OK, FAILURE, USAGE], argv)


def test_fmu_check_stop_time_is_bounded():
    # a stop time that would take the check forever is refused at once (it used to hang)
    for value in ("1e300", str(2**64), "1e7"):
        argv = ["fmu", "check", "AUVPlant", "--stop-time", value]
        status, out, err = run_in_process(argv)
        assert_one_line_error(status, err, [USAGE], argv, ["stop_time", "steps"])
        assert out == ""


def test_random_option_combinations():
    # hypothesis: several hostile or extreme values at once, on simulate and reference
    from hypothesis import given, settings
    from hypothesis import strategies as st

    keys = sorted(k for k in NUMERIC if k.split()[0] in ("simulate", "reference"))
    hostile = NON_FINITE + NOT_A_NUMBER
    pool = hostile + NOT_POSITIVE + ["1", "0.5", "2", "1e-9"]

    @settings(derandomize=True, max_examples=60, deadline=None, database=None)
    @given(st.sampled_from(["simulate", "reference"]),
           st.lists(st.tuples(st.sampled_from(keys), st.sampled_from(pool)), min_size=1,
                    max_size=3))
    def check(command, choices):
        argv = [command, "--t-end", "1", "--dt", "0.5"]
        bad = False
        for key, value in choices:
            cmd, option, kind, n = NUMERIC[key]
            if cmd[0] != command or option in ("--t-end", "--dt"):
                continue
            if option == "--lookahead" and value == "1e-9":
                value = "0.5"
            argv += [option, *(["1"] * (n - 1)), value]
            bad |= value in hostile or (kind is POSITIVE and value in NOT_POSITIVE)
        status, _, err = run_in_process(argv)
        assert_one_line_error(status, err, [USAGE] if bad else [OK, FAILURE, USAGE], argv)

    check()


def test_every_option_with_a_hostile_token_is_a_usage_error():
    # every option that takes a value, numeric or not (choices, names, lists), given
    # '--' (which argparse before 3.13 drops from '--opt=--', storing an unchecked []),
    # an empty string and 'nan' where no number is meant
    checked = 0
    for command, parser in COMMANDS.items():
        for action in parser._actions:
            if not action.option_strings or action.nargs == 0:
                continue
            option = max(action.option_strings, key=len)
            tokens = ["--"]
            if action.choices:
                tokens += ["", "nan", "-1"]
            for token in tokens:
                argv = _base(command, option) + [f"{option}={token}"]
                status, out, err = run_in_process(argv)
                assert_one_line_error(status, err, [USAGE], argv, [option.split("=")[0]])
                assert out == "", argv
                checked += 1
    assert checked > 40
