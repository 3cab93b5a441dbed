"""TOML text from plain data, with comments: the one writer of the files cablesim writes
for people to read and edit (robot files of :func:`cablesim.io.robot_file.dump` and of the
CASPR importer), so that each reads back to the same values
(``tomllib.loads(toml_text(d)) == d`` with every :class:`Commented` unwrapped).

Top-level tables become [sections], lists of tables [[sections]], deeper tables inline
tables; sections follow the top-level keys, tables before lists of tables, each after a
blank line. A value wrapped in :class:`Commented` carries a comment on its line (a
table's on its [header] line) and comment lines above it; a :class:`Comment` at the top
level stands alone where a table would be (a table left out, and why). Comment lines are
checked: none can end early or hide a character that would start a TOML line.
"""

from __future__ import annotations

import re
import textwrap
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

from cablesim import checks

COMMENT_WIDTH = 90  # characters of a wrapped comment line, "# " included
COMMENT_COLUMN = 37  # where a comment after a value starts (or two spaces after the value)


@dataclass(frozen=True)
class Commented:
    """A value (a key's, a table's, a list of tables' entry) with ``comment`` on its line
    and the comment lines ``above`` it."""

    value: Any
    comment: str = ""
    above: tuple[str, ...] = ()


@dataclass(frozen=True)
class Comment:
    """Comment lines standing alone at the top level, where a table would be."""

    lines: tuple[str, ...]


def toml_text(data: dict, header: Iterable[str] = ()) -> str:
    """TOML for a dict of what :func:`tomllib.loads` gives (strings, numbers, booleans,
    lists, tables), any value of which may be :class:`Commented`, after the comment lines
    ``header``."""
    blocks = [[_comment(line) for line in header],
              [line for key, value in data.items() if not _section(value) for line in _entry(key, value)]]
    for key, value in data.items():
        if isinstance(value, Comment):
            blocks.append([_comment(line) for line in value.lines])
        elif isinstance(_bare(value), dict):
            blocks.append(_table(f"[{toml_key(key)}]", value))
    for key, value in data.items():
        if _section(value) and isinstance(_bare(value), list):
            blocks += [_table(f"[[{toml_key(key)}]]", table) for table in _bare(value)]
    return "\n\n".join("\n".join(block) for block in blocks if block) + "\n"


def comment_lines(text: str, indent: str = "") -> list[str]:
    """``text`` wrapped as comment lines of at most :data:`COMMENT_WIDTH` characters, the
    first indented by ``indent``, the others by two spaces more (for ``header``, ``above``)."""
    return textwrap.wrap(text, COMMENT_WIDTH - 2, initial_indent=indent, subsequent_indent=indent + "  ")


def string(text: str) -> str:
    """A TOML basic string of any text: quotes, backslashes and every control, format or
    line-separating character escaped. Also how a foreign string is quoted inside a
    comment: no newline or control character of it can end the comment or start a line."""
    return '"' + "".join(_ESCAPES.get(char) or (_unicode_escape(char) if _unsafe(char) else char)
                         for char in text) + '"'


_ESCAPES = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}


def _unicode_escape(char: str) -> str:
    code = ord(char)
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"  # \u takes exactly 4 digits


def _unsafe(char: str) -> bool:
    category = unicodedata.category(char)
    return category[0] == "C" or category in ("Zl", "Zp")


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else string(key)


def _bare(value: Any) -> Any:
    return value.value if isinstance(value, Commented) else value


def _section(value: Any) -> bool:
    """Whether a top-level value is written as [table], [[array of tables]] or a Comment."""
    value = _bare(value)
    return isinstance(value, dict | Comment) or (isinstance(value, list) and bool(value) and all(
        isinstance(_bare(v), dict) for v in value))


def _table(header: str, table: Any) -> list[str]:
    """A [table] or one [[array of tables]] entry: its header line and its keys."""
    lines = _line(header, table)
    return lines + [line for key, value in _bare(table).items() for line in _entry(key, value)]


def _entry(key: str, value: Any) -> list[str]:
    return _line(f"{toml_key(key)} = {value_text(_bare(value))}", value)


def _line(code: str, value: Any) -> list[str]:
    """``code`` with the comments of ``value`` if it is Commented: the lines above, and
    the one after it on its line."""
    if not isinstance(value, Commented):
        return [code]
    after = f"{code:<{COMMENT_COLUMN - 2}}  {_comment(value.comment)}" if value.comment else code
    return [*(_comment(line) for line in value.above), after]


def _comment(text: str) -> str:
    """A comment line of ``text``; ValueError if ``text`` would end it or hide a character
    (a caller quotes foreign text with :func:`string`)."""
    bad = next((char for char in text if _unsafe(char) and char != "\t"), None)
    if bad is not None:
        raise ValueError(f"a comment cannot hold {_unicode_escape(bad)} (in {checks.short(text)}): "
                         "quote the text with toml.string")
    return f"# {text}".rstrip()


def value_text(value: Any) -> str:
    """A value as TOML writes it after a key (tables inline)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest round trip; inf, -inf and nan are TOML too
    if isinstance(value, str):
        return string(value)
    if isinstance(value, list):
        return "[" + ", ".join(value_text(v) for v in value) + "]"
    if isinstance(value, dict):
        pairs = ", ".join(f"{toml_key(k)} = {value_text(v)}" for k, v in value.items())
        return "{ " + pairs + " }" if value else "{}"
    raise TypeError(f"no TOML for {type(value).__name__} {checks.short(value)}")
