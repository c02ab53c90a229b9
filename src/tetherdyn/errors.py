"""Exception types.

Every error a user can cause is raised as a subclass of :class:`TetherdynError` with a
one-line message; the command line prints that line and exits non-zero.
"""

from __future__ import annotations

__all__ = ["TetherdynError", "InputError", "ScenarioError", "IntegrationError",
           "TetherdynWarning", "require_finite", "require_positive"]


class TetherdynError(Exception):
    """Base class of every error tetherdyn raises on purpose."""


class InputError(TetherdynError, ValueError):
    """An input (parameter, profile, scenario key, file) is invalid or inconsistent."""


class ScenarioError(InputError):
    """A scenario file is malformed, has an unknown key, or a value of the wrong type."""


class IntegrationError(TetherdynError, RuntimeError):
    """Time integration failed (non-finite state, step size underflow)."""


class TetherdynWarning(UserWarning):
    """A questionable input that tetherdyn accepts, said in one line (e.g. a table whose
    clock does not start at 0, rows of a wind table far apart)."""


def require_finite(name: str, value: float) -> float:
    """Return ``float(value)`` or raise :class:`InputError` if it is NaN or infinite."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a number, got {value!r}") from None
    if x != x or x in (float("inf"), float("-inf")):
        raise InputError(f"{name} must be finite, got {value!r}")
    return x


def require_positive(name: str, value: float, unit: str = "") -> float:
    """Return ``float(value)`` or raise :class:`InputError` unless finite and > 0."""
    x = require_finite(name, value)
    if x <= 0.0:
        u = f" {unit}" if unit else ""
        raise InputError(f"{name} must be positive, got {x:g}{u}")
    return x
