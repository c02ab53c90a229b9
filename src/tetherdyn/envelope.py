"""Amplitude envelope of an oscillating signal.

:func:`envelope` returns the slowly varying amplitude ``A(t)`` of a signal
``x(t) ~ A(t) cos(phase(t))`` sampled at times ``t``. Two methods:

``"peaks"`` (default)
    Each half-cycle (a run of samples of one sign) contributes its extreme sample,
    refined by the vertex of the parabola through it and its two neighbours (sampling
    error ``O(dt^3)`` for smooth signals); runs shorter than a quarter of a neighbouring
    run, or too short to hold a local extremum with both neighbours of the same sign
    (noise at zero crossings), are ignored; the absolute peak values are joined by a
    monotone cubic (PCHIP, no overshoot) and evaluated at ``t``. The curve passes
    through the peaks, which lie below ``A`` by the factor ``1/sqrt(1 + delta^2)``,
    ``delta = A' / (A omega)``: a relative bias ``delta^2 / 2``, second order in the
    slowness. Outside the first and last peak the envelope is not defined and is NaN.
    Works on any strictly increasing sampling. Meant for simulated (smooth) signals; it
    tolerates measurement-like noise of about a per cent of the amplitude, not more.

``"hilbert"``
    Modulus of the analytic signal ``|x + i H[x]|`` (:func:`scipy.signal.hilbert`),
    computed on a uniform grid (non-uniform samples are first interpolated by a cubic
    spline onto one with the same number of points). Exact (to rounding) for an
    amplitude band-limited below the carrier frequency on a window holding whole
    periods (Bedrosian's theorem). On any other window the implied periodic extension
    jumps at the ends, and the error decays only like one over the distance from the
    ends (a few per cent one period in, about 0.3 per cent ten periods in): prefer
    ``"peaks"`` for records that do not hold whole periods.

Both are pure functions of arrays; ``x`` may have shape ``(nt,)`` or ``(nt, k)``
(``k`` signals sharing ``t``). Units are those of ``x``.
"""

from __future__ import annotations

import numpy as np
from scipy.interpolate import CubicSpline, PchipInterpolator

from .errors import InputError

__all__ = ["envelope", "peaks"]

_METHODS = ("peaks", "hilbert")


def envelope(t, x, *, method: str = "peaks") -> np.ndarray:
    """Amplitude envelope of ``x`` sampled at ``t`` (same shape as ``x``).

    Parameters
    ----------
    t:
        Strictly increasing sample times, shape ``(nt,)`` (any unit).
    x:
        Signal, shape ``(nt,)`` or ``(nt, k)``.
    method:
        ``"peaks"`` (interpolated half-cycle peaks; NaN before the first and after the
        last peak) or ``"hilbert"`` (analytic-signal modulus).
    """
    t, x = _check(t, x)
    if method not in _METHODS:
        raise InputError(f"envelope: unknown method {method!r}; choose from {_METHODS}")
    cols = x.reshape(t.size, -1)
    if method == "peaks":
        out = np.column_stack([_peaks_envelope(t, c) for c in cols.T])
    else:
        out = _hilbert_envelope(t, cols)
    return out.reshape(x.shape)


def peaks(t, x) -> tuple[np.ndarray, np.ndarray]:
    """Times and absolute values of the half-cycle peaks of a 1-D signal ``x(t)``.

    One peak per run of samples of one sign, located by parabolic interpolation
    through the extreme sample and its neighbours. Runs whose extreme sample is the
    first or last sample (incomplete half-cycles) are skipped.
    """
    t, x = _check(t, x)
    if x.ndim != 1:
        raise InputError("peaks: x must be one-dimensional")
    return _peaks(t, x)


# ------------------------------------------------------------------------ internals
def _check(t, x) -> tuple[np.ndarray, np.ndarray]:
    t = np.asarray(t, dtype=float)
    x = np.asarray(x, dtype=float)
    if t.ndim != 1 or t.size < 3:
        raise InputError("envelope: t must be one-dimensional with at least 3 samples")
    if x.ndim not in (1, 2) or x.shape[0] != t.size:
        raise InputError(f"envelope: x must have shape ({t.size},) or ({t.size}, k), "
                         f"got {x.shape}")
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(x))):
        raise InputError("envelope: t and x must be finite")
    if np.any(np.diff(t) <= 0):
        raise InputError("envelope: t must be strictly increasing")
    return t, x


