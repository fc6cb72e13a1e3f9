"""Reading an input file (a problem file, a lift table, a stiffness or calibration CSV): bounded and safe.

One reader for every loader (docs/contract.md, "Limits"): only a regular file is read (``os.stat`` before
``open``, and the open file checked again), never a device, FIFO, socket or a path under ``/proc``, ``/sys``
or ``/dev``; at most :data:`MAX_TABLE_BYTES` (:data:`MAX_PROBLEM_BYTES` for a problem file); UTF-8 text (a
byte-order mark allowed). A fault is an :class:`InputFileError` whose message is one phrase saying what is
wrong and what to do, without the file's name (the caller names the file and the key) and never a line of
the file: :func:`header_words` says what a CSV's first line is while quoting at most column names.
"""

from __future__ import annotations

import errno
import os
import re
import stat
from collections.abc import Sequence
from pathlib import Path

__all__ = ["InputFileError", "read_bytes", "read_text", "header_words", "MAX_TABLE_BYTES", "MAX_PROBLEM_BYTES"]

#: the largest input table (lift table, stiffness CSV, calibration CSV) [bytes]: a 100 x 100 x 100 lift grid
#: of 5 columns is about 30 MB of text at full precision and far more than a spline needs; the shipped table is
#: 33 kB
MAX_TABLE_BYTES = 10_000_000
#: the largest problem file [bytes] (the shipped ones are 2-6 kB)
MAX_PROBLEM_BYTES = 1_000_000
_SPECIAL = ("/proc", "/sys", "/dev")
_KINDS = ((stat.S_ISDIR, "a folder"), (stat.S_ISCHR, "a character device"), (stat.S_ISBLK, "a block device"),
          (stat.S_ISFIFO, "a FIFO (named pipe)"), (stat.S_ISSOCK, "a socket"))
_OS_HINTS = {
    "ENAMETOOLONG": "the path or one of its names is too long for the file system; use a shorter path",
    "ELOOP": "a symbolic link on the path points back to itself (a loop); fix or remove the link",
    "ENOENT": "no such file; check the path",
    "EACCES": "permission denied; make the file readable",
    "EISDIR": "it is a folder; name a file",
    "ENOTDIR": "a component of the path is not a folder; check the path",
}
#: a column name a message may quote (a file whose first line is anything else is not shown at all)
_COLUMN = re.compile(r"[A-Za-z_][A-Za-z0-9_.()/ -]{0,39}")


class InputFileError(ValueError):
    """An input file that cannot be read safely; ``str(exc)`` is one phrase without the file's name."""


def os_reason(exc: BaseException) -> str:
    """One phrase for an operating-system error on a path (or a NUL byte, or a link loop) and what to do."""
    if isinstance(exc, ValueError):  # 'embedded null byte'
        return "the path contains a NUL byte; remove it"
    if isinstance(exc, RuntimeError):  # Path.resolve on a symbolic-link loop (Python < 3.13)
        return _OS_HINTS["ELOOP"]
    if isinstance(exc, OSError):
        hint = _OS_HINTS.get(errno.errorcode.get(exc.errno or -1, ""))
        reason = exc.strerror or str(exc)
        return f"{reason}: {hint}" if hint else reason
    return str(exc)


def _kind(mode: int) -> str | None:
    """Why a file of this mode is not read (None: a regular file)."""
    if stat.S_ISREG(mode):
        return None
    what = next((why for test, why in _KINDS if test(mode)), "not a regular file")
    return f"it is {what}, not a regular file; name a file"


def read_bytes(path: str | Path, limit: int = MAX_TABLE_BYTES) -> bytes:
    """The bytes of a regular file of at most ``limit`` bytes; :class:`InputFileError` otherwise."""
    try:
        text = os.fspath(path)
        if "\0" in str(text):
            raise ValueError("embedded null byte")
        real = os.path.realpath(text)
        if any(real == d or real.startswith(d + "/") for d in _SPECIAL):
            raise InputFileError(f"under /{real.split('/')[1]}: system files, devices and process data are not "
                                 "input files; name a regular file")
        why = _kind(os.stat(text).st_mode)
        if why is not None:
            raise InputFileError(why)
        fd = os.open(text, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_NOCTTY", 0))
    except (OSError, ValueError, RuntimeError) as exc:
        if isinstance(exc, InputFileError):
            raise
        raise InputFileError(f"cannot read the file ({os_reason(exc)})") from None
    try:
        st = os.fstat(fd)
        why = _kind(st.st_mode)  # the file opened is the file checked (no swap between stat and open)
        if why is not None:
            raise InputFileError(why)
        if st.st_size > limit:
            raise InputFileError(f"{st.st_size} bytes, larger than the {limit} bytes an input file may have")
        chunks, size = [], 0
        while size <= limit:
            chunk = os.read(fd, min(1 << 20, limit + 1 - size))
            if not chunk:
                break
            chunks.append(chunk)
            size += len(chunk)
        if size > limit:
            raise InputFileError(f"more than the {limit} bytes an input file may have")
        return b"".join(chunks)
    except OSError as exc:
        raise InputFileError(f"cannot read the file ({os_reason(exc)})") from None
    finally:
        os.close(fd)


def read_text(path: str | Path, limit: int = MAX_TABLE_BYTES) -> str:
    """:func:`read_bytes` decoded as UTF-8 (a leading byte-order mark dropped)."""
    try:
        return read_bytes(path, limit).decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"not UTF-8 text (byte {exc.start + 1} is not valid UTF-8); save it as UTF-8 CSV"
                             ) from None


def header_words(cells: Sequence[str]) -> str:
    """What a CSV file's first line is, for a message: its column names when every cell looks like one,
    else a phrase that quotes nothing (the file may be anything, such as a password list)."""
    names = [c.strip() for c in cells]
    if names and len(names) <= 30 and all(_COLUMN.fullmatch(c) for c in names):
        return "has columns " + ", ".join(names)
    return "its first line is not a header of column names"
