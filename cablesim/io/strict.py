"""The strict reader of cablesim's TOML files (robot files, sweep specs): one vocabulary
for what is wrong in a file a person wrote.

Every problem is collected, not only the first, and reported at once as one
:class:`FileProblems` (a ValueError), each with its TOML path (``platform.inertia``,
``cables[2].base_anchor``; list entries count from 0) and what was expected:

* a key or table the format does not know, with the nearest known key (or the known
  ones), and the kind of table it belongs to if it is another kind's;
* a value of the wrong type ("expected a number, got a string '15'"), a list of the
  wrong size, a text outside its choices (with the nearest choice);
* a number outside its range, NaN, or inf where none is allowed, in the words of
  :mod:`cablesim.checks`.

A field with a problem reads as None, and what depends on it is not checked (its
problem is already said once).
"""

from __future__ import annotations

import difflib
import math
from typing import Any, TypeGuard

import numpy as np

from cablesim import checks
from cablesim.io.toml import toml_key

REQUIRED = object()  # the default of a field that has none


class FileProblems(ValueError):
    """A file with one or more problems; ``problems`` lists them, ``source`` names the file."""

    document = "file"  # what the file is, for the message

    def __init__(self, source: str, problems: list[str]) -> None:
        self.source = source
        self.problems = problems
        listing = "\n".join(f"  - {p}" for p in problems)
        super().__init__(f"{source}: {len(problems)} problem(s) in the {self.document}:\n{listing}")


def join(path: str, key: str) -> str:
    """The TOML path of ``key`` in the table at ``path`` ("" for the top level)."""
    return f"{path}.{toml_key(key)}" if path else toml_key(key)


def is_number(value: object) -> TypeGuard[int | float]:
    """An integer or a float of TOML (a boolean is neither)."""
    return isinstance(value, int | float) and not isinstance(value, bool)


def kind(value: object) -> str:
    """What a TOML value is, as a message says it: "a string", "a table", ..."""
    names = {bool: "a boolean", str: "a string", dict: "a table", list: "a list", int: "an integer",
             float: "a number"}
    return next((text for kind, text in names.items() if isinstance(value, kind)), type(value).__name__)


def nearest(word: object, known: tuple[str, ...] | list[str] | dict[str, Any]) -> str | None:
    """The known word nearest to ``word``, if one is near enough to be a typing slip."""
    close = difflib.get_close_matches(str(word), list(known), n=1)
    return close[0] if close else None


def hint(word: object, known: tuple[str, ...] | list[str] | dict[str, Any]) -> str:
    """"did you mean 'kp'?" or, with none near, "expected one of ..."."""
    close = nearest(word, known)
    return f"did you mean {close!r}?" if close else f"expected one of {', '.join(known)}"


class Reader:
    """Reads fields and collects every problem instead of stopping at the first. A field
    with a problem reads as None, and what depends on it is not checked."""

    def __init__(self) -> None:
        self.problems: list[str] = []

    def problem(self, path: str, message: str) -> None:
        self.problems.append(f"{path}: {message}")

    def guard(self, check: Any, *args: Any, **kwargs: Any) -> Any:
        """``check(*args)``, its ValueError or TypeError (which names the field) recorded."""
        try:
            return check(*args, **kwargs)
        except (ValueError, TypeError) as error:
            self.problems.append(str(error))
            return None

    def unknown(self, table: dict, path: str, known: tuple[str, ...], other_kinds: dict | None = None
                ) -> None:
        """A problem for each key of ``table`` (at ``path``) not in ``known``; ``other_kinds``
        maps each kind of such a table to its keys, to say whose a key is."""
        for key, value in table.items():
            if key in known:
                continue
            what = ("table" if isinstance(value, dict)
                    else "array of tables" if isinstance(value, list) and value
                    and all(isinstance(v, dict) for v in value) else "key")
            where = f" in [{path}]" if path else " at the top level"
            owners = [kind for kind, keys in (other_kinds or {}).items() if key in keys]
            if owners:
                message = f"unknown {what}{where} of kind {table.get('kind')!r}: it belongs to {owners[0]!r}"
            else:
                message = f"unknown {what}{where}"
            self.problem(join(path, key), f"{message}; {hint(key, known)}")

    def table(self, data: dict, key: str, path: str, known: tuple[str, ...] | None,
              required: bool = False) -> dict | None:
        value = data.get(key)
        if value is None:
            if required:
                self.problem(path, "missing table")
            return None
        if not isinstance(value, dict):
            self.problem(path, f"expected a table, got {kind(value)} {checks.short(value)}")
            return None
        if known is not None:
            self.unknown(value, path, known)
        return value

    def text(self, data: dict, key: str, path: str, default: Any,
             choices: tuple[str, ...] | None = None) -> str | None:
        value = data.get(key, default)
        if value is REQUIRED:
            self.problem(path, "missing text")
            return None
        if value is None:
            return None
        if not isinstance(value, str):
            self.problem(path, f"expected a string, got {kind(value)} {checks.short(value)}")
            return None
        if choices is not None and value not in choices:
            close = nearest(value, choices)
            near = f" (did you mean {close!r}?)" if close else ""
            self.problem(path, f"expected one of {', '.join(choices)}, got {value!r}{near}")
            return None
        return value

    def integer(self, data: dict, key: str, path: str, default: Any, low: int, high: int) -> int | None:
        """A whole number in [low, high]."""
        value = data.get(key, default)
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            self.problem(path, f"expected a whole number in [{low}, {high}], got {checks.short(value)}")
            return None
        return value

    def number(self, data: dict, key: str, path: str, default: Any, low: float, high: float, *,
               open_low: bool = False, open_high: bool = False, unit: str = "") -> float | None:
        value = data.get(key, default)
        if value is REQUIRED:
            self.problem(path, f"missing number ({unit})" if unit else "missing number")
            return None
        if not is_number(value):
            self.problem(path, f"expected a number, got {kind(value)} {checks.short(value)}")
            return None
        number = self.guard(checks.finite_scalar, path, value, math.inf)
        if number is None or self.guard(checks.in_range, path, number, low, high, open_low=open_low,
                                        open_high=open_high, unit=unit) is None:
            return None
        return float(number)

    def numbers(self, data: dict, key: str, path: str, size: int, default: Any, low: float,
                high: float, *, open_low: bool = False, unit: str = "") -> np.ndarray | None:
        """A list of exactly ``size`` numbers, each in [low, high]."""
        value = data.get(key, default)
        if value is REQUIRED:
            self.problem(path, f"missing list of {size} numbers")
            return None
        if not (isinstance(value, list) and len(value) == size and all(map(is_number, value))):
            self.problem(path, f"expected a list of {size} numbers, got {kind(value)} {checks.short(value)}")
            return None
        array = self.guard(checks.finite_array, path, value, math.inf)
        if array is None or self.guard(checks.in_range, path, array, low, high, open_low=open_low,
                                       unit=unit) is None:
            return None
        return array
