"""The version of hsplan (the one source: pyproject.toml reads it, ``hsplan --version`` prints it)."""

__version__ = "0.1.0"
