"""How an ``auvtrack`` command ends when something goes wrong (run in-process through
``auvtrack.cli.main``): the documented exit status (0, 1 runtime failure, 2 usage, 3
internal error, 130 interrupted), one line on stderr, no traceback unless
AUVTRACK_DEBUG=1; and the one writer of every output file (``auvtrack._output``): a
failed or interrupted write leaves the old file, or none, and no temporary file."""

from __future__ import annotations

import contextlib
import errno
import io
import os
import stat

import pytest

import auvtrack.cli.reference as reference_command
from auvtrack import _output, plot, tables
from auvtrack import fmu as at_fmu
from auvtrack.cli import main


def run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def one_line(err):
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def failing_command(monkeypatch, exc):
    def run_(args):
        raise exc

    monkeypatch.setattr(reference_command, "run", run_)


@pytest.mark.parametrize("exc, status, fragment", [
    (MemoryError("std::bad_alloc"), 1, "out of memory (std::bad_alloc)"),
    (MemoryError(), 1, "out of memory"),
    (PermissionError(errno.EACCES, "Permission denied", "x.csv"), 1,
     "x.csv: Permission denied"),
    (OSError(errno.ENOSPC, "No space left on device"), 1, "No space left on device"),
    (RuntimeError("solver"), 1, "RuntimeError: solver"),
    (ImportError("no matplotlib"), 1, "ImportError: no matplotlib"),
    (ValueError("dt: must be > 0\nsecond line"), 2, "dt: must be > 0 | second line"),
    (KeyboardInterrupt(), 130, "auvtrack reference: interrupted"),
    (TypeError("oops"), 3, "internal error: TypeError: oops"),
    (AttributeError(), 3, "internal error: AttributeError"),
])
def test_exceptions_map_to_documented_status(monkeypatch, exc, status, fragment):
    monkeypatch.delenv("AUVTRACK_DEBUG", raising=False)
    failing_command(monkeypatch, exc)
    got, out, err = run(["reference", "--t-end", "1"])
    assert got == status, err
    line = one_line(err)
    assert line.startswith("auvtrack reference:") and fragment in line, line
    if status == 3:
        assert "AUVTRACK_DEBUG=1" in line


def test_debug_variable_adds_the_traceback(monkeypatch):
    monkeypatch.setenv("AUVTRACK_DEBUG", "1")
    failing_command(monkeypatch, TypeError("oops"))
    status, _, err = run(["reference", "--t-end", "1"])
    assert status == 3
    assert "Traceback" in err and err.strip().splitlines()[-1].endswith("shows the traceback)")


def test_swallowed_interrupt_is_not_success(monkeypatch):
    # a KeyboardInterrupt Python could not propagate (reported as unraisable, as from a
    # __del__ or a gc callback): the command ends normally but the status is 130
    import sys

    def run_(args):
        class Doomed:
            def __del__(self):
                raise KeyboardInterrupt

        Doomed()
        print("done")
        return 0

    monkeypatch.setattr(reference_command, "run", run_)
    hook = sys.unraisablehook
    status, out, err = run(["reference"])
    assert sys.unraisablehook is hook  # restored
    assert out == "done\n"
    assert status == 130 and one_line(err) == "auvtrack reference: interrupted"


def test_sigint_handler_is_restored_after_a_command(monkeypatch):
    import signal

    before = signal.getsignal(signal.SIGINT)
    status, _, _ = run(["reference", "--t-end", "1", "--dt", "1"])
    assert status == 0 and signal.getsignal(signal.SIGINT) is before


