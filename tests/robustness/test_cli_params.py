"""``--params FILE.toml`` with bad contents: every problem is a usage error (exit status
2) on one line naming the file (and the table and key), never a traceback. The files are
written by the test; the commands run in-process (``auvtrack.cli.main``)."""

from __future__ import annotations

import os

import pytest
from cli_robustness import OK, USAGE, assert_one_line_error, run_in_process

from auvtrack.cli.options import PARAMS_FILE_LIMIT

HUGE = "1" + "0" * 400


def _check(path, *fragments, commands=("simulate", "reference")):
    for command in commands:
        argv = [command, "--params", str(path), "--t-end", "1"]
        status, out, err = run_in_process(argv)
        line = assert_one_line_error(status, err, [USAGE], argv, [str(path), *fragments])
        assert out == ""
    return line


@pytest.mark.parametrize("text, fragments", [
    # numbers out of the double range or not finite
    (f"[vehicle]\nm11 = {HUGE}\n", ["[vehicle]", "m11", "finite"]),
    (f"[vehicle]\nm11 = -{HUGE}\n", ["[vehicle]", "m11", "finite"]),
    (f"[plant]\nm22 = {HUGE}.0\n", ["[plant]", "m22", "finite"]),
    ("[vehicle]\nXu = 1e400\n", ["Xu", "finite"]),
    ("[vehicle]\nXu = inf\n", ["Xu", "finite"]),
    ("[vehicle]\nXu = -inf\n", ["Xu", "finite"]),
    ("[vehicle]\nXu = nan\n", ["Xu", "finite"]),
    # wrong types
    ('[vehicle]\nm11 = "215"\n', ["m11", "finite number"]),
    ("[vehicle]\nm11 = true\n", ["m11", "finite number"]),
    ("[vehicle]\nm11 = [215.0]\n", ["m11", "finite number"]),
    ("[vehicle]\nm11 = {value = 215.0}\n", ["m11", "finite number"]),
    ("[vehicle.m11]\nvalue = 215.0\n", ["m11", "finite number"]),
    ("[vehicle]\nm11 = 1979-05-27\n", ["m11", "finite number"]),
    ("vehicle = 5\n", ["[vehicle]", "table"]),
    ("plant = [1, 2]\n", ["[plant]", "table"]),
    # unknown names
    ("[vehicle]\nmass = 200.0\n", ["[vehicle]", "mass", "unknown"]),
    ('[vehicle]\n"m11\\nm22" = 200.0\n', ["[vehicle]", "unknown"]),
    ("[boat]\nm11 = 200.0\n", ["boat", "unknown"]),
    ("m11 = 200.0\n", ["m11", "unknown"]),
    # not TOML
    ("[vehicle\nm11 = 1\n", ["invalid TOML"]),
    ("[vehicle]\nm11 = 1\nm11 = 2\n", ["invalid TOML"]),
    ("[vehicle]\nm11 = 0x\n", ["invalid TOML"]),
    ("[vehicle]\nm11 = " + "9" * 5000 + "\n", ["invalid TOML"]),  # beyond int()'s limit
    ("a = " + "[" * 5000 + "]" * 5000 + "\n", []),  # nesting: invalid TOML or unknown
    ("\0\n", ["invalid TOML"]),
])
def test_bad_contents(tmp_path, text, fragments):
    path = tmp_path / "bad.toml"
    path.write_text(text, encoding="utf-8")
    _check(path, *fragments)


def test_not_utf8_names_the_file_and_the_byte(tmp_path):
    for raw in (b"[vehicle]\nm11 = 215.0 # \xff\n", b"\xfe\xff[vehicle]\n", b"\xc3(\n"):
        path = tmp_path / "latin1.toml"
        path.write_bytes(raw)
        _check(path, "UTF-8", "0x")


def test_missing_file_directory_and_too_large(tmp_path):
    _check(tmp_path / "missing.toml", "no such file")
    _check(tmp_path, "directory")
    big = tmp_path / "big.toml"
    big.write_bytes(b"# " + b"x" * PARAMS_FILE_LIMIT + b"\n")
    _check(big, "larger than")


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="file permissions do not stop root (or apply off POSIX)")
def test_unreadable_file(tmp_path):
    path = tmp_path / "secret.toml"
    path.write_text("[vehicle]\nm11 = 215.0\n")
    path.chmod(0)
    try:
        _check(path, "cannot read")
    finally:
        path.chmod(0o600)


@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="needs /dev/zero")
def test_endless_file_is_bounded():
    _check("/dev/zero", "larger than", commands=("reference",))


def test_good_file_still_works(tmp_path):
    # the reader accepts what it documents: ints and floats, both tables, both forms
    path = tmp_path / "ok.toml"
    path.write_text("[vehicle]\nm = 200\nIz = 55.0\nXuu = 110\n[plant]\nm22 = 308.0\n")
    status, out, err = run_in_process(["simulate", "--params", str(path), "--t-end", "1",
                                       "-q"])
    assert_one_line_error(status, err, [OK])
    status, out, err = run_in_process(["reference", "--params", str(path), "--t-end", "1"])
    assert_one_line_error(status, err, [OK])
    assert out.splitlines()[0].startswith("t,") and len(out.splitlines()) == 12
