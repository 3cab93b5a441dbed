"""`python -m derive [--out DIR]`: derive the dynamics and write the generated modules."""

import argparse
import time
from pathlib import Path

START = time.perf_counter()  # the derivation itself runs when derive.build is imported

from derive.build import GENERATED_DIR, write_all  # noqa: E402


def main() -> None:
    parser = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    parser.add_argument("--out", type=Path, default=GENERATED_DIR, help="output folder (default: generated/)")
    args = parser.parse_args()
    for path in write_all(args.out):
        print(f"wrote {path}")
    print(f"derived in {time.perf_counter() - START:.1f} s (derivation, CSE, printing, test vectors)")


if __name__ == "__main__":
    main()
