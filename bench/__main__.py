"""`python -m bench [SECTION ...]` (what `make bench` runs): print each benchmark section.

Sections are the modules bench/bench_<name>.py, each with ``run() -> str`` (Markdown).
A section that fails prints its traceback, the others still run, and the exit status is 1.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import time
import traceback

SECTIONS = ("derive", "dynamics", "codegen", "api", "tensions", "sim", "workspace", "kinds", "kinematics",
            "sweep", "planning", "design", "winches", "catenary", "mpc", "laws")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m bench", description=__doc__.splitlines()[0])
    parser.add_argument("sections", nargs="*", metavar="SECTION",
                        help=f"which to run (default: all of {', '.join(SECTIONS)})")
    args = parser.parse_args(argv)
    unknown = [s for s in args.sections if s not in SECTIONS]
    if unknown:
        parser.error(f"unknown section(s) {', '.join(unknown)}; choose from {', '.join(SECTIONS)}")
    failed = []
    for name in args.sections or SECTIONS:
        start = time.perf_counter()
        try:
            print(importlib.import_module(f"bench.bench_{name}").run(), flush=True)
        except Exception:  # noqa: BLE001 - report and go on with the other sections
            failed.append(name)
            print(f"## {name}: FAILED\n\n```\n{traceback.format_exc()}```\n", flush=True)
            continue
        print(f"<!-- section {name}: {time.perf_counter() - start:.1f} s -->\n", flush=True)
    if failed:
        print(f"failed sections: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
