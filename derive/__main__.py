"""python -m derive [--check] [--out DIR]: regenerate generated/ from the derivation."""

import argparse
import sys
from pathlib import Path

from .build import GENERATED, generate


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m derive", description=__doc__)
    ap.add_argument("--check", action="store_true", help="exit 1 with a diff if generated/ is stale or edited")
    ap.add_argument("--out", type=Path, default=GENERATED, help="output folder (default: generated/)")
    ap.add_argument("-q", "--quiet", action="store_true")
    a = ap.parse_args(argv)
    return generate(a.out, check=a.check, verbose=not a.quiet)


if __name__ == "__main__":
    sys.exit(main())
