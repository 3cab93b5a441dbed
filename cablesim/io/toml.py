"""TOML text from plain data: the one writer of robot files (:func:`cablesim.io.robot_file.dump`)
and of the CASPR importer's files, so that every file cablesim writes reads back to the
same values (``tomllib.loads(toml_text(d)) == d``)."""

from __future__ import annotations

import re
from typing import Any

from cablesim import checks


def toml_text(data: dict) -> str:
    """TOML for a dict of what :func:`tomllib.loads` gives (strings, numbers, booleans,
    lists, tables); ``tomllib.loads(toml_text(d)) == d``. Tables of the top level become
    [sections], lists of tables [[sections]], deeper tables inline tables."""
    lines = [f"{toml_key(k)} = {_value(v)}" for k, v in data.items() if not _section(v)]
    for key, value in data.items():
        if isinstance(value, dict):
            lines += ["", f"[{toml_key(key)}]"] + [f"{toml_key(k)} = {_value(v)}" for k, v in value.items()]
    for key, value in data.items():
        if _section(value) and isinstance(value, list):
            for table in value:
                lines += ["", f"[[{toml_key(key)}]]"]
                lines += [f"{toml_key(k)} = {_value(v)}" for k, v in table.items()]
    return "\n".join(lines) + "\n"


def _section(value: Any) -> bool:
    """Whether a top-level value is written as [table] or [[array of tables]]."""
    return isinstance(value, dict) or (isinstance(value, list) and bool(value)
                                       and all(isinstance(v, dict) for v in value))


def _value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value)  # shortest round trip; inf, -inf and nan are TOML too
    if isinstance(value, str):
        return _string(value)
    if isinstance(value, list):
        return "[" + ", ".join(_value(v) for v in value) + "]"
    if isinstance(value, dict):
        pairs = ", ".join(f"{toml_key(k)} = {_value(v)}" for k, v in value.items())
        return "{ " + pairs + " }" if value else "{}"
    raise TypeError(f"no TOML for {type(value).__name__} {checks.short(value)}")


def _string(text: str) -> str:
    """A TOML basic string; control characters escaped as TOML requires."""
    escaped = []
    for char in text:
        if char in '"\\':
            escaped.append("\\" + char)
        elif ord(char) < 0x20 or ord(char) == 0x7F:
            escaped.append(f"\\u{ord(char):04x}")
        else:
            escaped.append(char)
    return '"' + "".join(escaped) + '"'


_BARE_KEY = re.compile(r"[A-Za-z0-9_-]+")


def toml_key(key: str) -> str:
    return key if _BARE_KEY.fullmatch(key) else _string(key)
