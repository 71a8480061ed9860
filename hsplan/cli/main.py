"""Console-script entry point."""

from __future__ import annotations

from hsplan.cli.base import app


def main() -> None:
    """Console-script entry point."""
    app()
