"""Support of the command-line robustness tests: running ``auvtrack`` in-process
(``auvtrack.cli.main(argv)``) or in a subprocess, and the checks every error must pass
(the documented exit status, exactly one line on stderr, no traceback), and the checks of
an output directory (only complete files, no temporary files)."""

from __future__ import annotations

import contextlib
import io
import os
import zlib
from pathlib import Path
from typing import Callable, List, Sequence, Tuple

from auvtrack.cli import main

#: Exit statuses a command may end with (docs/cli.md#errors-and-exit-status).
OK, FAILURE, USAGE, INTERNAL, INTERRUPTED = 0, 1, 2, 3, 130


def run_in_process(argv: Sequence[str]) -> Tuple[int, str, str]:
    """(status, stdout, stderr) of ``auvtrack.cli.main(argv)``."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main([str(a) for a in argv])
    return status, out.getvalue(), err.getvalue()


def child_env() -> dict:
    env = dict(os.environ)
    for name in ("DISPLAY", "WAYLAND_DISPLAY", "MPLBACKEND", "AUVTRACK_DEBUG"):
        env.pop(name, None)
    return env


def error_lines(stderr: str) -> List[str]:
    """The lines of stderr that are not one-line warnings."""
    return [line for line in stderr.splitlines() if line.strip() and ": warning: " not in line]


def assert_one_line_error(status: int, stderr: str, expected: Sequence[int], argv=(),
                          fragments: Sequence[str] = ()) -> str:
    """The status is one of ``expected``; when it is not 0, stderr holds exactly one
    error line (``auvtrack ...: error: ...`` or ``...: interrupted``), no traceback, and
    the line contains every fragment. Returns that line ('' for status 0)."""
    assert status in expected, (list(argv), status, stderr[-2000:])
    assert "Traceback" not in stderr, (list(argv), stderr[-2000:])
    lines = error_lines(stderr)
    if status == OK:
        assert not lines, (list(argv), stderr)
        return ""
    assert len(lines) == 1, (list(argv), stderr)
    assert lines[0].startswith("auvtrack"), (list(argv), lines)
    for fragment in fragments:
        assert fragment in lines[0], (list(argv), fragment, lines[0])
    return lines[0]


def png_is_complete(path: Path) -> bool:
    """A PNG whose every chunk is whole, with a valid CRC, ending with IEND."""
    data = path.read_bytes()
    if data[:8] != b"\x89PNG\r\n\x1a\n":
        return False
    pos = 8
    while pos + 12 <= len(data):
        length = int.from_bytes(data[pos:pos + 4], "big")
        kind = data[pos + 4:pos + 8]
        end = pos + 12 + length
        if end > len(data):
            return False
        crc = int.from_bytes(data[end - 4:end], "big")
        if zlib.crc32(data[pos + 4:end - 4]) != crc:
            return False
        if kind == b"IEND":
            return end == len(data)
        pos = end
    return False


def leftovers(directory: Path) -> List[str]:
    """Temporary (hidden) files in ``directory``."""
    return sorted(p.name for p in directory.iterdir() if p.name.startswith("."))


def check_interrupted_directory(out: Path, files: Sequence[str], csv_name: str,
                                check_csv: Callable[[Path], None], report_name: str,
                                stale: str, report_is_whole: Callable[[str], bool]) -> List[str]:
    """The output directory of an interrupted command is consistent: no temporary file,
    only names of its full set ``files``, every PNG complete, the CSV (when there)
    passing ``check_csv``, and the report, the marker of a complete set (written last),
    only together with the full set, never the ``stale`` one of an earlier run, and
    whole (``report_is_whole(text)``). Returns the sorted names."""
    assert leftovers(out) == [], f"temporary files left: {leftovers(out)}"
    names = sorted(p.name for p in out.iterdir())
    assert set(names) <= set(files), names
    for name in names:
        if name.endswith(".png"):
            assert png_is_complete(out / name), f"{name}: truncated PNG"
    if csv_name in names:
        check_csv(out / csv_name)
    if report_name in names:
        text = (out / report_name).read_text(encoding="utf-8")
        assert text != stale, f"the stale {report_name} survived a partial run"
        assert names == sorted(files), names
        assert report_is_whole(text), text[-500:]
    return names
