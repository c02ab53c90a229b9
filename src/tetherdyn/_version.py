"""The version of tetherdyn (one place: the package and its datasets read it here)."""

__version__ = "0.1.0"