def test_unwritable_outputs(tmp_path):
    # a directory in the way, a missing parent under a file, a full disk
    (tmp_path / "dir.csv").mkdir()
    status, _, err = run(["reference", "--t-end", "1", "--out", tmp_path / "dir.csv"])
    assert status == 1 and "cannot write" in one_line(err)
    (tmp_path / "file").write_text("")
    status, _, err = run(["simulate", "--t-end", "1", "--plot", tmp_path / "file" / "x.png"])
    assert status == 1 and "x.png" in one_line(err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.csv", "file"]
    if os.path.exists("/dev/full") and stat.S_ISCHR(os.stat("/dev/full").st_mode):
        status, _, err = run(["reference", "--t-end", "1", "--out", "/dev/full"])
        assert status == 1 and "No space left on device" in one_line(err)
        assert stat.S_ISCHR(os.stat("/dev/full").st_mode)  # written in place, not replaced


@pytest.mark.skipif(os.name != "posix" or os.geteuid() == 0,
                    reason="file permissions do not stop root (or apply off POSIX)")
def test_permission_denied(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(stat.S_IRUSR | stat.S_IXUSR)
    try:
        status, _, err = run(["reference", "--t-end", "1", "--out", locked / "r.csv"])
        assert status == 1 and "Permission denied" in one_line(err)
        status, _, err = run(["paper", "--out", locked / "sub"])
        assert status == 1 and "Permission denied" in one_line(err)
    finally:
        locked.chmod(stat.S_IRWXU)


# ------------------------------------------------------------------ the output writer


def _names(directory):
    return sorted(p.name for p in directory.iterdir())


@pytest.mark.parametrize("exc", [RuntimeError("disk"), KeyboardInterrupt()])
def test_failed_write_keeps_the_old_file_and_no_temporary(tmp_path, exc):
    target = tmp_path / "out.csv"
    target.write_text("old\n")
    with pytest.raises(type(exc)):
        with _output.output_file(target, "w") as fh:
            fh.write("new, but only half")
            raise exc
    assert target.read_text() == "old\n" and _names(tmp_path) == ["out.csv"]
    with pytest.raises(type(exc)):
        with _output.output_file(tmp_path / "fresh.csv", "wb") as fh:
            fh.write(b"partial")
            raise exc
    assert _names(tmp_path) == ["out.csv"]


def test_complete_write_replaces_and_keeps_permissions(tmp_path):
    target = tmp_path / "out.csv"
    with _output.output_file(target, "w", encoding="utf-8") as fh:
        fh.write("a\n")
        assert _names(tmp_path)[0].startswith(".out.csv.")  # written under a temporary name
        assert not target.exists()
    assert target.read_text() == "a\n" and _names(tmp_path) == ["out.csv"]
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(target.stat().st_mode) == 0o666 & ~umask


def test_symbolic_link_is_followed(tmp_path):
    real = tmp_path / "real.csv"
    real.write_text("old")
    link = tmp_path / "link.csv"
    link.symlink_to(real)
    with _output.output_file(link, "w") as fh:
        fh.write("new")
    assert link.is_symlink() and real.read_text() == "new"


def test_directory_target_is_an_oserror(tmp_path):
    with pytest.raises(OSError):
        with _output.output_file(tmp_path, "w") as fh:
            fh.write("x")
    assert _names(tmp_path) == []


def test_every_writer_uses_it(tmp_path, monkeypatch):
    # CSV, figures and FMU export: interrupted in the middle, nothing is left behind
    def interrupted_copy(src, dst, *a):
        dst.write(src.read(100))
        raise KeyboardInterrupt

    import shutil

    monkeypatch.setattr(shutil, "copyfileobj", interrupted_copy)
    with pytest.raises(KeyboardInterrupt):
        at_fmu.export("AUVPlant", tmp_path)
    assert _names(tmp_path) == []

    import csv

    real_writer = csv.writer

    def interrupting_writer(fh, **kw):
        writer = real_writer(fh, **kw)

        class Writer:
            rows = 0

            def writerow(self, row):
                Writer.rows += 1
                if Writer.rows == 500:  # half way through the rows
                    raise KeyboardInterrupt
                writer.writerow(row)

        return Writer()

    monkeypatch.setattr(csv, "writer", interrupting_writer)
    with pytest.raises(KeyboardInterrupt):
        tables.write_csv(tmp_path / "t.csv", {"a": [1.0] * 1000})
    monkeypatch.undo()
    assert _names(tmp_path) == []

    import matplotlib.pyplot as plt

    fig = plt.figure()

    def interrupted_print(*a, **k):
        a[0].write(b"\x89PNG partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(fig, "savefig", interrupted_print)
    with pytest.raises(KeyboardInterrupt):
        plot.save(fig, tmp_path / "f.png")
    assert _names(tmp_path) == []
    assert plot.save(plt.figure(), tmp_path / "g") == str(tmp_path / "g.png")
    assert _names(tmp_path) == ["g.png"]


def test_a_warning_is_one_line(monkeypatch):
    import warnings

    def run_(args):
        warnings.warn("overflow encountered\nin multiply", RuntimeWarning, stacklevel=1)
        return 0

    monkeypatch.setattr(reference_command, "run", run_)
    with warnings.catch_warnings():
        warnings.simplefilter("always")
        status, _, err = run(["reference"])
    assert status == 0
    assert err == ("auvtrack reference: warning: RuntimeWarning: overflow encountered | "
                   "in multiply\n")


def test_closed_stdout_is_quiet(tmp_path):
    # 'auvtrack reference | head -1': a broken pipe ends the command without a traceback
    import subprocess
    import sys

    proc = subprocess.Popen([sys.executable, "-m", "auvtrack", "reference", "--t-end", "3000",
                             "--dt", "0.01"], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.readline()
    proc.stdout.close()
    err = proc.stderr.read().decode()
    proc.stderr.close()
    assert proc.wait(timeout=120) == 1
    assert err == "", err
