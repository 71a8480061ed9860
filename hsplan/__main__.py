"""The ``hsplan`` console script (and ``python -m hsplan``).

Kept free of heavy imports: loading the command line (pinocchio, coal, numba) takes a moment,
and a Ctrl-C during it ends the command quietly with exit code 130, as during planning.
"""

from __future__ import annotations

import os
import sys

from hsplan.errors import EXIT_INTERRUPTED


def main() -> None:
    """Load the command line and run it. Commands turn a Ctrl-C into exit code 130 themselves;
    one that comes before a command runs (while modules load, or while typer builds the
    command line from the functions' signatures) ends here the same way. ``hsplan
    --version`` alone is answered before the command line loads, as its callback would."""
    if sys.argv[1:] == ["--version"]:
        from hsplan._version import __version__

        sys.stdout.write(f"hsplan {__version__}\n")
        return
    import signal

    from hsplan.interrupt import interrupt_handler, interrupt_received

    # Ctrl-C is recorded as well as raised from here on: one that CPython drops (raised inside
    # a weakref callback while a module loads) still ends the command (hsplan.interrupt).
    signal.signal(signal.SIGINT, interrupt_handler)
    try:
        from hsplan.cli import app

        app()
    except KeyboardInterrupt:
        sys.stderr.write("interrupted: stopped while starting up; nothing written\n")
        _exit_interrupted()
    except SystemExit as done:
        if done.code == EXIT_INTERRUPTED:
            _exit_interrupted()
        if interrupt_received() and not done.code:
            sys.stderr.write("interrupted: stopped while starting up\n")
            _exit_interrupted()
        raise


def _exit_interrupted() -> None:
    """Exit with code 130 at once. CPython remembers a Ctrl-C that interrupted code run
    through its C API (pinocchio's and coal's boost.python modules run some as they load) and
    would then end the process by SIGINT at exit, although the interrupt was handled; every
    ``with`` and ``finally`` has run by now, so nothing is left to clean up."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(EXIT_INTERRUPTED)


if __name__ == "__main__":
    main()
