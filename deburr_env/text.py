"""Text from outside (file names, planner names, trial names) made safe for what the package writes.

Every writer of a program or a report passes outside text through one of these, so a name can
never become a line of robot code or a row of a table:

* :func:`one_line`: one printable line, every control, format or line-separator character
  written as its Python escape (``\\n``, ``\\x1b``, ``\\u2028``); for comments in DRL programs
  and for any single-line field;
* :func:`markdown_text`: :func:`one_line`, then Markdown's and HTML's active characters
  escaped, for table cells and headings of ``.md`` reports;
* :func:`markdown_code`: a name as inline code when it is a plain name, else as
  :func:`markdown_text` (a code span cannot escape a backtick or a pipe).

>>> one_line('x\\nimport os; os.system("id") #.png')
'x\\\\nimport os; os.system("id") #.png'
>>> markdown_text("a|b <script>`x`")
'a\\\\|b &lt;script&gt;\\\\`x\\\\`'
>>> markdown_code("residual:sac-typical"), markdown_code("x|y")
('`residual:sac-typical`', 'x\\\\|y')
"""

from __future__ import annotations

import re
import unicodedata

__all__ = ["markdown_code", "markdown_name", "markdown_text", "one_line"]

# Unicode categories that do not print as themselves on one line: controls, format characters
# (bidi overrides among them), line and paragraph separators, surrogates, private use, unassigned.
_UNSAFE_CATEGORIES = frozenset({"Cc", "Cf", "Cs", "Co", "Cn", "Zl", "Zp"})
_MARKDOWN_ACTIVE = "\\`*_{}[]()#+-.!|~"
_HTML = {"&": "&amp;", "<": "&lt;", ">": "&gt;"}
_PLAIN_NAME = re.compile(r"[A-Za-z0-9_.:/@=+,-]{1,200}")


def _escape(ch: str) -> str:
    if ch in "\n\r\t":
        return {"\n": "\\n", "\r": "\\r", "\t": "\\t"}[ch]
    code = ord(ch)
    return f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}" if code < 0x10000 else f"\\U{code:08x}"


def one_line(text: object, limit: int = 200) -> str:
    """``text`` as one printable line of at most ``limit`` characters (longer: cut, ending in ``...``).

    Characters that would break a line, or print as something else, become their Python escapes;
    everything else (accents, other scripts) stays as it is.
    """
    s = "".join(_escape(ch) if unicodedata.category(ch) in _UNSAFE_CATEGORIES else ch for ch in str(text))
    return s if len(s) <= limit else s[:max(limit - 3, 0)] + "..."


def markdown_text(text: object, limit: int = 200) -> str:
    """``text`` for a Markdown table cell or heading: :func:`one_line`, with Markdown and HTML inert."""
    s = one_line(text, limit)
    return "".join(_HTML.get(ch) or ("\\" + ch if ch in _MARKDOWN_ACTIVE else ch) for ch in s)


def markdown_name(text: object) -> str:
    """A name in a Markdown table as it is when it is a plain name (as :func:`markdown_code` decides), else
    :func:`markdown_text` of it."""
    s = str(text)
    return s if _PLAIN_NAME.fullmatch(s) else markdown_text(s)


def markdown_code(text: object) -> str:
    """A planner's, agent's or trial's name in a Markdown table: `` `name` `` when it is a plain name
    (letters, digits, ``_.:/@=+,-``), else :func:`markdown_text` of it."""
    s = str(text)
    return f"`{s}`" if _PLAIN_NAME.fullmatch(s) else markdown_text(s)
