"""Reading small numeric CSV tables (deployment profiles, wind profiles).

One reader for every table the toolkit accepts, with the checks a user needs: named
columns present, numbers finite, the abscissa strictly increasing.
"""

from __future__ import annotations

import codecs
import csv
import stat
from pathlib import Path

import numpy as np

from .errors import InputError

__all__ = ["read_text", "read_columns", "check_abscissa", "MAX_TEXT_BYTES"]

MAX_TEXT_BYTES = 64 * 2**20
"""Largest scenario or table file read (64 MiB: far beyond any hand-written input)."""


def read_text(path: str | Path, what: str = "table") -> str:
    """The text of a small UTF-8 file (a leading byte-order mark is dropped).

    Raises :class:`InputError` naming ``what`` and the file for a missing file, one that
    is not a regular file (a folder, a FIFO, a device: reading those blocks or never
    ends), one over :data:`MAX_TEXT_BYTES`, and a binary or non-UTF-8 file.
    """
    p = Path(path)
    try:
        st = p.stat()
    except FileNotFoundError:
        raise InputError(f"{what} {p}: no such file") from None
    except OSError as exc:
        raise InputError(f"{what} {p}: {exc.strerror or exc}") from None
    if not stat.S_ISREG(st.st_mode):
        kind = ("a folder" if stat.S_ISDIR(st.st_mode) else
                "a FIFO" if stat.S_ISFIFO(st.st_mode) else "not a regular file")
        raise InputError(f"{what} {p}: is {kind}; give a regular file")
    if st.st_size > MAX_TEXT_BYTES:
        raise InputError(f"{what} {p}: {st.st_size} bytes is over the {MAX_TEXT_BYTES} "
                         "bytes a scenario or table may have")
    try:
        data = p.read_bytes()
    except OSError as exc:
        raise InputError(f"{what} {p}: {exc.strerror or exc}") from None
    if data.startswith(codecs.BOM_UTF8):
        data = data[len(codecs.BOM_UTF8):]
    if b"\x00" in data:
        raise InputError(f"{what} {p}: a binary file (NUL bytes), not UTF-8 text")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise InputError(f"{what} {p}: not UTF-8 text (byte {exc.start + 1}, line {line})") \
            from None


def read_columns(path: str | Path, names: tuple[str, ...]) -> tuple[np.ndarray, ...]:
    """Read the named columns of a CSV file with a header row.

    Returns one float array per name, in the order given. Raises :class:`InputError`
    naming the file and the problem (missing file or column, non-numeric or
    non-finite value, fewer than two rows).
    """
    p = Path(path)
    text = read_text(p, "table")
    # keep the physical line numbers (comments and blank lines count) for messages
    numbered = [(k, line) for k, line in enumerate(text.splitlines(), start=1)
                if line.strip() and not line.lstrip().startswith("#")]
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
