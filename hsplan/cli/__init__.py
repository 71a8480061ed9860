"""The ``hsplan`` command line."""

from hsplan.cli.app import app, main

__all__ = ["app", "main"]
