"""hsplan: harmonious sampling for mobile manipulation planning."""

__version__ = "0.1.0"
