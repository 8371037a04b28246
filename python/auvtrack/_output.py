"""Every file auvtrack writes (CSV, figures, the paper report, exported FMUs) goes
through :func:`output_file`: the content is written to a temporary file in the target's
directory and renamed over the target (``os.replace``, atomic on POSIX and Windows) only
once it is complete. An exception or a Ctrl-C while writing removes the temporary file
and leaves the target as it was: a reader sees either the old file or the complete new
one, never a truncated file, and no temporary file is left behind.

The temporary file is ``.<name>.<random>.tmp`` next to the target (a hidden name, so a
directory listing during a write shows the old set). It is created with the permissions
an ordinary ``open(path, "w")`` would give the target (0666 less the umask). A symbolic
link is followed (the file it points to is replaced, the link stays); a target that
exists and is not a regular file (``/dev/stdout``, ``/dev/null``, a pipe) is written in
place, since it cannot be replaced.
"""

from __future__ import annotations

import contextlib
import os
import secrets
import stat
from typing import IO, Any, Iterator, Union

PathLike = Union[str, "os.PathLike[str]"]

#: The suffix of the temporary files (tests look for leftovers with it).
TEMPORARY_SUFFIX = ".tmp"


def temporary_name(target: str) -> str:
    """A fresh temporary file name in the directory of ``target``."""
    directory, name = os.path.split(target)
    return os.path.join(directory, f".{name}.{secrets.token_hex(6)}{TEMPORARY_SUFFIX}")


def _remove(path: str) -> None:
    """Remove ``path`` if it exists; a second Ctrl-C cannot stop the removal."""
    while True:
        try:
            os.unlink(path)
            return
        except KeyboardInterrupt:  # finish the clean-up first; the first interrupt propagates
            continue
        except OSError:
            return


@contextlib.contextmanager
def output_file(target: PathLike, mode: str = "w", **open_kwargs: Any) -> Iterator[IO[Any]]:
    """``with output_file(path, "w", encoding="utf-8") as fh: ...`` writes ``path``
    atomically: ``fh`` is a temporary file next to ``path``, renamed to ``path`` when the
    block ends normally and removed when it raises (the exception propagates). ``mode``
    is ``"w"`` (text; ``open_kwargs`` as for :func:`open`) or ``"wb"``. Raises OSError
    when the temporary file cannot be created or renamed (e.g. ``path`` is a directory)."""
    if mode not in ("w", "wb"):
        raise ValueError(f"mode: must be 'w' or 'wb' (got {mode!r})")
    target = os.fspath(target)
    try:
        regular = stat.S_ISREG(os.stat(target).st_mode)  # follows symbolic links
    except FileNotFoundError:
        regular = True
    if not regular:
        # A device, a pipe or a terminal (/dev/stdout, /dev/null): it cannot be replaced
        # (and must not be); written in place. A directory fails here with OSError.
        with open(target, mode, **open_kwargs) as fh:
            yield fh
        return
    target = os.path.realpath(target)  # a symbolic link: replace the file it points to
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_BINARY", 0)
    tmp = temporary_name(target)  # 48 random bits: O_EXCL never meets an existing name
    try:
        with open(os.open(tmp, flags, 0o666), mode, **open_kwargs) as fh:
            yield fh
        os.replace(tmp, target)
    except BaseException:
        _remove(tmp)
        raise
