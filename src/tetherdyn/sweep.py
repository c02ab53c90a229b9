"""Resonance sweeps: the tip response to harmonic gusts over a deployment (Figs. 14-15).

For a list of gust angular frequencies ``w_j`` a uniform gust ``u = U sin(w_j t)`` acts
on the aerostat during one deployment. All frequencies share ``M(t)``, ``G(t)`` and
``K(t)``, so they are advanced together as the ``k`` columns of one integration (one
tridiagonal factorisation per step for all of them); each column has its own tip force.
From the tip deflection of each column the sweep extracts the response envelope
(:func:`tetherdyn.envelope.envelope`), a surface over time and frequency, and sets it
beside the first natural frequencies ``w_i(t)`` of the quasi-static eigenvalue analysis
(:mod:`tetherdyn.stability`) and the resonance times ``t*`` at which each ``w_i``
crosses each gust frequency.

When a steady wind is present, one extra column without the gust gives the steady
response, and the envelope is taken of the difference (the gust's own response, since
the model is linear).

Units: the API takes SI (frequencies in rad/s, amplitude in m/s); results carry both the
nondimensional and the SI values.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import xarray as xr

from . import stability
from .deployment import Deployment
from .envelope import envelope as _envelope
from .errors import InputError, IntegrationError, TetherdynError, require_finite
from .integrate import Solution, kernel_name, simulate
from .model import Tether, TipLoad
from .results import cf_attrs, netcdf_attrs, time_coords
from .wind import AeroModel, UniformGust, WindField, inclination, tip_load

__all__ = [
    "SweepResult",
    "frequency_sweep",
    "frozen_frequencies_nondim",
    "crossing_times",
]


@dataclass(frozen=True, eq=False)
class SweepResult:
    """A resonance sweep: SI properties over nondimensional arrays (``to_dataset``
    labels both).

    ``frequencies_rad_s`` (k,) gust angular frequencies; ``time_s`` (nt,) output times;
    ``tip_deflection_m`` (nt, k) tip deflection of each column (gust response only, the
    steady response removed when there is one); ``envelope_m`` (nt, k) its envelope
    (NaN where undefined: before the first and after the last peak); ``energy_j``
    (nt, k) total energy; ``eigen_times_s`` (ne,) and ``natural_frequencies_rad_s``
    (ne, modes); ``resonance_times_s`` (k, modes) first crossing of ``w_i(t) = w_j``
    (NaN if none); ``solution`` the integration (all columns, the steady column last if
    any). The same arrays in the paper's variables carry ``_nondim`` names.
    """

    deployment: Deployment
    frequencies_nondim: np.ndarray
    amplitude_m_s: float
    t_nondim: np.ndarray
    length_nondim: np.ndarray
    tip_nondim: np.ndarray
    envelope_nondim: np.ndarray
    energy_nondim: np.ndarray
    eigen_times_nondim: np.ndarray
    natural_nondim: np.ndarray
    resonance_times_nondim: np.ndarray
    solution: Solution | None = None
    info: dict = field(default_factory=dict)
    peak_inclination_deg: np.ndarray | None = None
    inclination_limit_deg: float = 5.0

    @property
    def system(self):
        """The system of the sweep."""
        return self.deployment.system

    @property
    def frequencies_rad_s(self) -> np.ndarray:
        """Gust angular frequencies [rad/s] (k,)."""
        return self.system.frequency_to_si(self.frequencies_nondim)

    @property
    def time_s(self) -> np.ndarray:
        """Output times [s] (nt,)."""
        return self.system.time_to_si(self.t_nondim)

    @property
    def length_m(self) -> np.ndarray:
        """Tether length [m] (nt,)."""
        return self.system.length_to_si(self.length_nondim)

    @property
    def tip_deflection_m(self) -> np.ndarray:
        """Gust response of the aerostat [m] (nt, k)."""
        return self.system.length_to_si(self.tip_nondim)

    @property
    def envelope_m(self) -> np.ndarray:
        """Envelope of the gust response [m] (nt, k)."""
        return self.system.length_to_si(self.envelope_nondim)

    @property
    def energy_j(self) -> np.ndarray:
        """Total energy [J] (nt, k)."""
        return self.system.energy_to_si(self.energy_nondim)

    @property
    def eigen_times_s(self) -> np.ndarray:
        """Instants of the eigen-analysis [s] (ne,)."""
        return self.system.time_to_si(self.eigen_times_nondim)

    @property
    def natural_frequencies_rad_s(self) -> np.ndarray:
        """Natural angular frequencies [rad/s] (ne, modes)."""
        return self.system.frequency_to_si(self.natural_nondim)

    @property
    def resonance_times_s(self) -> np.ndarray:
        """First times [s] at which a natural frequency meets each gust (k, modes)."""
        return self.system.time_to_si(self.resonance_times_nondim)

    @property
    def warning(self) -> str | None:
        """One line when some column leaves the small-angle range, else None."""
        p = self.peak_inclination_deg
        if p is None or not np.any(p > self.inclination_limit_deg):
            return None
        bad = p > self.inclination_limit_deg
        return (f"warning: {int(bad.sum())} of {p.size} gust frequencies drive the tether "
                f"beyond the small-angle limit {self.inclination_limit_deg:g} deg (up to "
                f"{float(p.max()):.3g} deg); the linear response scales with the gust "
                "amplitude, lower it for physical offsets")

    def to_dataset(self, *, scenario_text: str | None = None):
        """The sweep as a labelled ``xarray.Dataset`` (NetCDF-ready, CF-1.10).

        Dimensions ``time`` (indexed in seconds; ``tbar`` the nondimensional time),
        ``frequency`` (indexed by the gust angular frequency in rad/s), ``eigen_time``
        (the instants of the eigen-analysis, indexed in seconds) and ``mode``.
        ``scenario_text``, the scenario file's text, is kept as an attribute.
        """
        s = self.deployment.system

        def var(dims, data, units, name):
            return xr.Variable(dims, np.asarray(data), {"units": units, "long_name": name})

        rt = self.resonance_times_nondim
        ds = xr.Dataset(
            data_vars={
                "envelope": var(("time", "frequency"), self.envelope_nondim, "1",
                                "tip-response envelope / L0"),
                "envelope_m": var(("time", "frequency"), s.length_to_si(self.envelope_nondim), "m",
                                  "tip-response envelope"),
                "tip_deflection_m": var(("time", "frequency"), s.length_to_si(self.tip_nondim), "m",
                                        "aerostat deflection due to the gust"),
                "total_energy": var(("time", "frequency"), self.energy_nondim, "1",
                                    "total energy / (F L0)"),
                "length_m": var(("time",), self.length_m, "m", "tether length"),
                "natural_frequency": var(("eigen_time", "mode"), self.natural_nondim, "1",
                                         "natural angular frequency w L0 / c"),
                "natural_frequency_rad_s": var(("eigen_time", "mode"),
                                               s.frequency_to_si(self.natural_nondim), "rad/s",
                                               "natural angular frequency"),
                "resonance_time": var(("frequency", "mode"), rt, "1",
                                      "time t* at which mode i crosses the gust frequency"),
                "resonance_time_s": var(("frequency", "mode"), s.time_to_si(rt), "s",
                                        "resonance time t*"),
                "resonance_length_m": var(
                    ("frequency", "mode"),
                    np.where(np.isfinite(rt),
                             s.length_to_si(self.deployment.length_nondim(np.nan_to_num(
                                 rt, nan=self.deployment.horizon_nondim[0]))), np.nan),
                    "m", "tether length at the resonance time"),
                "peak_inclination_deg": var(("frequency",), self.peak_inclination_deg
                                            if self.peak_inclination_deg is not None
                                            else np.full(self.frequencies_nondim.size, np.nan),
                                            "deg", "largest tether inclination"),
                "peak_envelope_m": var(("frequency",),
                                       s.length_to_si(_nanmax0(self.envelope_nondim)), "m",
                                       "largest envelope over the deployment"),
            },
            coords={
                **time_coords(s.time_to_si(self.t_nondim), self.t_nondim),
                "frequency": var(("frequency",), s.frequency_to_si(self.frequencies_nondim),
                                 "rad/s", "gust angular frequency"),
                "frequency_nondim": var(("frequency",), self.frequencies_nondim, "1",
                                        "gust angular frequency w L0 / c"),
                "frequency_rad_s": var(("frequency",), s.frequency_to_si(self.frequencies_nondim),
                                       "rad/s", "gust angular frequency"),
                **time_coords(s.time_to_si(self.eigen_times_nondim), dim="eigen_time",
                              long_name="time of the eigenvalue analysis"),
                "mode": var(("mode",), np.arange(1, self.natural_nondim.shape[1] + 1), "1",
                            "mode number"),
            },
            attrs={**cf_attrs("tetherdyn resonance sweep",
                              created_by="tetherdyn.sweep.SweepResult.to_dataset",
                              scenario_text=scenario_text),
                   "gust_amplitude_m_s": float(self.amplitude_m_s)},
        )
        ds.attrs.update(netcdf_attrs(s.as_attrs(), prefix="system."))
        ds.attrs.update(netcdf_attrs(self.deployment.as_attrs()))
        ds.attrs.update(netcdf_attrs(self.info))
        ds.attrs["inclination_warning"] = self.warning or ""
        ds.attrs["inclination_limit_deg"] = float(self.inclination_limit_deg)
        return ds


def _peak_inclination(sol: Solution) -> np.ndarray:
    """Largest element inclination [deg] over the run, per column (k,)."""
    peak = _PeakInclination(sol.disc.mesh.nodes, sol.tether.deployment)
    peak(sol.t_nondim, sol.q_nondim, None)
    return peak.degrees()


class _PeakInclination:
    """Running maximum of the element inclinations over blocks of output rows (an
    ``observer`` of :func:`tetherdyn.integrate.simulate`): the sweep's peak inclinations
    without keeping the states."""

    def __init__(self, nodes: np.ndarray, deployment: Deployment):
        self.nodes, self.deployment, self.peak = nodes, deployment, None

    def __call__(self, t, q, v) -> None:
        if q.shape[0] == 0:
            return
        ell = self.deployment.length_nondim(t)
        # by blocks of output times: the same maxima without (nt, n, k) temporaries
        step = max(1, 2**20 // max(1, q[0].size))
        for i in range(0, q.shape[0], step):
            m = np.abs(inclination(q[i:i + step], self.nodes, ell[i:i + step])).max(axis=(0, 1))
            self.peak = m if self.peak is None else np.maximum(self.peak, m)

    def degrees(self) -> np.ndarray:
        return np.degrees(self.peak)


def _columns(w_si: np.ndarray, cols) -> str:
    """The columns ``cols`` of a sweep in words: their gust frequencies [rad/s] (index
    ``k``, past the gusts, is the steady-wind column)."""
    cols = [int(c) for c in np.atleast_1d(cols)]
    words = [f"{w_si[c]:.6g} rad/s" if c < w_si.size else "the steady wind alone"
             for c in cols[:6]]
    more = f" and {len(cols) - 6} more" if len(cols) > 6 else ""
    what = "the gust frequency" if len(cols) == 1 else "the gust frequencies"
    return f"{what} {', '.join(words)}{more}"


def _failing(sol: Solution, cols: np.ndarray) -> np.ndarray:
    """The columns of a failed run to name: those whose last recorded tip deflection is
    not finite, else the one of largest deflection (an explosion or a step underflow)."""
    tip = sol.tip_nondim
    if tip.shape[0] == 0:
        return cols
    last = tip[-1]
    bad = ~np.isfinite(last)
    if bad.any():
        return cols[bad]
    return cols[[int(np.argmax(np.abs(last)))]] if last.size > 1 else cols


def _nanmax0(a: np.ndarray) -> np.ndarray:
    fin = np.where(np.isfinite(a), a, -np.inf)
    m = fin.max(axis=0)
    return np.where(np.isfinite(m), m, np.nan)


# -------------------------------------------------------------------- eigenvalues
DENSE_SWEEP_MAX = 64
"""Largest number of unknowns whose frozen frequencies a sweep finds densely."""


def frozen_frequencies_nondim(tether: Tether, t_nondim, *, modes: int = 3) -> np.ndarray:
    """First ``modes`` natural angular frequencies (nondimensional) of ``tether`` frozen
    at nondimensional times ``t_nondim``: the imaginary parts of the quasi-static
    eigenvalues (:func:`tetherdyn.stability.eigenvalues`), increasing; ``(nt, modes)``.
    """
    t = np.asarray(t_nondim, dtype=float)
    # The modes are continued by Newton between full solves (stability.eigenvalues);
    # those full solves (the first instant, any fallback) are dense up to
    # DENSE_SWEEP_MAX unknowns: about 3x faster than shift-invert ARPACK at 50
    # elements, the same frequencies to its tolerance (5e-11)
    method = "dense" if tether.n <= DENSE_SWEEP_MAX else "auto"
    hist = stability.eigenvalues(tether, tether.system.time_to_si(t), k=modes, vectors=False,
                                 method=method)
    w = np.sort(np.abs(hist.lam_nondim.imag), axis=-1)
    return w[..., :modes]


def crossing_times(t: np.ndarray, curve: np.ndarray, level) -> np.ndarray:
    """First time at which ``curve(t)`` crosses each ``level`` (linear interpolation).

    ``curve`` (nt,) or (nt, m); ``level`` (k,). Returns (k,) or (k, m), NaN where the
    curve never reaches the level.
    """
    t = np.asarray(t, dtype=float)
    c = np.asarray(curve, dtype=float)
    one = c.ndim == 1
    c = c.reshape(t.size, -1)
    lev = np.atleast_1d(np.asarray(level, dtype=float))
    d = c[None, :, :] - lev[:, None, None]                      # (k, nt, m)
    s = np.sign(d)
    change = (s[:, :-1, :] * s[:, 1:, :] <= 0) & ~((d[:, :-1, :] == 0) & (d[:, 1:, :] == 0))
    out = np.full((lev.size, c.shape[1]), np.nan)
    has = change.any(axis=1)
    i = np.argmax(change, axis=1)                                # (k, m)
    kk, mm = np.nonzero(has)
    ii = i[kk, mm]
    d0, d1 = d[kk, ii, mm], d[kk, ii + 1, mm]
    frac = np.where(d1 != d0, d0 / (d0 - d1), 0.0)
    out[kk, mm] = t[ii] + frac * (t[ii + 1] - t[ii])
    return out[:, 0] if one else out


# -------------------------------------------------------------------------- sweep
def frequency_sweep(
    tether: Tether,
    frequencies_rad_s,
    *,
    amplitude_m_s: float,
    model: AeroModel | None = None,
    steady_wind: WindField | None = None,
    deflection_m: np.ndarray | None = None,
    velocity_m_s: np.ndarray | None = None,
    modes: int = 3,
    eigen_points: int = 200,
    stability_added_mass: bool = True,
    envelope_method: str = "peaks",
    batched: bool = True,
    output_points: int | None = None,
    t_span_s: tuple[float, float] | None = None,
    method: str | None = None,
    step_s: float | None = None,
    rtol: float = 1e-6,
    atol: float = 1e-12,
    adaptive: bool = False,
    steps_per_period: float = 32.0,
    inclination_limit_deg: float = 5.0,
    keep_solution: bool = True,
    kernels: str | None = None,
    callback=None,
) -> SweepResult:
    """Tip response to uniform gusts ``amplitude sin(w t)`` for each ``w`` in ``frequencies``.

    Parameters
    ----------
    tether:
        The model (deployment, mesh, mass lumping); its tip load is replaced by the
        gusts' (and the steady wind's) load.
    frequencies_rad_s:
        Gust angular frequencies [rad/s], shape (k,).
    amplitude_m_s:
        Gust amplitude [m/s].
    model:
        Aerodynamic model (default "paper"); "drag" is refused (its damping depends on
        the wind, so columns could not share the matrices).
    steady_wind:
        Optional steady field added to every column; its response is removed before the
        envelope.
    deflection_m, velocity_m_s:
        Initial state (n,) [m, m/s] shared by all columns (default: at rest, undeflected).
    modes, eigen_points:
        Natural frequencies computed and the number of instants of the analysis.
    stability_added_mass:
        Include the aerodynamic added mass and damping in the eigenvalue analysis (the
        integration always includes them).
    envelope_method:
        ``"peaks"`` or ``"hilbert"`` (:func:`tetherdyn.envelope.envelope`).
    batched:
        Advance all frequencies as columns of one integration (True) or one by one.
    output_points:
        Number of output times (default: at least 24 per period of the fastest gust).
    adaptive, steps_per_period:
        Step choice. By default (``adaptive=False``, no ``dt``) the step is fixed at
        ``1 / steps_per_period`` of the shortest period among the gusts and the first
        natural frequency over the deployment: a gust switched on at ``t = 0`` kicks
        every mode, and an error-controlled step would then follow modes far above the
        gusts for the whole run. The A-stable, symplectic default scheme keeps those
        unresolved modes bounded (they carry little tip motion); the resolved response
        has a phase error of about ``(w dt)^4 / 4320`` per step for the 4th-order Gauss
        scheme (3e-7 at 32 steps per period). ``adaptive=True`` uses ``rtol``/``atol``.
    t_span_s, method, step_s, rtol, atol, callback:
        Passed to :func:`tetherdyn.integrate.simulate` (SI).
    inclination_limit_deg:
        Small-angle limit [deg] of the warning (:attr:`SweepResult.warning`).
    keep_solution:
        Keep the batched integration (every node of every column at every output time)
        as :attr:`SweepResult.solution`. ``False`` records only the tip and the energies
        (:func:`tetherdyn.integrate.simulate` with ``record="tip"``; the peak
        inclinations are reduced block by block): the same results in a fraction of
        the memory, ``solution`` None.
    kernels:
        ``"numpy"`` or ``"numba"``, as in :func:`tetherdyn.integrate.simulate`; None:
        ``$TETHERDYN_KERNELS`` when set, else ``"numpy"``. The batched sweep advances
        one column per frequency in every step; with that many right-hand sides
        LAPACK's banded solve is as fast as the compiled step (equal CPU time on the
        fig14 sweep) and the compiler's ~110 MB stay unloaded.
    """
    if not isinstance(tether, Tether):
        raise InputError("frequency_sweep: the first argument must be a Tether")
    model = model if model is not None else AeroModel("paper")
    deployment = tether.deployment
    disc = tether.disc
    s = deployment.system
    w_si = np.atleast_1d(np.asarray(frequencies_rad_s, dtype=float))
    if w_si.ndim != 1 or w_si.size == 0 or not np.all(np.isfinite(w_si)) or np.any(w_si <= 0):
        raise InputError("sweep: frequencies must be a non-empty list of positive numbers "
                         "[rad/s]")
    amp = require_finite("amplitude_m_s", amplitude_m_s)
    if model.name == "drag":
        raise InputError("sweep: the 'drag' model's damping depends on the wind at the "
                         "aerostat; use 'paper' or 'inviscid' for sweeps")
    if modes < 1 or eigen_points < 2:
        raise InputError("sweep: needs modes >= 1 and eigen_points >= 2")
    k = w_si.size
    with_steady = steady_wind is not None
    amps = np.full(k + with_steady, amp)
    ws = np.concatenate([w_si, [0.0]]) if with_steady else w_si
    if with_steady:
        amps[-1] = 0.0
    t0, t1 = (deployment.horizon_nondim if t_span_s is None
              else tuple(float(s.time_to_nondim(x)) for x in t_span_s))
    wn = s.frequency_to_nondim(w_si)
    if output_points is None:
        output_points = int(max(2001, np.ceil(24 * wn.max() * (t1 - t0) / (2 * np.pi)) + 1))
    t_eval = np.linspace(t0, t1, int(output_points))
    n = disc.n
    q0 = np.zeros(n) if deflection_m is None else np.asarray(deflection_m, float).reshape(n)
    v0 = np.zeros(n) if velocity_m_s is None else np.asarray(velocity_m_s, float).reshape(n)
    opts = dict(t_span_s=(float(s.time_to_si(t0)), float(s.time_to_si(t1))),
                t_eval_s=s.time_to_si(t_eval), rtol=rtol, atol=atol, slope_limit_rad=None,
                kernels=kernel_name(kernels, fallback="numpy"))
    if method is not None:
        opts["method"] = method
    if step_s is not None:
        opts["step_s"] = step_s

    te = np.linspace(t0, t1, int(eigen_points))
    load0 = tip_load(model, UniformGust(0.0, 1.0), deployment)
    frozen = tether.with_load(
        TipLoad(added_mass_kg=load0.added_mass_kg,
                damping_n_s_m=(load0.damping_n_s_m if not callable(load0.damping_n_s_m)
                               else load0.damping_n_s_m(float(s.time_to_si(t0)))))
        if stability_added_mass else TipLoad())
    nat = frozen_frequencies_nondim(frozen, te, modes=modes)
    if step_s is None and not adaptive:
        if not steps_per_period > 0:
            raise InputError("sweep: steps_per_period must be positive")
        w_fast = max(float(wn.max()), float(np.max(nat[:, 0])))
        opts["step_s"] = float(s.time_to_si(2.0 * np.pi / (steps_per_period * w_fast)))

    def run(cols, cb, keep):
        a, w = amps[cols], ws[cols]
        gust = UniformGust(a, w)
        wind = gust if steady_wind is None else steady_wind + gust
        kk = a.size
        peak = _PeakInclination(disc.mesh.nodes, deployment)
        try:
            sol = simulate(tether.with_load(tip_load(model, wind, deployment)),
                           np.repeat(q0[:, None], kk, axis=1),
                           np.repeat(v0[:, None], kk, axis=1),
                           callback=cb, record="states" if keep else "tip",
                           observer=peak, **opts)
        except TetherdynError:
            raise
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as exc:
            raise IntegrationError(f"sweep: the integration of {_columns(w_si, cols)} failed: "
                                   f"{type(exc).__name__}: {exc}") from exc
        if sol.status < 0:
            raise IntegrationError(f"sweep: the integration of "
                                   f"{_columns(w_si, _failing(sol, cols))} failed: "
                                   f"{sol.message}")
        return sol, peak.degrees() if peak.peak is not None else np.full(kk, np.nan)

    if batched:
        sol, peak = run(np.arange(amps.size), callback, keep_solution)
        tip_all, energy_all = sol.tip_nondim, sol.total_nondim
        t_out = sol.t_nondim
        if not keep_solution:
            sol = None
    else:
        tips, ens, peaks, sol = [], [], [], None
        for j in range(amps.size):
            cb = None
            if callback is not None:
                def cb(t, f, j=j):
                    callback(t, (j + f) / amps.size)
            sj, pj = run(np.array([j]), cb, False)
            tips.append(sj.tip_nondim[:, 0])
            ens.append(sj.total_nondim[:, 0])
            peaks.append(pj[0])
            t_out = sj.t_nondim
        tip_all, energy_all = np.column_stack(tips), np.column_stack(ens)
        peak = np.array(peaks)
    tip = tip_all[:, :k] - (tip_all[:, k:] if with_steady else 0.0)
    env = np.full_like(tip, np.nan)
    for j in range(k):
        try:
            env[:, j] = _envelope(t_out, tip[:, j], method=envelope_method)
        except InputError:
            pass    # fewer than two half-cycles: envelope undefined for this column
    rt = crossing_times(te, nat, wn)
    info = {"aero_model": model.name, "batched": int(batched), "elements": n,
            "step": (float(s.time_to_nondim(opts["step_s"])) if "step_s" in opts
                     else np.nan),
            "stability_added_mass": int(stability_added_mass),
            "envelope_method": envelope_method, "columns": int(amps.size)}
    return SweepResult(deployment=deployment, frequencies_nondim=wn, amplitude_m_s=amp,
                       t_nondim=t_out, length_nondim=deployment.length_nondim(t_out),
                       tip_nondim=tip, envelope_nondim=env, energy_nondim=energy_all[:, :k],
                       eigen_times_nondim=te, natural_nondim=nat, resonance_times_nondim=rt,
                       solution=sol if batched and keep_solution else None, info=info,
                       peak_inclination_deg=peak[:k], inclination_limit_deg=inclination_limit_deg)
