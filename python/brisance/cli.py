"""The `brisance` command installed with the Python package: the same command line as the
Rust binary (`brisance run`, `resume`, `validate`, `info`, `bench`)."""

import sys

from . import _brisance


def main() -> None:
    # clap reports usage errors itself and exits; everything else returns a status
    sys.exit(_brisance.main(sys.argv))


if __name__ == "__main__":
    main()
