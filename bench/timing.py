"""The timer and the Markdown table shared by the benchmark sections."""

from __future__ import annotations

import statistics
import time
from collections.abc import Callable, Sequence


def median_seconds(fn: Callable[[], object], *, repeat: int = 7, min_time: float = 0.05) -> float:
    """Median wall time of one call of ``fn()`` (s).

    After one untimed call, like ``timeit.Timer.autorange``: the number of calls per
    repeat grows 1, 2, 5, 10, 20, ... until one repeat takes at least ``min_time`` seconds
    (``min_time=0`` times single calls); then ``repeat`` repeats of that many calls are
    timed and the median per call returned.
    """
    if repeat < 1:
        raise ValueError(f"repeat must be at least 1, got {repeat}")
    if min_time < 0:
        raise ValueError(f"min_time must be ≥ 0, got {min_time}")

    def timed(number: int) -> float:
        start = time.perf_counter()
        for _ in range(number):
            fn()
        return time.perf_counter() - start

    fn()  # the first call may load or compile code (numba, a cache): no sample, and no
    # reason to time single calls
    number, elapsed = 1, timed(1)
    decade = 1
    while elapsed < min_time:
        for multiplier in (2, 5, 10):
            number = decade * multiplier
            elapsed = timed(number)
            if elapsed >= min_time:
                break
        decade *= 10
    times = [timed(number) / number for _ in range(repeat)]
    return statistics.median(times)


def table(headers: Sequence[str], rows: Sequence[Sequence[object]]) -> str:
    """A Markdown table, columns padded to their widest cell (numbers right-aligned)."""
    cells = [[str(h) for h in headers]] + [[str(c) for c in row] for row in rows]
    for k, row in enumerate(cells[1:], start=1):
        if len(row) != len(headers):
            raise ValueError(f"row {k} has {len(row)} cells, the header has {len(headers)}")
    widths = [max(len(row[i]) for row in cells) for i in range(len(headers))]
    numeric = [all(_is_number(row[i]) for row in cells[1:]) and len(cells) > 1
               for i in range(len(headers))]

    def line(row: Sequence[str]) -> str:
        padded = [c.rjust(w) if num else c.ljust(w)
                  for c, w, num in zip(row, widths, numeric, strict=True)]
        return "| " + " | ".join(padded) + " |"

    rule = "| " + " | ".join(("-" * (w - 1) + ":") if num else "-" * w
                             for w, num in zip(widths, numeric, strict=True)) + " |"
    return "\n".join([line(cells[0]), rule, *(line(r) for r in cells[1:])]) + "\n"


def _is_number(text: str) -> bool:
    try:
        float(text.replace("×", "").replace(",", ""))
    except ValueError:
        return False
    return True
