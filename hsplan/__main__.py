"""The ``hsplan`` console script (and ``python -m hsplan``).

Kept free of heavy imports: loading the command line (pinocchio, coal, numba) takes a moment,
and a Ctrl-C during it ends the command quietly with exit code 130, as during planning.
"""

from __future__ import annotations

import sys

from hsplan.errors import EXIT_INTERRUPTED


def main() -> None:
    """Load the command line and run it."""
    try:
        from hsplan.cli import app
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: stopped while starting up; nothing written\n")
        raise SystemExit(EXIT_INTERRUPTED) from None
    app()


if __name__ == "__main__":
    main()
