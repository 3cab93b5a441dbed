"""Refuse up front a run or grid that would need more memory than the machine has, with
the estimate, instead of failing (or swapping) halfway through."""

from __future__ import annotations

import os

# Leave room for the interpreter, the libraries and everything else on the machine.
USABLE_FRACTION = 0.5


def available_bytes() -> int:
    """Memory the system reports as available (MemAvailable), else physical memory."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return int(os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE"))
    except (OSError, ValueError):
        return 1 << 62  # unknown: do not refuse


def require(nbytes: float, what: str, advice: str) -> None:
    """ValueError if ``what`` needs more than the usable share of the available memory."""
    budget = USABLE_FRACTION * available_bytes()
    if nbytes > budget:
        raise ValueError(
            f"{what} would need about {nbytes / 2**30:.3g} GiB of memory, more than the "
            f"{budget / 2**30:.3g} GiB this machine can spare; {advice}"
        )
