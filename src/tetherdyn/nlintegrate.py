"""Implicit time integration of the nonlinear tether (:mod:`tetherdyn.nonlinear`).

Generalized-alpha (Chung & Hulbert 1993) on the residual ``R(t, q, v, a) = 0``, SI units
and SI time::

    R(t_n + (1 - af) h, (1 - af) q1 + af q0, (1 - af) v1 + af v0, (1 - am) a1 + am a0) = 0
    q1 = q0 + h v0 + h^2 ((1/2 - beta) a0 + beta a1),   v1 = v0 + h ((1 - gamma) a0 + gamma a1)

with ``am = (2 rho - 1) / (rho + 1)``, ``af = rho / (rho + 1)``, ``gamma = 1/2 - am + af``,
``beta = (1 - am + af)^2 / 4`` (the parameters of :class:`tetherdyn.integrate.GeneralizedAlpha`).
``rho_infinity < 1`` damps the unresolved axial modes (the axial wave speed
``sqrt(EA / rhoA)`` is 10-20 times the lateral one); ``rho_infinity = 1`` is the
trapezoidal rule (no numerical damping). Each step solves for ``a1`` by Newton's method
on the block-banded Jacobian ``(1 - am) dR/da + (1 - af) gamma h dR/dv + (1 - af) beta h^2
dR/dq`` (banded LU, LAPACK ``gbtrf``/``gbtrs``, ``O(n)`` per iteration). The tangent
``dR/da, dR/dv, dR/dq`` is kept across iterations and steps (modified Newton; only the LU
of the new combination is formed when the step changes) and re-evaluated at the current
iterate when an increment shrinks by less than :data:`SLOW_CONTRACTION` or grows; the
iteration stops when the increment, or its estimated remainder ``theta / (1 - theta)``
times it, is below ``newton_tol`` on the error test's componentwise scales. On the
ascent of ``benchmarks/bench_nonlinear.py`` this evaluates the tangent about 100 times in
550-710 accepted steps. Adaptive steps hold the
classic local error estimate ``|beta - 1/6| h^2 (a1 - a0)`` of the positions to
``atol + rtol |q|`` (componentwise, RMS norm); a Newton failure shortens the step, and a
step below ``min_step_s`` or a non-finite state stops the run with the time, node and cause.

Events (checked after each accepted step, located by linear interpolation between
steps): ``touchdown`` (vertical winch reaction ``<= 0``; with the penalty ground contact
of :class:`~tetherdyn.nonlinear.NonlinearTether`, which carries the tether past it, the
first crossing is only recorded, in :attr:`NonlinearSolution.recorded_events_s` and the
dataset's ``touchdown_time_s``, and the run goes on), ``slack`` (an element tension
``<= 0``), ``working_load`` (a tension above the tether's working load), ``length_floor``
(``L <= length_floor_m``).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

import numpy as np
from scipy.linalg import solve_banded

from .errors import InputError, require_positive
from .limits import check_nonlinear_run
from .nonlinear import (
    KL,
    KU,
    NonlinearTether,
    banded_lu_factor,
    banded_lu_solve,
    winch_state,
)
from .results import cf_attrs, netcdf_attrs
from .statics import Equilibrium, element_drag_loads, element_geometry

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["NonlinearSolution", "simulate_nonlinear", "EVENTS"]

EVENTS = ("touchdown", "slack", "working_load", "length_floor")
"""The events :func:`simulate_nonlinear` can stop on."""


@dataclass(frozen=True, eq=False)
class NonlinearSolution:
    """Result of :func:`simulate_nonlinear` (SI).

    ``time_s`` (nt,), ``length_m`` (nt,), ``position_m`` / ``velocity_m_s`` (nt, n, 3)
    at the free nodes (the last is the aerostat; velocity at fixed ``zeta``),
    ``tension_n`` (nt, n) element tensions, ``winch_tension_n``, ``vertical_winch_n``,
    ``winch_angle_deg`` (from vertical) (nt,), ``aerostat_position_m`` (nt, 3),
    ``energies_j`` a dict of (nt,) arrays (kinetic, gravity, buoyancy, elastic, ground,
    total, material_kinetic: :meth:`NonlinearTether.energies`).
    ``status`` 0 (end reached), 1 (event), -1 (failure); ``event`` its name,
    ``event_time_s``, ``event_node`` (free-node index, 0-based, where it applies) and
    ``message``. ``recorded_events_s``: the events passed without stopping the run
    (``touchdown`` with the penalty ground contact), name -> time [s] of the first
    crossing, located as the stopping ones. Counters: ``nsteps``, ``nrejected``,
    ``nnewton`` (Newton iterations = banded solves).
    """

    model: NonlinearTether
    time_s: np.ndarray
    length_m: np.ndarray
    position_m: np.ndarray
    velocity_m_s: np.ndarray
    acceleration_m_s2: np.ndarray
    tension_n: np.ndarray
    winch_tension_n: np.ndarray
    vertical_winch_n: np.ndarray
    winch_angle_deg: np.ndarray
    energies_j: dict[str, np.ndarray]
    status: int
    message: str
    event: str | None = None
    event_time_s: float | None = None
    event_node: int | None = None
    nsteps: int = 0
    nrejected: int = 0
    nnewton: int = 0
    options: dict = field(default_factory=dict)
    recorded_events_s: dict[str, float] = field(default_factory=dict)

    @property
    def success(self) -> bool:
        """True unless the run failed (an event is a success)."""
        return self.status >= 0

    @property
    def aerostat_position_m(self) -> np.ndarray:
        """Aerostat position (nt, 3) [m]."""
        return self.position_m[:, -1, :]

    def to_dataset(self, *, scenario_text: str | None = None) -> xr.Dataset:
        """The run as an ``xarray.Dataset``: time [s] the index, units and long names on
        every variable, the global attributes of :func:`tetherdyn.results.cf_attrs`
        (CF-1.10, history, version; ``scenario_text`` when given), the run's status,
        counters and options and the model's and deployment's inputs."""
        import xarray as xr  # noqa: PLC0415 - heavy, loaded when used

        def var(dims, data, units, long_name):
            return xr.Variable(dims, np.asarray(data), {"units": units,
                                                        "long_name": long_name})

        data = {
            "length_m": var(("time",), self.length_m, "m", "unstretched tether length"),
            "position_m": var(("time", "node", "component"), self.position_m, "m",
                              "node position (x east, y north, z up; winch at origin)"),
            "velocity_m_s": var(("time", "node", "component"), self.velocity_m_s, "m s-1",
                                "node velocity at fixed zeta"),
            "tension_n": var(("time", "element"), self.tension_n, "N", "element tension"),
            "winch_tension_n": var(("time",), self.winch_tension_n, "N",
                                   "winch tension (from the winch reaction)"),
            "vertical_winch_n": var(("time",), self.vertical_winch_n, "N",
                                    "vertical tension at the winch"),
            "winch_angle_deg": var(("time",), self.winch_angle_deg, "degree",
                                   "tether angle from vertical at the winch"),
            "aerostat_position_m": var(("time", "component"), self.aerostat_position_m, "m",
                                       "aerostat position"),
        }
        for k, e in self.energies_j.items():
            data[f"{k}_energy_j"] = var(("time",), e, "J", f"{k} energy")
        ds = xr.Dataset(data, coords={
            "time": var(("time",), self.time_s, "s", "time"),
            "node": var(("node",), np.arange(1, self.model.n + 1), "1",
                        "node number from the winch (node n at the aerostat)"),
            "element": var(("element",), np.arange(self.model.n), "1",
                           "element number from the winch"),
            "component": var(("component",), ["x", "y", "z"], "1",
                             "component (x east, y north, z up)"),
            "zeta": var(("node",), self.model.mesh.nodes[1:], "1",
                        "mapped coordinate 1 - sigma/L of the node")})
        meta = {**cf_attrs("tetherdyn nonlinear tether run",
                           created_by="tetherdyn.nlintegrate.simulate_nonlinear",
                           scenario_text=scenario_text),
                "status": self.status, "message": self.message,
                "event": self.event or "none",
                "event_time_s": self.event_time_s, "event_node": self.event_node,
                "nsteps": self.nsteps, "nrejected": self.nrejected,
                "nnewton": self.nnewton,
                "recorded_events": ", ".join(self.recorded_events_s) or "none"}
        meta.update({f"{k}_time_s": float(v) for k, v in self.recorded_events_s.items()})
        meta.update(self.model.as_attrs())
        meta.update(self.model.deployment.as_attrs())
        meta.update({f"option_{k}": v for k, v in self.options.items()})
        ds.attrs.update(netcdf_attrs(meta))
        return ds


class _NewtonFailure(RuntimeError):
    def __init__(self, cause: str, node: int | None, iterations: int = 1):
        super().__init__(cause)
        self.cause, self.node, self.iterations = cause, node, iterations


def _initial(model: NonlinearTether, initial, t0: float):
    n = model.n
    if initial is None:
        return model.quasi_static_state(t0)
    if isinstance(initial, str):
        if initial != "family":
            raise InputError(f"initial {initial!r}: the only named start is 'family'")
        from .nlstability import base_state  # noqa: PLC0415 - it imports this module's peers

        b = base_state(model, t0, family="refined")
        return b.position_m.copy(), b.velocity_m_s.copy()
    if isinstance(initial, Equilibrium):
        return model.quasi_static_state(t0, guess=initial)
    try:
        q, v = initial
    except (TypeError, ValueError):
        raise InputError("initial must be None, an Equilibrium or a pair (q, v) of "
                         "(n, 3) arrays [m, m/s]") from None
    q = np.asarray(q, dtype=float)
    if q.shape == (n + 1, 3):
        q = q[1:]
    v = np.zeros_like(q) if v is None else np.asarray(v, dtype=float)
    if v.shape == (n + 1, 3):
        v = v[1:]
    if q.shape != (n, 3) or v.shape != (n, 3):
        raise InputError(f"initial positions and velocities must have shape ({n}, 3)")
    return q.copy(), v.copy()


def simulate_nonlinear(
    model: NonlinearTether,
    initial=None,
    *,
    t_span_s: tuple[float, float] | None = None,
    t_eval_s: Sequence[float] | np.ndarray | None = None,
    rtol: float = 1e-4,
    atol: float = 1e-4,
    max_step_s: float | None = None,
    first_step_s: float | None = None,
    step_s: float | None = None,
    min_step_s: float = 1e-9,
    rho_infinity: float = 0.9,
    newton_tol: float = 1e-3,
    max_newton: int = 8,
    events: Sequence[str] = EVENTS,
    length_floor_m: float | None = None,
    callback: Callable[[float, float], None] | None = None,
    kernels: str | None = None,
) -> NonlinearSolution:
    """Integrate ``model`` over ``t_span_s`` [s] by generalized-alpha with Newton.

    Parameters
    ----------
    initial:
        ``None`` (the quasi-static state in wind at the start, consistent with the
        initial pay-out rate: :meth:`NonlinearTether.quasi_static_state`, the
        self-similar family, exact in zero wind and at rest), ``"family"`` (the
        equilibrium family followed along ``L(t)`` with its derivative ``dR/dL Ldot``,
        :func:`tetherdyn.nlstability.base_state`: the start without a transient when a
        run begins during pay-out in wind), an
        :class:`~tetherdyn.statics.Equilibrium` (polished the same way), or ``(q, v)``
        positions [m] and velocities [m/s] of the free nodes, (n, 3) (or (n+1, 3) with
        the winch).
    t_eval_s:
        Output times [s]; the state there is interpolated (cubic Hermite). Default:
        every accepted step.
    rtol, atol:
        Local error tolerances on the positions (``atol`` in metres).
    max_step_s, first_step_s, step_s:
        Largest / first adaptive step; ``step_s`` fixed steps (no error control).
    rho_infinity:
        Spectral radius at infinite frequency, in ``[0, 1]`` (1: no numerical damping).
    newton_tol:
        Newton stops when the position increments ``beta h^2 |da|`` are below
        ``newton_tol (atol + rtol |q|)`` (componentwise, the error test's scales).
    events:
        Names from :data:`EVENTS` that stop the run; ``length_floor`` needs
        ``length_floor_m``. With the model's ground contact ``touchdown`` does not stop
        it: its first time is recorded (``recorded_events_s``).
    callback:
        ``callback(time_s, fraction_done)`` after each accepted step.
    kernels:
        ``"numba"`` or ``"numpy"``: run with that path instead of the model's own
        (:attr:`NonlinearTether.kernels`; the solution's ``model`` is then the copy).
    """
    if not isinstance(model, NonlinearTether):
        raise InputError("simulate_nonlinear: model must be a NonlinearTether")
    if kernels is not None and kernels != model.kernels:
        model = replace(model, kernels=kernels)
    for e in events:
        if e not in EVENTS:
            raise InputError(f"unknown event {e!r}; choose from {', '.join(EVENTS)}")
    rho = float(rho_infinity)
    if not 0.0 <= rho <= 1.0:
        raise InputError(f"rho_infinity must be in [0, 1], got {rho_infinity!r}")
    h0, h1 = model.horizon_s
    t0, t1 = (h0, h1) if t_span_s is None else (float(t_span_s[0]), float(t_span_s[1]))
    tol_h = 1e-9 * max(1.0, abs(h1))
    if not (h0 - tol_h <= t0 < t1 <= h1 + tol_h):
        raise InputError(f"t_span_s {t_span_s} must be increasing and inside the "
                         f"deployment [{h0:g}, {h1:g}] s")
    require_positive("rtol", rtol)
    require_positive("atol", atol, "m")
    check_nonlinear_run(n=model.n, t0_s=t0, t1_s=t1, step_s=step_s, max_step_s=max_step_s,
                        rows=None if t_eval_s is None else int(np.size(t_eval_s)))
    if isinstance(max_newton, bool) or not isinstance(max_newton, int) or max_newton < 1:
        raise InputError(f"max_newton must be a positive integer, got {max_newton!r}")
    if t_eval_s is not None and not (np.size(t_eval_s) and np.all(np.isfinite(t_eval_s))):
        raise InputError("t_eval_s must be non-empty and finite")
    am = (2.0 * rho - 1.0) / (rho + 1.0)
    af = rho / (rho + 1.0)
    gm = 0.5 - am + af
    bt = 0.25 * (1.0 - am + af) ** 2
    err_c = abs(bt - 1.0 / 6.0)
    hmax = (t1 - t0) if max_step_s is None else require_positive("max_step_s", max_step_s, "s")
    wl = model.problem.tether.working_load_n
    ground = model.has_ground_contact      # the ground carries the tether past touchdown

    q, v = _initial(model, initial, t0)
    n = model.n
    # consistent initial acceleration: R is linear in a with dR/da = M
    R0, M0, _ = model.residual_and_jacobian(t0, q, v, np.zeros_like(q), 1.0, 0.0, 0.0)
    a = solve_banded((KL, KU), M0, -R0.ravel(), check_finite=False).reshape(n, 3)
    t = t0
    if step_s is not None:
        nfix = max(1, math.ceil((t1 - t0) / require_positive("step_s", step_s, "s") - 1e-9))
        h = (t1 - t0) / nfix
    elif first_step_s is not None:
        h = min(float(first_step_s), hmax)
    else:
        h = min(hmax, 1e-2 * (t1 - t0), 1.0)
    steps = [(t, q, v, a)]
    jac = _Jacobian()
    rejected = False
    nsteps = nrej = nnewton = 0
    status, message, event, ev_time, ev_node = 0, "end of the span reached", None, None, None

    # the tensions and the winch reaction of each accepted state, for the events that
    # need them (the output's are computed afterwards, all at once)
    needs_diag = bool({"touchdown", "slack", "working_load"} & set(events))

    def diag_of(tt, qq, vv, aa):
        return model.diagnostics(tt, qq, vv, aa, with_energies=False) if needs_diag \
            else None

    d_prev = diag_of(t, q, v, a)

    def check_events(tt, dd, L):
        if "touchdown" in events and not ground and dd.vertical_winch_n <= 0.0:
            return "touchdown", 0, dd.vertical_winch_n
        if "slack" in events and float(np.min(dd.tension_n)) <= 0.0:
            k = int(np.argmin(dd.tension_n))
            return "slack", k, float(dd.tension_n[k])
        if "working_load" in events and wl is not None and float(np.max(dd.tension_n)) > wl:
            k = int(np.argmax(dd.tension_n))
            return "working_load", k, wl - float(dd.tension_n[k])
        if ("length_floor" in events and length_floor_m is not None
                and L <= length_floor_m):
            return "length_floor", None, L - length_floor_m
        return None

    def g_value(name, dd, L):
        if name == "touchdown":
            return dd.vertical_winch_n
        if name == "slack":
            return float(np.min(dd.tension_n))
        if name == "working_load":
            return wl - float(np.max(dd.tension_n))
        return L - length_floor_m

    recorded: dict[str, float] = {}
    record_touchdown = ground and "touchdown" in events

    def record(tt, hh, d0, d1):
        """Record the first touchdown (vertical winch reaction through 0) in the step
        ``[tt, tt + hh]`` (linear interpolation, as the stopping events)."""
        if not record_touchdown or "touchdown" in recorded or d1.vertical_winch_n > 0.0:
            return
        g0, g1 = d0.vertical_winch_n, d1.vertical_winch_n
        frac = g0 / (g0 - g1) if g0 != g1 and g0 > 0 else 1.0
        recorded["touchdown"] = tt + min(1.0, max(0.0, frac)) * hh

    record(t, 0.0, d_prev, d_prev)
    ev0 = check_events(t, d_prev, model.state_si(t)[0])
    if ev0 is not None:
        event, ev_node = ev0[0], ev0[1]
        status, ev_time = 1, t
        message = f"event {event} at the start (t = {t:g} s)"
    while status == 0 and t < t1 - 1e-12 * max(1.0, abs(t1)):
        h = min(h, t1 - t)
        try:
            q1, v1, a1, its = _step(model, t, h, q, v, a, am, af, gm, bt, rtol, atol,
                                    newton_tol, max_newton, jac)
            nnewton += its
        except _NewtonFailure as fail:
            nnewton += fail.iterations
            nrej += 1
            jac.parts = None               # a fresh tangent for the retry
            rejected = True
            if step_s is not None or h <= min_step_s:
                status, event, ev_time, ev_node = -1, "newton_failure", t, fail.node
                message = (f"Newton failure at t = {t:.6g} s (step {h:.3g} s), node "
                           f"{fail.node}: {fail.cause}")
                break
            h *= 0.25
            continue
        if step_s is None:
            sc = atol + rtol * np.maximum(np.abs(q), np.abs(q1))
            err = float(np.sqrt(np.mean((err_c * h * h * (a1 - a) / sc) ** 2)))
            if not np.isfinite(err):
                err = np.inf
            if err > 1.0:
                nrej += 1
                rejected = True
                h *= max(0.2, 0.9 * err ** (-1.0 / 3.0))
                if h < min_step_s:
                    status, event, ev_time = -1, "step_underflow", t
                    k = int(np.argmax(np.max(np.abs(a1 - a), axis=1)))
                    ev_node = k
                    message = (f"step-size underflow at t = {t:.6g} s; largest error at "
                               f"node {k}")
                    break
                continue
            fac = 5.0 if err == 0.0 else min(5.0, max(0.2, 0.9 * err ** (-1.0 / 3.0)))
            if rejected:
                fac = min(fac, 1.0)        # no growth right after a rejection (Hairer)
            rejected = False
        if not (np.all(np.isfinite(q1)) and np.all(np.isfinite(v1))):
            bad = np.where(~np.all(np.isfinite(q1) & np.isfinite(v1), axis=1))[0]
            status, event, ev_time, ev_node = -1, "non_finite", t + h, int(bad[0])
            message = f"non-finite state at t = {t + h:.6g} s, node {int(bad[0])}"
            break
        t_new = t + h
        d_new = diag_of(t_new, q1, v1, a1)
        hit = check_events(t_new, d_new, model.state_si(t_new)[0])
        record(t, h, d_prev, d_new)
        nsteps += 1
        steps.append((t_new, q1, v1, a1))
        if hit is not None:
            name, node, g1 = hit
            g0 = g_value(name, d_prev, model.state_si(t)[0])
            frac = g0 / (g0 - g1) if g0 != g1 and g0 > 0 else 1.0
            status, event, ev_node = 1, name, node
            ev_time = t + min(1.0, max(0.0, frac)) * h
            where = "" if node is None else f", element/node {node}"
            message = f"event {name} at t = {ev_time:.6g} s{where}"
        t, q, v, a, d_prev = t_new, q1, v1, a1, d_new
        if callback is not None:
            callback(t, (t - t0) / (t1 - t0))
        if step_s is None:
            h = min(hmax, h * fac)

    # ---------------------------------------------------------------- output
    ts = np.array([s[0] for s in steps])
    Q = np.array([s[1] for s in steps])
    V = np.array([s[2] for s in steps])
    A = np.array([s[3] for s in steps])
    if t_eval_s is None:
        te, Qo, Vo, Ao = ts, Q, V, A
    else:
        te = np.asarray(t_eval_s, dtype=float)
        te = te[te <= ts[-1] + 1e-12 * max(1.0, abs(ts[-1]))]
        idx = np.clip(np.searchsorted(ts, te, side="right") - 1, 0, max(0, ts.size - 2))
        if ts.size == 1:
            Qo, Vo, Ao = Q[[0] * te.size], V[[0] * te.size], A[[0] * te.size]
        else:
            hh = (ts[idx + 1] - ts[idx])[:, None, None]
            th = ((te - ts[idx]) / (ts[idx + 1] - ts[idx]))[:, None, None]
            q0_, q1_, v0_, v1_ = Q[idx], Q[idx + 1], V[idx], V[idx + 1]
            h00 = 2 * th**3 - 3 * th**2 + 1
            h10 = th**3 - 2 * th**2 + th
            h01 = -2 * th**3 + 3 * th**2
            h11 = th**3 - th**2
            Qo = h00 * q0_ + h10 * hh * v0_ + h01 * q1_ + h11 * hh * v1_
            Vo = ((6 * th**2 - 6 * th) * q0_ + (3 * th**2 - 4 * th + 1) * hh * v0_
                  + (-6 * th**2 + 6 * th) * q1_ + (3 * th**2 - 2 * th) * hh * v1_) / hh
            Ao = (1 - th) * A[idx] + th * A[idx + 1]
    lengths = np.asarray(model.deployment.state_si(te), dtype=float).reshape(3, te.size)
    tension, winch = _diagnostics_of_states(model, te, lengths, Qo, Vo, Ao)
    energies = model.energies_of_states(te, Qo, Vo)
    if "touchdown" in recorded:
        message += f"; touchdown passed at t = {recorded['touchdown']:.6g} s (ground contact)"
    opts = {"rtol": rtol, "atol": atol, "rho_infinity": rho, "max_step_s": max_step_s,
            "step_s": step_s, "kernels": model.kernels}
    return NonlinearSolution(
        model=model, time_s=te, length_m=lengths[0].copy(),
        position_m=Qo, velocity_m_s=Vo, acceleration_m_s2=Ao,
        tension_n=tension, winch_tension_n=winch[0].copy(),
        vertical_winch_n=winch[1].copy(), winch_angle_deg=winch[2].copy(),
        energies_j=energies, status=status, message=message, event=event,
        event_time_s=ev_time, event_node=ev_node, nsteps=nsteps, nrejected=nrej,
        nnewton=nnewton, options={k: v for k, v in opts.items() if v is not None},
        recorded_events_s=recorded)


def _diagnostics_of_states(model: NonlinearTether, time_s, lengths, q, v, a):
    """:meth:`NonlinearTether.diagnostics` (without energies) of many states at once:
    ``time_s`` (nt,) [s], ``lengths`` the deployment's ``(L, Ldot, Lddot)`` (3, nt) there,
    positions, velocities and accelerations (nt, n, 3). Returns the element tensions
    (nt, n) [N] and the rows winch tension [N], vertical winch tension [N] and winch
    angle from vertical [deg] (3, nt).

    The same terms as one evaluation of the residual, vectorised over the states: the
    tensions (elastic, clipped at slack, plus Kelvin-Voigt on taut elements) and row 0
    (the winch) of the residual, the only one the reaction needs (inertia and transport
    of row 0, element 0's tension and drag, half its weight)."""
    nt = q.shape[0]
    p = model.problem
    tl = p.tether
    L, Ld, Ldd = (np.asarray(x, dtype=float).reshape(nt) for x in lengths)
    nodes = model.mesh.nodes
    ea = model.axial_stiffness_n
    r = np.concatenate([np.zeros((nt, 1, 3)), q], axis=1)
    rv = np.concatenate([np.zeros((nt, 1, 3)), v], axis=1)
    ell, d, dist, tt, stretch = element_geometry(nodes, r, L)      # (nt, n, ...)
    taut = stretch > 1.0
    T = np.where(taut, ea * (stretch - 1.0), 0.0)
    cKV = model.internal_damping_n_s
    if cKV > 0.0:
        rate = (np.sum(tt * np.diff(rv, axis=1), axis=-1) / ell
                - stretch * (Ld / L)[:, None])
        T = T + np.where(taut, cKV * rate, 0.0)
    rho_a = tl.mass_per_length_kg_m
    m01, t01, c01 = model._row0
    R0 = rho_a * ((L * m01)[:, None] * a[:, 0] + (2.0 * Ld * t01)[:, None] * v[:, 0]
                  + ((Ldd * t01) - (Ld * Ld / L) * c01)[:, None] * q[:, 0])
    R0 = R0 - T[:, 0, None] * tt[:, 0]
    if tl.has_drag:                 # element 0's consistent drag load at the winch
        if p.wind is None or getattr(p.wind.field, "steady", False):
            def wind(z):            # one call: no time dependence
                return model.wind(z, float(time_s[0]))
        else:
            def wind(z):
                return np.stack([model.wind(z[i], float(ti)) for i, ti in enumerate(time_s)])
        fa, _ = element_drag_loads(tl, r[:, 0:1], r[:, 1:2], rv[:, 0:1], rv[:, 1:2],
                                   nodes[:1], model.mesh.h[:1], L, Ld, wind,
                                   p.atmosphere.density)
        R0 = R0 - fa[:, 0]
    R0[:, 2] += 0.5 * p.weight_per_length_n_m * ell[:, 0]
    # the winch reaction and the tension there, as NonlinearTether.diagnostics
    Tb, own, angle = winch_state(-R0, q[:, 0], Ld, rho_a, ea)
    return T, np.stack([Tb, own[:, 2], angle])


class _Jacobian:
    """The tangent ``dR/da, dR/dv, dR/dq`` kept between Newton iterations and steps, and
    the banded LU of its combination ``cm dR/da + cg dR/dv + ck dR/dq`` (LAPACK
    ``gbtrf``/``gbtrs``), refactored when the coefficients change (a new step size).

    Modified Newton: the tangent is re-evaluated only when an iteration contracts slowly
    (see :func:`_step`), so most iterations cost one residual and one banded solve.
    """

    def __init__(self) -> None:
        self.parts = None
        self.coef = None
        self.lu = None
        self.fresh = False

    def set(self, parts) -> None:
        self.parts = parts
        self.coef = self.lu = None
        self.fresh = True

    def solve(self, cm: float, cg: float, ck: float, rhs: np.ndarray) -> np.ndarray:
        if self.coef != (cm, cg, ck):
            M, G, K = self.parts
            self.lu = banded_lu_factor(cm * M + cg * G + ck * K)
            self.coef = (cm, cg, ck)
        return banded_lu_solve(self.lu, rhs)


SLOW_CONTRACTION = 0.5
"""Newton with a kept tangent re-evaluates it when an increment shrinks by less than
this factor (a fresh tangent contracts quadratically; a stale one linearly)."""


def _step(model, t, h, q, v, a, am, af, gm, bt, rtol, atol, newton_tol, max_newton, jac):
    """One generalized-alpha step: modified Newton on ``a1`` with the kept tangent
    ``jac`` (re-evaluated at the current iterate when an increment contracts by less
    than :data:`SLOW_CONTRACTION`, or when the kept one fails to converge).
    Returns (q1, v1, a1, iterations)."""
    ta = t + (1.0 - af) * h
    # the deployment at the stage time and at the step's end (the events read it), in
    # one call
    Ls, Lds, Ldds = model.deployment.state_si(np.array([ta, t + h]))
    model._remember_state(t + h, (Ls[1], Lds[1], Ldds[1]))
    model._remember_state(ta, (Ls[0], Lds[0], Ldds[0]))
    cm, cg, ck = 1.0 - am, (1.0 - af) * gm * h, (1.0 - af) * bt * h * h
    qp = q + h * v + ((0.5 - bt) * h * h) * a
    vp = v + ((1.0 - gm) * h) * a
    # predictor: unchanged displacement increment h v (the stiff axial modes are then
    # near their equilibrium; a constant-acceleration predictor would stretch them)
    a1 = (-(0.5 - bt) / bt) * a
    # the scales of the local error test, componentwise: a kept tangent converges
    # linearly, so the iterate must be close on the error test's own scale
    sc = atol + rtol * np.abs(q)
    bilateral = True    # compression allowed until converged, then the true (slack) law
    refresh = jac.parts is None
    jac.fresh = False
    prev = None
    it = 0
    budget, extended = max_newton, False
    while it < budget:
        it += 1
        q1 = qp + (bt * h * h) * a1
        v1 = vp + (gm * h) * a1
        qa = (1.0 - af) * q1 + af * q
        va = (1.0 - af) * v1 + af * v
        aa = (1.0 - am) * a1 + am * a
        try:
            if refresh:
                R, parts, T = model.residual_and_tangent(ta, qa, va, aa, bilateral)
                jac.set(parts)
                refresh = False
            else:
                R, T = model.residual_and_tension(ta, qa, va, aa, bilateral)
        except (InputError, FloatingPointError) as err:
            raise _NewtonFailure(f"residual not evaluable: {err}", None, it) from None
        if not np.isfinite(R).all():
            bad = np.where(~np.all(np.isfinite(R), axis=1))[0]
            raise _NewtonFailure("non-finite residual", int(bad[0]), it)
        try:
            da = jac.solve(cm, cg, ck, -R.ravel()).reshape(-1, 3)
        except (np.linalg.LinAlgError, ValueError) as err:
            raise _NewtonFailure(f"singular Jacobian: {err}", None, it) from None
        if not np.isfinite(da).all():
            if not jac.fresh:
                refresh = True
                continue
            bad = np.where(~np.all(np.isfinite(da), axis=1))[0]
            raise _NewtonFailure("non-finite Newton step", int(bad[0]) if bad.size else None,
                                 it)
        dq = (bt * h * h) * np.abs(da) / sc
        size = float(dq.max())
        stale = not jac.fresh
        if stale and prev is not None and size > prev:
            refresh = True                 # diverging with a kept tangent: discard it
            if not extended:
                budget, extended = budget + max_newton, True
            continue
        a1 = a1 + da
        # the error left after this increment: about theta / (1 - theta) of it for the
        # contraction theta measured in this step
        theta = 1.0 if prev is None else size / prev
        if size <= newton_tol or (theta < 0.5 and theta / (1.0 - theta) * size <= newton_tol):
            if bilateral and (T < 0.0).any():
                bilateral = False          # a compressed element: iterate the slack law
                prev = None
                continue
            return qp + (bt * h * h) * a1, vp + (gm * h) * a1, a1, it
        if stale and prev is not None and size > SLOW_CONTRACTION * prev:
            refresh = True                 # slow: a fresh tangent for the next iteration
        prev = size
        if it == budget and stale and not extended:
            refresh = True                 # one more round with a fresh tangent
            budget, extended = budget + max_newton, True
    k = int(np.argmax(np.max(dq, axis=1)))
    raise _NewtonFailure(f"no convergence in {it} iterations "
                         f"(largest increment at node {k})", k, it)
