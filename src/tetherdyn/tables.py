"""Reading small numeric CSV tables (deployment profiles, wind profiles).

One reader for every table the toolkit accepts, with the checks a user needs: named
columns present, numbers finite, the abscissa strictly increasing.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["read_columns", "check_abscissa"]


def read_columns(path: str | Path, names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Read the named columns of a CSV file with a header row.

    Returns one float array per name, in the order given. Raises :class:`InputError`
    naming the file and the problem (missing file or column, non-numeric or
    non-finite value, fewer than two rows).
    """
    p = Path(path)
    if not p.is_file():
        raise InputError(f"table {p}: no such file")
    with p.open(newline="") as fh:
        # keep the physical line numbers (comments and blank lines count) for messages
        numbered = [(k, line) for k, line in enumerate(fh, start=1)
                    if line.strip() and not line.startswith("#")]
    if not numbered:
        raise InputError(f"table {p}: file is empty")
    (_, head_line), *body = numbered
    header = [h.strip() for h in next(csv.reader([head_line]))]
    missing = [n for n in names if n not in header]
    if missing:
        raise InputError(
            f"table {p}: missing column {missing[0]!r} (header is {','.join(header)}; "
            f"expected {','.join(names)})"
        )
    idx = [header.index(n) for n in names]
    rows = []
    for lineno, line in body:
        row = next(csv.reader([line]))
        try:
            rows.append([float(row[i]) for i in idx])
        except (ValueError, IndexError):
            raise InputError(f"table {p}: line {lineno} is not numeric: {row}") from None
    data = np.array(rows, dtype=float).reshape(-1, len(names))
    if data.shape[0] < 2:
        raise InputError(f"table {p}: needs at least two rows, has {data.shape[0]}")
    bad = ~np.isfinite(data)
    if bad.any():
        r, c = np.argwhere(bad)[0]
        raise InputError(f"table {p}: non-finite value in column {names[c]!r} at line "
                         f"{body[r][0]}")
    return tuple(data[:, k].copy() for k in range(len(names)))


def check_abscissa(x: np.ndarray, name: str, source: str = "table") -> None:
    """Raise :class:`InputError` unless ``x`` is finite and strictly increasing."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1 or x.size < 2:
        raise InputError(f"{source}: {name} needs at least two values")
    if not np.all(np.isfinite(x)):
        raise InputError(f"{source}: {name} has non-finite values")
    d = np.diff(x)
    if np.any(d <= 0):
        k = int(np.argmax(d <= 0))
        raise InputError(
            f"{source}: {name} must be strictly increasing; row {k + 2} ({x[k + 1]:g}) "
            f"does not exceed row {k + 1} ({x[k]:g})"
        )
