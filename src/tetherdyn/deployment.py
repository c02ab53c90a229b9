"""Deployment profiles: tether length ``l(tbar)`` and its derivatives.

A :class:`Deployment` is one piecewise polynomial for the nondimensional length as a
function of nondimensional time, so ``l``, ``ldot`` and ``lddot`` always come from one
consistent profile (never a rate integrated separately from a length). Builders take SI
inputs (m, m/s, m/s^2, s) and a :class:`~tetherdyn.system.System` for the scales:

* :func:`constant_rate` - pay-out (``rate > 0``) or reel-in (``rate < 0``);
* :func:`constant_acceleration` - from rest (or a given rate) at constant acceleration;
* :func:`start_cruise_stop` - smooth start, cruise, smooth stop (acceleration
  continuous, as in the paper's case studies, Figs. 16-17);
* :func:`hold` - fixed length;
* :func:`from_table` - a ``time_s,length_m`` CSV table, interpolated by a C2 cubic spline;
* :func:`concatenate` - segments one after another (e.g. an ascent then a hold).

A profile whose length reaches zero inside its horizon is refused, naming the time.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from scipy.interpolate import PPoly

from .errors import InputError, TetherdynWarning, require_finite, require_positive
from .system import System
from .tables import check_abscissa, read_columns

__all__ = [
    "Deployment",
    "constant_rate",
    "constant_acceleration",
    "start_cruise_stop",
    "hold",
    "from_table",
    "concatenate",
]


@dataclass(frozen=True, eq=False)
class Deployment:
    """A length history in nondimensional variables.

    Attributes
    ----------
    system:
        The system whose scales define the nondimensional variables.
    ppoly:
        Piecewise polynomial ``l(tbar)``; its breakpoints span the horizon.
    description:
        One line saying what the profile is (kept in result attributes).
    """

    system: System
    ppoly: PPoly
    description: str = ""
    kind: str = field(default="custom")

    def __post_init__(self) -> None:
        t0, t1 = self.horizon_nondim
        if not (np.isfinite(t0) and np.isfinite(t1) and t1 > t0):
            raise InputError("deployment: the horizon must have positive duration")
        _check_numerics(self.system, self.ppoly)
        lmin, tmin = _minimum(self.ppoly, t0, t1)
        if lmin <= 0.0:
            tz = t0 if self.ppoly(t0) <= 0.0 else self.time_at_length_nondim(0.0)
            ts = self.system.time_to_si(t1 if tz is None else tz)
            raise InputError(
                f"deployment: the tether length reaches zero at t = {ts:.6g} s "
                f"(inside the horizon of {self.system.time_to_si(t1 - t0):.6g} s)"
            )

    # ------------------------------------------------------------------ queries
    @property
    def horizon_nondim(self) -> tuple[float, float]:
        """Start and end of the profile in nondimensional time."""
        x = self.ppoly.x
        return float(x[0]), float(x[-1])

    @property
    def duration_nondim(self) -> float:
        """Duration in nondimensional time."""
        t0, t1 = self.horizon_nondim
        return t1 - t0

    @property
    def duration_s(self) -> float:
        """Duration [s]."""
        return self.system.time_to_si(self.duration_nondim)

    def check_times_nondim(self, t) -> np.ndarray:
        """Return ``t`` as an array, raising :class:`InputError` if outside the horizon."""
        t = np.asarray(t, dtype=float)
        if not np.all(np.isfinite(t)):
            raise InputError("times must be finite numbers (got NaN or infinity)")
        t0, t1 = self.horizon_nondim
        tol = 1e-12 * max(1.0, abs(t1))
        if t.size and (np.nanmin(t) < t0 - tol or np.nanmax(t) > t1 + tol):
            raise InputError(
                f"times from {self.system.time_to_si(float(np.nanmin(t))):.6g} s to "
                f"{self.system.time_to_si(float(np.nanmax(t))):.6g} s leave the profile's "
                f"horizon [{self.system.time_to_si(t0):.6g}, {self.system.time_to_si(t1):.6g}] s"
            )
        return t

    def state_nondim(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(l, ldot, lddot)`` at nondimensional times ``t`` (any shape)."""
        t = np.asarray(t, dtype=float)
        return self.ppoly(t), self.ppoly(t, 1), self.ppoly(t, 2)

    def length_nondim(self, t) -> np.ndarray:
        """Nondimensional length ``l`` at nondimensional times ``t``."""
        return self.ppoly(np.asarray(t, dtype=float))

    def rate_nondim(self, t) -> np.ndarray:
        """Nondimensional rate ``ldot`` at nondimensional times ``t``."""
        return self.ppoly(np.asarray(t, dtype=float), 1)

    def acceleration_nondim(self, t) -> np.ndarray:
        """Nondimensional acceleration ``lddot`` at nondimensional times ``t``."""
        return self.ppoly(np.asarray(t, dtype=float), 2)

    def time_at_length_nondim(self, l_target: float, *, after: float | None = None) -> float | None:
        """First nondimensional time at which ``l`` equals ``l_target`` (None if never).

        Searched from ``after`` (nondimensional; default the start of the horizon) to
        the end of the horizon.
        """
        t0, t1 = self.horizon_nondim
        if after is not None:
            t0 = max(t0, float(after))
        from scipy.interpolate import PPoly  # noqa: PLC0415 - loaded with any ppoly

        # a plain PPoly of the same pieces (a CubicSpline or other subclass given as the
        # ppoly takes other constructor arguments)
        shifted = PPoly(self.ppoly.c.copy(), self.ppoly.x.copy())
        shifted.c[-1] -= l_target
        r = shifted.roots(extrapolate=False)
        r = r[(r >= t0) & (r <= t1)]
        return float(r.min()) if r.size else None

    @property
    def horizon_s(self) -> tuple[float, float]:
        """Start and end of the profile [s]."""
        t0, t1 = self.horizon_nondim
        return float(self.system.time_to_si(t0)), float(self.system.time_to_si(t1))

    def state_si(self, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(L [m], Ldot [m/s], Lddot [m/s^2])`` at times ``t_s`` [s]."""
        s = self.system
        ell, v, a = self.state_nondim(s.time_to_nondim(np.asarray(t_s, dtype=float)))
        return s.length_to_si(ell), s.rate_to_si(v), s.acceleration_to_si(a)

    def minimum_length_nondim(self) -> tuple[float, float]:
        """Smallest nondimensional length over the horizon and the time it occurs."""
        t0, t1 = self.horizon_nondim
        return _minimum(self.ppoly, t0, t1)

    def as_attrs(self) -> dict[str, object]:
        """Description of the profile for result attributes."""
        t0, t1 = self.horizon_nondim
        l0, l1 = self.length_nondim([t0, t1])
        return {
            "deployment": self.description,
            "deployment_kind": self.kind,
            "deployment_duration_s": self.system.time_to_si(t1 - t0),
            "initial_length_m": self.system.length_to_si(float(l0)),
            "final_length_m": self.system.length_to_si(float(l1)),
        }


# ------------------------------------------------------------------------ internals
LENGTH_LIMIT = 100.0
"""A length beyond this many times the zero-base-tension length ``F / (rhoA g)`` is
refused: no net lift holds such a tether (its weight exceeds the lift a hundredfold)."""


def _extremes(pp: PPoly, t0: float, t1: float) -> tuple[float, float]:
    """Smallest and largest value of ``pp`` on ``[t0, t1]``."""
    cand = [t0, t1]
    r = pp.derivative().roots(extrapolate=False)
    cand.extend(float(x) for x in r if t0 <= x <= t1 and np.isfinite(x))
    vals = pp(np.array(cand))
    return float(np.min(vals)), float(np.max(vals))


def _check_numerics(system: System, pp: PPoly) -> None:
    """Refuse a profile the model cannot take: non-finite coefficients, pieces shorter
    than the round-off of the horizon, a rate at or beyond the wave speed ``c`` (the
    tether's tension cannot carry it: ``rhoA v^2 >= F``), or a length beyond
    :data:`LENGTH_LIMIT` zero-base-tension lengths."""
    s = system
    if not np.all(np.isfinite(pp.c)) or not np.all(np.isfinite(pp.x)):
        raise InputError("deployment: the profile overflows double precision (a rate, "
                         "acceleration or duration is too large or a ramp too short)")
    x = pp.x
    floor = 64 * np.finfo(float).eps * float(np.max(np.abs(x)))
    if np.any(np.diff(x) <= floor):
        k = int(np.argmax(np.diff(x) <= floor))
        raise InputError(f"deployment: the piece at t = {s.time_to_si(x[k]):.6g} s lasts "
                         f"{s.time_to_si(x[k + 1] - x[k]):.3g} s, below the round-off of the "
                         f"horizon ({s.time_to_si(float(x[-1])):.6g} s); lengthen it")
    t0, t1 = float(x[0]), float(x[-1])
    with np.errstate(all="ignore"):
        vmin, vmax = _extremes(pp.derivative(), t0, t1)
        _, lmax = _extremes(pp, t0, t1)
    vpeak = max(abs(vmin), abs(vmax))
    if not vpeak < 1.0:
        raise InputError(f"deployment: the rate reaches {s.rate_to_si(vpeak):.4g} m/s, at or "
                         f"beyond the tether's wave speed sqrt(F/rhoA) = {s.wave_speed:.4g} m/s")
    lz = s.zero_base_tension_length
    if not s.length_to_si(lmax) <= LENGTH_LIMIT * lz:
        raise InputError(f"deployment: the length reaches {s.length_to_si(lmax):.4g} m, over "
                         f"{LENGTH_LIMIT:g} times the {lz:.4g} m at which the net lift holds "
                         "the tether's weight")


def _minimum(pp: PPoly, t0: float, t1: float) -> tuple[float, float]:
    cand = [t0, t1]
    r = pp.derivative().roots(extrapolate=False)
    cand.extend(float(x) for x in r if t0 <= x <= t1 and np.isfinite(x))
    cand_a = np.array(cand)
    vals = pp(cand_a)
    k = int(np.argmin(vals))
    return float(vals[k]), float(cand_a[k])


def _si_pieces_to_nondim(system: System, c_si: np.ndarray, x_si: np.ndarray) -> PPoly:
    """Rescale a PPoly for ``L(t)`` [m, s] into one for ``l(tbar)``."""
    ts, L0 = system.time_scale, system.length_scale
    k = c_si.shape[0] - 1
    powers = np.arange(k, -1, -1, dtype=float)  # PPoly stores highest power first
    c = c_si * (ts**powers)[:, None] / L0
    from scipy.interpolate import PPoly  # noqa: PLC0415 - heavy, loaded when used

    return PPoly(c, x_si / ts)


def _polys(segments: list[tuple[float, list[float]]], t_start: float = 0.0):
    """Segments ``(duration_s, coefficients of tau^0, tau^1, ...)`` -> PPoly arrays (SI)."""
    deg = max(len(c) for _, c in segments) - 1
    c = np.zeros((deg + 1, len(segments)))
    x = [t_start]
    for i, (dur, coef) in enumerate(segments):
        for p, a in enumerate(coef):
            c[deg - p, i] = a
        x.append(x[-1] + dur)
    return c, np.array(x)


def _rate(system: System, rate_m_s: float, name: str = "rate_m_s") -> float:
    """``rate_m_s`` as a float, refused at or beyond the wave speed ``c``."""
    if not isinstance(system, System):
        raise InputError(f"a deployment needs a System, got {type(system).__name__}")
    v = require_finite(name, rate_m_s)
    if abs(v) >= system.wave_speed:
        raise InputError(f"{name} = {v:g} m/s is at or beyond the tether's wave speed "
                         f"sqrt(F/rhoA) = {system.wave_speed:.4g} m/s")
    return v


def _length(system: System, length_m: float, name: str) -> float:
    """``length_m`` as a positive float, refused beyond :data:`LENGTH_LIMIT`
    zero-base-tension lengths."""
    L = require_positive(name, length_m, "m")
    lz = system.zero_base_tension_length
    if L > LENGTH_LIMIT * lz:
        raise InputError(f"{name} = {L:g} m is over {LENGTH_LIMIT:g} times the {lz:.4g} m at "
                         "which the net lift holds the tether's weight (no lift holds it)")
    return L


def _initial_length(system: System, initial_length_m: float | None) -> float:
    if initial_length_m is None:
        return system.reference_length
    return _length(system, initial_length_m, "initial_length_m")


# ------------------------------------------------------------------------- builders
def constant_rate(
    system: System, rate_m_s: float, duration_s: float, initial_length_m: float | None = None
) -> Deployment:
    """Constant pay-out (``rate_m_s > 0``) or reel-in (``rate_m_s < 0``) for
    ``duration_s``, from ``initial_length_m`` (default ``L0``)."""
    v = _rate(system, rate_m_s)
    dur = require_positive("duration_s", duration_s, "s")
    L0 = _initial_length(system, initial_length_m)
    c, x = _polys([(dur, [L0, v])])
    return Deployment(system, _si_pieces_to_nondim(system, c, x),
                      f"constant rate {v:g} m/s for {dur:g} s from {L0:g} m", "constant_rate")


def constant_acceleration(
    system: System,
    acceleration_m_s2: float,
    duration_s: float,
    initial_length_m: float | None = None,
    initial_rate_m_s: float = 0.0,
) -> Deployment:
    """Constant acceleration for ``duration_s``, from ``initial_rate_m_s`` and
    ``initial_length_m`` (default ``L0``)."""
    a = require_finite("acceleration_m_s2", acceleration_m_s2)
    v0 = _rate(system, initial_rate_m_s, "initial_rate_m_s")
    dur = require_positive("duration_s", duration_s, "s")
    L0 = _initial_length(system, initial_length_m)
    c, x = _polys([(dur, [L0, v0, 0.5 * a])])
    return Deployment(
        system, _si_pieces_to_nondim(system, c, x),
        f"constant acceleration {a:g} m/s^2 from {v0:g} m/s for {dur:g} s from {L0:g} m",
        "constant_acceleration",
    )


def start_cruise_stop(
    system: System,
    rate_m_s: float,
    ramp_time_s: float,
    target_length_m: float | None = None,
    cruise_until_s: float | None = None,
    initial_length_m: float | None = None,
    hold_time_s: float = 0.0,
) -> Deployment:
    """Smooth start from rest, cruise at ``rate_m_s``, smooth stop, optional hold.

    The rate follows a smoothstep ``v (3 s^2 - 2 s^3)`` over ``ramp_time_s`` at each
    end, so the acceleration is continuous and zero at rest (the profile of the paper's
    case studies, Figs. 16c). Give exactly one of ``target_length_m`` (the length at
    rest after the stop) or ``cruise_until_s`` (time at which the stop begins).
    ``hold_time_s`` appends a hold at the final length.
    """
    v = _rate(system, rate_m_s)
    if v == 0.0:
        raise InputError("start_cruise_stop: rate_m_s must be non-zero")
    T = require_positive("ramp_time_s", ramp_time_s, "s")
    hold_time = require_finite("hold_time_s", hold_time_s)
    if hold_time < 0:
        raise InputError(f"hold_time_s must not be negative, got {hold_time:g} s")
    L0 = _initial_length(system, initial_length_m)
    ramp_dist = v * T / 2.0
    target_length, cruise_until = target_length_m, cruise_until_s
    if (target_length is None) == (cruise_until is None):
        raise InputError("start_cruise_stop: give exactly one of target_length_m or "
                         "cruise_until_s")
    if target_length is not None:
        Lt = _length(system, target_length, "target_length_m")
        cruise_dist = (Lt - L0) - 2.0 * ramp_dist
        if Lt != L0 and (Lt - L0) * v < 0:
            way, sign = ("pays out", "positive") if Lt > L0 else ("reels in", "negative")
            raise InputError(
                f"start_cruise_stop: rate_m_s = {v:g} m/s moves away from the target: "
                f"from {L0:g} m to {Lt:g} m the tether {way}, so the rate must be {sign}"
            )
        if cruise_dist / v < 0:
            raise InputError(
                f"start_cruise_stop: target {Lt:g} m is closer to {L0:g} m than the two "
                f"ramps cover ({2 * abs(ramp_dist):g} m); shorten ramp_time_s"
            )
        cruise_time = cruise_dist / v
    else:
        tc = require_positive("cruise_until_s", cruise_until, "s")
        cruise_time = tc - T
        if cruise_time < 0:
            raise InputError(f"start_cruise_stop: cruise_until {tc:g} s is before the ramp ends")
    total = 2.0 * T + cruise_time + hold_time
    if T <= 64 * np.finfo(float).eps * total or not math.isfinite(v / T**3 if T**3 else math.inf):
        raise InputError(f"start_cruise_stop: ramp_time_s = {T:.3g} s is below the round-off "
                         f"of the {total:.6g} s profile (or its acceleration overflows); "
                         "lengthen ramp_time_s")
    L1 = L0 + ramp_dist
    L2 = L1 + v * cruise_time
    segs = [(T, [L0, 0.0, 0.0, v / T**2, -v / (2 * T**3)])]
    if cruise_time > 0:
        segs.append((cruise_time, [L1, v]))
    segs.append((T, [L2, v, 0.0, -v / T**2, v / (2 * T**3)]))
    if hold_time > 0:
        segs.append((hold_time, [L2 + ramp_dist]))
    c, x = _polys(segs)
    return Deployment(
        system, _si_pieces_to_nondim(system, c, x),
        f"start-cruise-stop at {v:g} m/s, ramps {T:g} s, from {L0:g} m to "
        f"{L2 + ramp_dist:g} m" + (f", hold {hold_time:g} s" if hold_time > 0 else ""),
        "start_cruise_stop",
    )


def hold(system: System, duration_s: float, length_m: float | None = None) -> Deployment:
    """Fixed length ``length_m`` (default ``L0``) for ``duration_s``."""
    dur = require_positive("duration_s", duration_s, "s")
    L = _initial_length(system, length_m)
    c, x = _polys([(dur, [L])])
    return Deployment(system, _si_pieces_to_nondim(system, c, x),
                      f"hold at {L:g} m for {dur:g} s", "hold")


def from_table(
    system: System,
    path: str | Path | None = None,
    *,
    time_s: np.ndarray | None = None,
    length_m: np.ndarray | None = None,
) -> Deployment:
    """Profile from a CSV table with columns ``time_s,length_m`` (or from the arrays
    ``time_s`` [s] and ``length_m`` [m]).

    The length is interpolated by a C2 cubic spline (``not-a-knot`` ends), so rate and
    acceleration are continuous. Times must be strictly increasing.
    """
    if path is not None:
        time_s, length_m = read_columns(path, ("time_s", "length_m"))
        src = f"table {path}"
    else:
        if time_s is None or length_m is None:
            raise InputError("from_table: give a path or both time_s and length_m arrays")
        src = "deployment table"
    t = np.asarray(time_s, dtype=float)
    L = np.asarray(length_m, dtype=float)
    check_abscissa(t, "time_s", src)
    if L.shape != t.shape or not np.all(np.isfinite(L)):
        raise InputError(f"{src}: length_m must be finite and match time_s in size")
    if np.any(L <= 0):
        k = int(np.argmax(L <= 0))
        raise InputError(f"{src}: length_m must be positive; row {k + 1} has {L[k]:g} m")
    from scipy.interpolate import CubicSpline  # noqa: PLC0415 - heavy, loaded when used

    spline = CubicSpline(t, L)
    pp = _si_pieces_to_nondim(system, spline.c, spline.x - t[0])
    shift = ""
    if t[0] != 0.0:
        shift = f", times shifted by {-t[0]:g} s to start at 0"
        warnings.warn(f"{src}: time_s starts at {t[0]:g} s; the profile's clock starts at its "
                      f"first row (t = 0 s there)", TetherdynWarning, stacklevel=2)
    return Deployment(system, pp, f"{src} ({t.size} rows, cubic spline{shift})", "table")


def concatenate(*profiles: Deployment) -> Deployment:
    """Join profiles end to end; length and rate must be continuous at each joint."""
    if not profiles:
        raise InputError("concatenate: give at least one profile")
    for p in profiles:
        if not isinstance(p, Deployment):
            raise InputError(f"concatenate: profiles must be Deployments, got "
                             f"{type(p).__name__}")
    system = profiles[0].system
    cs, xs = [], [np.array([0.0])]
    t_end = 0.0
    deg = max(p.ppoly.c.shape[0] for p in profiles)
    prev = None
    for p in profiles:
        if p.system != system:
            raise InputError("concatenate: profiles belong to different systems")
        t0, t1 = p.horizon_nondim
        if prev is not None:
            t_prev = prev.horizon_nondim[1]
            l_prev, v_prev = prev.length_nondim(t_prev), prev.rate_nondim(t_prev)
            l_next, v_next = p.length_nondim(t0), p.rate_nondim(t0)
            tol = 1e-9 * max(1.0, abs(l_prev))
            if abs(l_prev - l_next) > tol or abs(v_prev - v_next) > 1e-9 * max(1.0, abs(v_prev)):
                raise InputError(
                    f"concatenate: length or rate jumps at t = {system.time_to_si(t_end):.6g} s "
                    f"({system.length_to_si(l_prev):g} m -> {system.length_to_si(l_next):g} m)"
                )
        c = p.ppoly.c
        if c.shape[0] < deg:
            c = np.vstack([np.zeros((deg - c.shape[0], c.shape[1])), c])
        cs.append(c)
        xs.append(p.ppoly.x[1:] - t0 + t_end)
        t_end += t1 - t0
        prev = p
    from scipy.interpolate import PPoly  # noqa: PLC0415 - heavy, loaded when used

    pp = PPoly(np.hstack(cs), np.concatenate(xs))
    return Deployment(system, pp, " then ".join(p.description for p in profiles), "composite")
