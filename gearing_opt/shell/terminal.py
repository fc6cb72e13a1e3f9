"""What the shell prints: one line per message, control characters escaped, long values shortened.

Every message the command line writes (stderr and the per-file lines on stdout) goes through
:func:`printable`. A problem file can hold any text (``"\\u001b[2J"`` clears a terminal) and any size
of value (a 600-deep table is 200 KB when echoed); the validation layer quotes values already, and
this is the last step before a terminal sees them.
"""

from __future__ import annotations

import unicodedata

__all__ = ["printable", "MAX_MESSAGE_CHARS"]

#: longest message printed whole [characters]; longer ones keep their head and tail
MAX_MESSAGE_CHARS = 600
_TAIL_CHARS = 200


def _escape(ch: str) -> str:
    code = ord(ch)
    if code < 0x100:
        return f"\\x{code:02x}"
    if code < 0x10000:
        return f"\\u{code:04x}"
    return f"\\U{code:08x}"


def printable(text: str, limit: int = MAX_MESSAGE_CHARS) -> str:
    """``text`` as one safe line: control and format characters (C0, DEL, C1, bidi overrides, line and
    paragraph separators, tabs and newlines) are written as ``\\xNN`` / ``\\uNNNN`` escapes, and a line
    longer than ``limit`` characters keeps its first part and its last 200 characters (where a
    message says what to do) around ``... (N characters left out) ...``.
    """
    out = []
    for ch in text:
        if ch == " " or (ch.isprintable() and unicodedata.category(ch) not in ("Cf", "Zl", "Zp")):
            out.append(ch)
        else:
            out.append(_escape(ch))
    line = "".join(out)
    if len(line) <= limit:
        return line
    head = max(limit - _TAIL_CHARS - 40, 40)
    cut = len(line) - head - _TAIL_CHARS
    return f"{line[:head]} ... ({cut} characters left out) ... {line[-_TAIL_CHARS:]}"
