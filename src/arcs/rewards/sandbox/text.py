"""Text that came from generated code, made inert before it is shown anywhere.

An exception's message (or any other string) that reward code produced may hold line breaks,
terminal escapes, right-to-left marks, fullwidth or combining letters, or a copy of the tool's own
output (``success against ... 1.000``).  :func:`quote` turns it into data: one delimited ASCII
string, length-capped, with every non-ASCII and control character escaped, that never starts a
line of its own.  Every message of the sandbox that repeats such text quotes it with this.
"""

from __future__ import annotations

from typing import Any


def _text(value: Any) -> str:
    try:
        return value if isinstance(value, str) else str(value)
    except BaseException:  # noqa: BLE001 - a hostile __str__
        return "?"


def quote(value: Any, limit: int = 200) -> str:
    """``value`` as a quoted, escaped, one-line ASCII string of at most about ``limit`` characters."""
    s = _text(value)
    cut = len(s) > limit
    s = s[:limit]
    out = s.encode("unicode_escape").decode("ascii").replace('"', '\\"')
    if len(out) > 2 * limit:  # escapes widen the text: cap what is shown, not just what was read
        out, cut = out[:2 * limit], True
    return '"' + out + ('..."' if cut else '"')
