"""`python -m derive [--out DIR]`: derive the dynamics and write the generated modules."""

import argparse
import time
from pathlib import Path

from derive.build import GENERATED_DIR, write_all


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder (default: generated/)")
    args = parser.parse_args()
    start = time.perf_counter()
    for path in write_all(args.out):
        print(f"wrote {path}")
    print(f"derived in {time.perf_counter() - start:.1f} s")


if __name__ == "__main__":
    main()