def _peaks(t: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    sign = np.sign(x)
    # runs of one sign (zeros join the preceding run): carry the last non-zero sign forward
    last = np.maximum.accumulate(np.where(sign != 0, np.arange(sign.size), 0))
    sign = sign[last]
    starts = np.concatenate([[0], np.flatnonzero(np.diff(sign) != 0) + 1])
    ends = np.concatenate([starts[1:], [x.size]])
    ax = np.abs(x)
    # runs much shorter than a neighbouring run are noise at a zero crossing, not
    # half-cycles (a slowly varying oscillation has runs of similar duration)
    dur = t[np.minimum(ends, t.size - 1)] - t[starts]
    prev = np.concatenate([[0.0], dur[:-1]])
    nxt = np.concatenate([dur[1:], [0.0]])
    real = dur >= 0.25 * np.maximum(prev, nxt)
    starts, ends = starts[real], ends[real]
    idx = np.array([s + int(np.argmax(ax[s:e])) for s, e in zip(starts, ends, strict=True)],
                   dtype=int)
    idx = idx[(idx > 0) & (idx < x.size - 1)]
    # a genuine peak is a local extremum with both neighbours in its own half-cycle:
    # this drops the one- or two-sample runs that noise makes at zero crossings
    same = (sign[idx - 1] == sign[idx]) & (sign[idx + 1] == sign[idx])
    idx = idx[same & (ax[idx] > 0) & (ax[idx] >= ax[idx - 1]) & (ax[idx] >= ax[idx + 1])]
    if idx.size == 0:
        return np.empty(0), np.empty(0)
    t0, t1, t2 = t[idx - 1], t[idx], t[idx + 1]
    x0, x1, x2 = x[idx - 1], x[idx], x[idx + 1]
    # parabola x = a (s - t1)^2 + b (s - t1) + x1 through the three samples
    h0, h2 = t0 - t1, t2 - t1
    d0, d2 = (x0 - x1) / h0, (x2 - x1) / h2
    a = (d2 - d0) / (h2 - h0)
    b = d0 - a * h0
    with np.errstate(divide="ignore", invalid="ignore"):
        s = -b / (2.0 * a)
    ok = (a * np.sign(x1) < 0) & (s >= h0) & (s <= h2)
    tp = np.where(ok, t1 + np.where(ok, s, 0.0), t1)
    xp = np.where(ok, x1 - np.where(ok, b * b / (4.0 * a), 0.0), x1)
    return tp, np.abs(xp)


def _peaks_envelope(t: np.ndarray, x: np.ndarray) -> np.ndarray:
    tp, ap = _peaks(t, x)
    out = np.full(t.size, np.nan)
    if tp.size < 2:
        raise InputError(
            f"envelope: the signal has {tp.size} complete half-cycle(s); at least 2 are "
            "needed (sample a longer record)"
        )
    keep = np.concatenate([[True], np.diff(tp) > 0])     # parabolic shifts cannot reorder
    tp, ap = tp[keep], ap[keep]
    inside = (t >= tp[0]) & (t <= tp[-1])
    out[inside] = PchipInterpolator(tp, ap)(t[inside])
    return out


def _hilbert_envelope(t: np.ndarray, cols: np.ndarray) -> np.ndarray:
    from scipy.signal import hilbert  # noqa: PLC0415 - heavy, loaded when used
    dt = np.diff(t)
    uniform = np.ptp(dt) <= 1e-9 * np.mean(dt)
    if uniform:
        tu, xu = t, cols
    else:
        tu = np.linspace(t[0], t[-1], t.size)
        xu = CubicSpline(t, cols, axis=0)(tu)
    amp = np.abs(hilbert(xu, axis=0))
    if uniform:
        return amp
    return CubicSpline(tu, amp, axis=0)(t)
