"""One self-contained HTML page about a scenario: inputs, verdict, figures, warnings.

:func:`build_report` runs the analyses a deployment planner needs for one scenario and
returns a :class:`Report`; :func:`render_html` turns it into a single HTML page with
every figure embedded as a base64 PNG (no external files, scripts or fonts), and
:func:`write_report` does both. The page shows

* the inputs (SI, with the nondimensional groups of the paper beside them);
* the verdict: stable or unstable over the deployment, the critical time ``t*`` of the
  finite-element model and of the continuum limit, the safe ceiling at the deployment's
  fastest rate and the net lift / buoyancy needed to reach the final length stably;
* the eigenvalue history (real and imaginary parts of the first three eigenvalues);
* the tip response (aerostat deflection, tether inclination, length and rate);
* warnings: the small-angle range of the linear model, runs stopped early, slow
  flutter of descents (as e-folding times).
"""

from __future__ import annotations

import base64
import html
import io
from collections.abc import Sequence
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path

import numpy as np

from . import planning
from .casestudy import OVERRUN, run_case_study
from .errors import InputError
from .plots import eigenvalue_figure, new_figure
from .progress import progress_bar
from .results import atomic_path, check_target, warn_extension
from .scenario import Scenario, deployment_limits_from_scenario, load_scenario

__all__ = ["Verdict", "Report", "build_report", "build_nonlinear_report", "render_html",
           "write_report"]

@dataclass(frozen=True)
class Verdict:
    """Stability of a deployment (all times in seconds from the start, lengths in m).

    Attributes
    ----------
    stable:
        No eigenvalue of the finite-element model reaches the right half-plane
        (divergence) during the deployment. Descents flutter from the start with growth
        rates reported separately as e-folding times.
    critical_time_s, critical_length_m:
        First instant of divergence of the finite-element model and the tether length
        then (``None`` when stable).
    continuum_critical_time_s, continuum_critical_length_m:
        The same for the continuum limit: the first instant the effective base tension
        ``P(0, t) - rhoA Ldot^2`` vanishes (``None`` when it stays positive).
    safe_ceiling_m, safe_ceiling_fe_m:
        Maximum safe elevation at the deployment's fastest pay-out rate: continuum
        divergence length ``L*`` and the finite-element model's
        (:func:`tetherdyn.planning.max_safe_elevation`).
    required_net_lift_n, required_buoyancy_n, required_buoyancy_fe_n:
        Net lift ``F`` and buoyancy ``F_b = F + m g`` whose safe ceiling at that rate is
        the deployment's greatest length (continuum closed form; FE model), from
        :func:`tetherdyn.planning.required_buoyancy`. ``None`` for a deployment that
        never pays out (a reel-in or a hold has no divergence to plan for).
    """

    stable: bool
    critical_time_s: float | None
    critical_length_m: float | None
    continuum_critical_time_s: float | None
    continuum_critical_length_m: float | None
    safe_ceiling_m: float | None
    required_net_lift_n: float | None
    required_buoyancy_n: float | None
    mode: str = "none"
    safe_ceiling_fe_m: float | None = None
    required_buoyancy_fe_n: float | None = None
    caveats: tuple[str, ...] = ()
    target_length_m: float | None = None
    model: str = "linear"

    @property
    def margin_m(self) -> float | None:
        """Safe ceiling (continuum) less the deployment's greatest length [m]."""
        if self.safe_ceiling_m is None or self.target_length_m is None:
            return None
        return self.safe_ceiling_m - self.target_length_m

    @property
    def headline(self) -> tuple[str, str]:
        """``(word, sentence)``: ``STABLE`` / ``UNSTABLE``, qualified by every caveat
        (a run outside the model's range or stopped early is not a plain STABLE)."""
        if self.stable and not self.caveats:
            if self.model == "nonlinear":
                return "STABLE", ("No limit met during the deployment (nonlinear model: "
                                  "touchdown, winch tension, eigenvalues, working load).")
            return "STABLE", "No divergence during the deployment."
        if self.stable:
            return ("STABLE (linear model)", "but " + "; and ".join(self.caveats) + ".")
        mode = self.mode.replace("_", " ")
        sentence = (f"{mode[:1].upper() + mode[1:]} at t* = {self.critical_time_s:.1f} s "
                    f"(tether length {eng(self.critical_length_m, 'm')}).")
        if self.caveats:
            sentence += " Also: " + "; ".join(self.caveats) + "."
        return "UNSTABLE", sentence

    @property
    def css_class(self) -> str:
        """``stable``, ``caution`` (stable with caveats) or ``unstable``."""
        return "unstable" if not self.stable else ("caution" if self.caveats else "stable")


@dataclass(frozen=True)
class Report:
    """Everything :func:`render_html` shows."""

    title: str
    source: str
    inputs: Sequence[tuple[str, str, str]]          # (quantity, value, unit)
    verdict: Verdict
    figures: Sequence[tuple[str, bytes]]            # (caption, PNG bytes)
    warnings: Sequence[str] = field(default_factory=tuple)
    summary: Sequence[tuple[str, str, str]] = field(default_factory=tuple)
    actions: Sequence[str] = field(default_factory=tuple)
    created: str = ""                                # ISO date and time of the analysis
    version: str = ""                                # tetherdyn.__version__
    scenario_text: str = ""                          # the scenario file as read
    verdict_rows: Sequence[tuple[str, str]] = ()     # (quantity, HTML value) instead of
                                                     # the linear model's verdict table
    no_warnings: str = ("None: the response stays within the small-angle range of the "
                        "linear model.")


def eng(x: float | None, unit: str, digits: int = 4) -> str:
    """Engineering spelling of a value in SI ``unit``: ``257.5 kN``, ``9.713 km``,
    ``1.205 kg/m^3`` (no ``2.5753e+05 N``); an em dash for None."""
    if x is None or not np.isfinite(x):
        return "\u2014" if x is None else f"{x} {unit}".rstrip()
    prefixes = {"N": ((1e6, "MN"), (1e3, "kN")), "m": ((1e3, "km"),),
                "kg": ((1e3, "t"),), "J": ((1e9, "GJ"), (1e6, "MJ"), (1e3, "kJ"))}
    for scale, name in prefixes.get(unit, ()):
        if abs(x) >= scale:
            return f"{x / scale:.{digits}g} {name}"
    if x != 0 and (abs(x) >= 1e6 or abs(x) < 1e-3):
        m, e = f"{x:.{digits - 1}e}".split("e")
        m = m.rstrip("0").rstrip(".")
        return f"{m} x 10^{int(e)} {unit}".rstrip()
    return f"{x:.{digits}g} {unit}".rstrip()


# ----------------------------------------------------------------------- analysis
def _png(fig) -> bytes:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    return buf.getvalue()


def _scenario_text(sc: Scenario) -> str:
    """The scenario file's text, or its sections when it was not read from a file."""
    text = sc.text
    if text is None:
        text = "\n".join(f"[{name}] {dict(vals)}" for name, vals in sc.raw.items())
    return text


def build_report(scenario, *, mesh: int | None = None, eigen_points: int = 120,
                 progress: bool = False) -> Report:
    """Analyse ``scenario`` (a path or :class:`~tetherdyn.scenario.Scenario`).

    Parameters
    ----------
    mesh:
        Number of elements instead of the scenario's ``[mesh] elements``.
    eigen_points:
        Instants at which the eigenvalues are computed (equally spaced).
    progress:
        Show a progress bar for the time integration.
    """
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if mesh is not None:
        if not isinstance(mesh, int) or mesh < 2:
            raise InputError(f"mesh must be an integer number of elements >= 2, got {mesh!r}")
        sc = sc.updated({"mesh": {"elements": mesh}})
    if not isinstance(eigen_points, int) or eigen_points < 2:
        raise InputError(f"eigen_points must be an integer >= 2, got {eigen_points!r}")
    if sc["model"]["kind"] == "nonlinear":
        return build_nonlinear_report(sc, progress=progress)
    warnings: list[str] = []

    # -- the run, the eigenvalue history, the FE critical time and the continuum limit:
    #    the case-study analysis (with a [wind] section the forced response in wind,
    #    otherwise the scenario's free response; a divergent run ends shortly after t*)
    with progress_bar(description="simulate", quiet=not progress) as callback:
        cs = run_case_study(sc, eigen_points=eigen_points, callback=callback)
    sol, incl = cs.forced.solution, cs.forced.inclination
    hist, crit, cont = cs.history, cs.critical, cs.continuum
    tether = sol.tether                 # the scenario's model (with the run's tip load)
    s, dep, disc, lumped = tether.system, tether.deployment, tether.disc, tether.lumped_mass
    t0, t1 = dep.horizon_nondim
    cut_short = cs.info["run_overrun_fraction"] > 0
    tt = np.linspace(t0, t1, 4001)
    L, v, _ = dep.state_si(s.time_to_si(tt))
    vmax = float(np.max(v))
    if vmax > 0:                       # a pay-out: ceiling and lift at its fastest rate
        ceiling = planning.max_safe_elevation(s, vmax, elements=disc)
        need = planning.required_buoyancy(s, float(np.max(L)), vmax, elements=disc)
    else:                              # reel-in or hold: nothing diverges, no ceiling
        ceiling = need = None
    t_fe_s = float(crit.time_s - s.time_to_si(t0)) if crit.found else None
    verdict = Verdict(
        stable=not crit.found,
        critical_time_s=t_fe_s,
        critical_length_m=float(crit.length_m) if crit.found else None,
        continuum_critical_time_s=(float(cont.time_s - s.time_to_si(t0)) if cont.found
                                   else None),
        continuum_critical_length_m=float(cont.length_m) if cont.found else None,
        safe_ceiling_m=None if ceiling is None else float(ceiling.continuum_m),
        safe_ceiling_fe_m=None if ceiling is None else float(ceiling.fe_m),
        required_net_lift_n=None if need is None else float(need.net_lift_n),
        required_buoyancy_n=None if need is None else float(need.buoyancy_n),
        required_buoyancy_fe_n=None if need is None else float(need.fe_buoyancy_n),
        mode=crit.kind,
        caveats=tuple(caveats(sc, incl, sol, s.time_to_si(t0))),
        target_length_m=float(np.max(L)) if vmax > 0 else None,
    )

    ts = s.time_to_si(sol.t_nondim - t0)
    tip_m = sol.tip_deflection_m[:, 0]
    limit = incl.limit_deg
    incl_deg = incl.max_deg[:, 0]
    if incl.exceeded:
        warnings.append(
            f"The tether inclination reaches {incl.peak_deg:.3g} deg, beyond the "
            f"small-angle range ({limit:g} deg) of the linear model, from "
            f"t = {incl.first_time_s - s.time_to_si(t0):.1f} s (L = {incl.first_length_m:.0f} m):"
            " results after that are qualitative only."
        )
    if sol.status != 0:
        warnings.append(f"The simulation stopped early at t = {ts[-1]:.1f} s: {sol.message}.")
    efold = hist.efolding_time_s
    if np.any(np.isfinite(efold)) and crit.kind == "flutter":
        k = np.unravel_index(np.argmin(efold), efold.shape)
        warnings.append(
            f"Flutter: the tracked modes grow; the shortest e-folding time is "
            f"{efold[k]:.4g} s (mode {k[1] + 1}, at t = {hist.time_s[k[0]] - hist.time_s[0]:.1f} s,"
            f" length {hist.length_m[k[0]]:.4g} m)."
        )
    if crit.kind == "divergence":
        warnings.append(
            f"Divergence at t = {verdict.critical_time_s:.1f} s (tether length "
            f"{verdict.critical_length_m:.0f} m): the base tension is lost and the tether "
            "buckles from the winch up."
        )

    # -- figures
    figs = []
    # the eigenvalue figure of `tetherdyn stability` (round-off drawn at zero, thinned
    # symlog labels), with the critical time marked
    fig = eigenvalue_figure(hist, si=True,
                            title="Eigenvalue history (quasi-static, first three modes)")
    if crit.found:
        for ax in fig.axes:
            ax.axvline(float(crit.time_s), color="k", ls="--", lw=0.8, label="t* (FE)")
    figs.append(("Eigenvalue history: real part (growth rate) and imaginary part "
                 "(frequency) of the first three eigenvalues.", _png(fig)))

    fig, axs = new_figure(nrows=3, width=7.5, height=6.5, sharex=True)
    axs[0].plot(ts, tip_m, lw=0.8)
    axs[0].set_ylabel("tip deflection [m]")
    axs[0].set_title("Tip (aerostat) response" + (
        f" (run ends {100 * OVERRUN:g} % past t*)" if cut_short else ""))
    axs[1].plot(ts, incl_deg, lw=0.8)
    axs[1].axhline(limit, color="r", ls=":", lw=0.8,
                   label="small-angle limit")
    axs[1].set_ylabel("max inclination [deg]")
    axs[1].legend(fontsize=8)
    axs[2].plot(ts, sol.length_m / 1e3, lw=1.0)
    axs[2].set_ylabel("tether length [km]")
    axs[2].set_xlabel("time since start [s]")
    for ax in axs:
        ax.grid(alpha=0.3)
        if t_fe_s is not None:
            ax.axvline(t_fe_s, color="k", ls="--", lw=0.8)
    figs.append(("Tip response: aerostat deflection, largest tether inclination and the "
                 "tether length (dashed: the finite-element critical time t*).", _png(fig)))

    f = cs.forced
    wind = (f.wind.describe() if f.wind is not None else "none") if "wind" in sc else \
        "none (no [wind] section)"
    aero = (f"{f.model.name} model; added air mass {eng(f.model.added_mass(s), 'kg')}"
            if "wind" in sc else "no aerodynamic load")
    try:
        atmosphere = sc.build_atmosphere(s).describe()
        lift = sc.build_lift(s).describe()
    except InputError as exc:  # pragma: no cover - validated with the scenario
        atmosphere = lift = str(exc)
    L_start = s.length_to_si(dep.length_nondim(t0))
    L_end = s.length_to_si(dep.length_nondim(t1))
    inputs = [
        ("tether mass per length rhoA", f"{s.tether_mass_per_length:g} kg/m", ""),
        ("aerostat mass m", eng(s.aerostat_mass, "kg"), ""),
        ("buoyancy F_b", eng(s.buoyancy, "N"), ""),
        ("net lift F = F_b - m g", eng(s.net_lift, "N"), ""),
        ("aerostat radius r", eng(s.radius, "m"), ""),
        ("gravity g", f"{s.gravity:g} m/s^2", ""),
        ("air density (linear model)", f"{s.air_density:g} kg/m^3", ""),
        ("atmosphere ([atmosphere], nonlinear statics)", atmosphere, ""),
        ("lift ([lift])", lift, ""),
        ("wind ([wind])", wind, ""),
        ("aerodynamics", aero, ""),
        ("reference length L0", eng(s.reference_length, "m"), ""),
        ("wave speed c = sqrt(F / rhoA)", f"{s.wave_speed:.4g} m/s", ""),
        ("Ft = F / (rhoA g L0)", f"{s.Ft:.4g}", "1"),
        ("mt = m / (rhoA L0)", f"{s.mt:.4g}", "1"),
        ("deployment", dep.description or dep.kind, ""),
        ("duration", f"{dep.duration_s:.6g} s", ""),
        ("initial / final length", f"{eng(L_start, 'm')} / {eng(L_end, 'm')}", ""),
        ("largest pay-out rate", f"{vmax:.4g} m/s", ""),
        ("finite elements", f"{disc.n}" + (" (lumped mass)" if lumped else ""), ""),
    ]
    summary = [
        ("largest tip deflection", eng(float(np.max(np.abs(tip_m))), "m"), ""),
        ("largest inclination", f"{incl.peak_deg:.3g} deg", ""),
        ("integration", sol.message, ""),
    ]
    actions = []
    for line in cs.summary().splitlines():    # what case-study prints to act on
        head, _, rest = line.strip().partition(": ")
        if head in ("action", "caution") and rest:
            actions.append(("Caution: " if head == "caution" else "")
                           + rest[0].upper() + rest[1:])
    text = _scenario_text(sc)
    from . import __version__  # noqa: PLC0415 - the package imports this module lazily

    return Report(title=f"tetherdyn report: {Path(sc.source).name}", source=str(sc.source),
                  inputs=inputs, verdict=verdict, figures=figs, warnings=warnings,
                  summary=summary, actions=actions,
                  created=datetime.now().astimezone().isoformat(timespec="seconds"),
                  version=__version__, scenario_text=text)


def build_nonlinear_report(sc: Scenario, *, progress: bool = False) -> Report:
    """The report of a scenario with ``[model] kind = "nonlinear"``: the run of the
    nonlinear tether from its quasi-static state (``tetherdyn simulate``), the first
    limit of the deflected state along the deployment (``tetherdyn stability``), the
    time series, the tether shapes in 2D and 3D."""
    from .nlintegrate import simulate_nonlinear  # noqa: PLC0415 - nonlinear runs only
    from .plots import tether_shapes_figure  # noqa: PLC0415
    from .shapes3d import shapes_3d_figure  # noqa: PLC0415

    model, vd = deployment_limits_from_scenario(sc)
    with progress_bar(description="simulate", quiet=not progress) as callback:
        sol = simulate_nonlinear(model, callback=callback, **sc.nonlinear_integrator_options(model))
    ds = sol.to_dataset()
    p, dep = model.problem, model.deployment
    t0, t1 = model.horizon_s
    r = sol.aerostat_position_m
    blow = np.hypot(r[:, 0], r[:, 1])
    ts = sol.time_s - t0
    max_t = np.maximum(np.max(sol.tension_n, axis=1), sol.winch_tension_n)
    wl = p.tether.working_load_n
    verdict = Verdict(stable=not vd.found,
                      critical_time_s=(vd.time_s - t0) if vd.found else None,
                      critical_length_m=vd.length_m if vd.found else None,
                      continuum_critical_time_s=None, continuum_critical_length_m=None,
                      safe_ceiling_m=vd.length_m if vd.found else None,
                      required_net_lift_n=None, required_buoyancy_n=None,
                      mode=vd.kind if vd.limit == "eigenvalue" else vd.limit,
                      target_length_m=float(np.max(dep.state_si(np.linspace(t0, t1, 2001))[0])),
                      model="nonlinear")
    rows = [("Verdict", html.escape(verdict.headline[0])),
            ("First limit met", html.escape(vd.limit.replace("_", " ")
                                            + (f" ({vd.kind})" if vd.limit == "eigenvalue"
                                               else ""))),
            ("Time of the first limit", _fmt((vd.time_s - t0) if vd.found else None, "s")),
            ("Tether length there", _fmt(vd.length_m if vd.found else None, "m")),
            ("Aerostat altitude there", _fmt(vd.altitude_m if vd.found else None, "m")),
            ("Blow-by there", _fmt(vd.blow_by_m if vd.found else None, "m"))]
    for name, hit in vd.limits.items():
        rows.append((f"Limit '{name.replace('_', ' ')}' first met",
                     html.escape(f"t = {hit.time_s - t0:.1f} s, L = {hit.length_m:.0f} m"
                                 + (" (at the start)" if hit.at_start else ""))
                     if hit.met else "never"))
    rows.append(("Greatest length of the deployment", _fmt(verdict.target_length_m, "m")))
    warnings = []
    if sol.status != 0:
        warnings.append(f"The run stopped at t = {ts[-1]:.1f} s: {sol.message}.")
    if wl is not None and np.any(max_t > wl):
        over = np.flatnonzero(max_t > wl)
        warnings.append(f"The largest tension ({eng(float(np.max(max_t)), 'N')}) exceeds the "
                        f"working load ({eng(wl, 'N')}) from t = {ts[over[0]]:.1f} s to "
                        f"{ts[over[-1]]:.1f} s.")
    actions = []
    if vd.found:
        actions.append(f"Stop the deployment below L = {vd.length_m:.0f} m (t = "
                       f"{vd.time_s - t0:.0f} s), where the {vd.limit.replace('_', ' ')} "
                       "limit is met, or change the buoyancy, rate or wind exposure.")

    figs = []
    fig, axs = new_figure(nrows=4, width=7.5, height=8.0, sharex=True)
    axs[0].plot(ts, r[:, 2], label="altitude")
    axs[0].plot(ts, sol.length_m, "0.5", ls="--", lw=0.8, label="tether length")
    axs[0].set_ylabel("[m]")
    axs[0].legend(fontsize=8)
    axs[1].plot(ts, blow)
    axs[1].set_ylabel("blow-by [m]")
    axs[2].plot(ts, sol.winch_tension_n / 1e3, label="winch")
    axs[2].plot(ts, max_t / 1e3, ls=":", label="largest")
    if wl is not None:
        axs[2].axhline(wl / 1e3, color="r", ls="-.", lw=0.8, label="working load")
    axs[2].set_ylabel("tension [kN]")
    axs[2].legend(fontsize=8)
    axs[3].plot(ts, sol.winch_angle_deg)
    axs[3].set_ylabel("winch angle [deg]")
    axs[3].set_xlabel("time since start [s]")
    for ax in axs:
        ax.grid(alpha=0.3)
        if vd.found:
            ax.axvline(vd.time_s - t0, color="k", ls="--", lw=0.8)
    axs[0].set_title("Nonlinear run: aerostat and winch")
    figs.append(("Nonlinear run: altitude and tether length, blow-by, winch and largest "
                 "tension, tether angle from vertical at the winch (dashed: the first "
                 "limit met).", _png(fig)))
    figs.append(("Tether shapes at five instants (altitude against horizontal distance "
                 "from the winch).", _png(tether_shapes_figure(ds))))
    figs.append(("Tether shapes in 3D at five instants, with their shadows on the ground.",
                 _png(shapes_3d_figure(ds))))
    s = sc.build_system()
    inputs = [
        ("model", "nonlinear elastic tether ([model] kind = nonlinear)", ""),
        ("tether mass per length rhoA", f"{s.tether_mass_per_length:g} kg/m", ""),
        ("tether axial stiffness EA", "inextensible" if p.tether.inextensible
         else eng(p.tether.axial_stiffness_n, "N"), ""),
        ("tether diameter", eng(p.tether.diameter_m, "m"), ""),
        ("tether working load", "none" if wl is None else eng(wl, "N"), ""),
        ("aerostat mass m", eng(s.aerostat_mass, "kg"), ""),
        ("aerostat radius r", eng(s.radius, "m"), ""),
        ("lift", p.aerostat.lift.describe(), ""),
        ("aerostat drag", p.aerostat.drag.describe(), ""),
        ("atmosphere", p.atmosphere.describe(), ""),
        ("wind", "none" if p.wind is None else p.wind.describe(), ""),
        ("deployment", dep.description or dep.kind, ""),
        ("duration", f"{t1 - t0:.6g} s", ""),
        ("finite elements", f"{model.n}" + (" (lumped mass)" if model.lumped_mass else ""),
         ""),
    ]
    summary = [
        ("final altitude", eng(float(r[-1, 2]), "m"), ""),
        ("final blow-by", eng(float(blow[-1]), "m"), ""),
        ("final winch tension", eng(float(sol.winch_tension_n[-1]), "N"), ""),
        ("final winch angle from vertical", f"{float(sol.winch_angle_deg[-1]):.3g} deg", ""),
        ("largest tension", eng(float(np.max(max_t)), "N"), ""),
        ("integration", f"{sol.message} ({sol.nsteps} steps)", ""),
    ]
    text = _scenario_text(sc)
    from . import __version__  # noqa: PLC0415 - the package imports this module lazily

    return Report(title=f"tetherdyn report: {Path(sc.source).name}", source=str(sc.source),
                  inputs=inputs, verdict=verdict, figures=figs, warnings=warnings,
                  summary=summary, actions=actions,
                  created=datetime.now().astimezone().isoformat(timespec="seconds"),
                  version=__version__, scenario_text=text, verdict_rows=rows,
                  no_warnings="None: the run reached the end of the deployment within the "
                              "working load.")


def caveats(sc, incl, sol, t0_s: float) -> list[str]:
    """What qualifies the verdict: the run left the linear model's small-angle range,
    or stopped early (an event, or a failure), each in a few words."""
    out = []
    if incl.exceeded:
        name = Path(sc.source).stem
        out.append(f"outside its small-angle range from {eng(incl.first_length_m, 'm')} "
                   f"(t = {incl.first_time_s - t0_s:.0f} s; {incl.peak_deg:.3g} deg): see the "
                   f"nonlinear statics (tetherdyn case-study {name})")
    if sol.status != 0:
        out.append(f"the simulation stopped early at t = {sol.time_s[-1] - t0_s:.0f} s "
                   f"({sol.message})")
    return out


# ---------------------------------------------------------------------------- HTML
_CSS = """
body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;color:#222}
h1{font-size:1.5em;overflow-wrap:anywhere}
h2{font-size:1.2em;border-bottom:1px solid #ccc;margin-top:1.6em}
p.meta{color:#555;font-size:.9em}
table{border-collapse:collapse;max-width:100%}
td,th{border:1px solid #ccc;padding:.25em .6em;text-align:left;overflow-wrap:anywhere}
td.num{text-align:right;font-variant-numeric:tabular-nums;white-space:nowrap}
.verdict{padding:.8em 1em;border-radius:.4em;font-size:1.15em}
.stable{background:#e3f4e3;border:1px solid #6a6}
.caution{background:#fff4d6;border:1px solid #d9a400}
.unstable{background:#fbe3e3;border:1px solid #c66}
figure{margin:1em 0} figure img{max-width:100%;height:auto} figcaption{font-size:.9em;color:#555}
li.warning{color:#8a4b00}
pre{background:#f6f6f6;border:1px solid #ddd;padding:.6em;overflow-x:auto;font-size:.85em}
"""

# Marks each figure with the width the browser decoded (data-natural-width) and the page
# with the count (data-figures-decoded / -total on <body>); nothing visible.
_CHECK_SCRIPT = """
window.addEventListener('load', function () {
  var imgs = document.querySelectorAll('img'), ok = 0;
  imgs.forEach(function (im) {
    im.setAttribute('data-natural-width', im.naturalWidth);
    if (im.complete && im.naturalWidth > 0) { ok += 1; }
  });
  document.body.setAttribute('data-figures-decoded', ok);
  document.body.setAttribute('data-figures-total', imgs.length);
});
"""


def _fmt(x: float | None, unit: str, digits: int = 5) -> str:
    return "&mdash;" if x is None else html.escape(eng(x, unit, digits))


def render_html(report: Report) -> str:
    """The report as one self-contained HTML page (figures embedded as data URIs)."""
    e = html.escape
    v = report.verdict
    word, sentence = v.headline
    margin = v.margin_m
    rows = [
        ("Verdict", e(word)),
        ("Critical time t* (finite elements)", _fmt(v.critical_time_s, "s")),
        ("Length at t* (finite elements)", _fmt(v.critical_length_m, "m")),
        ("Critical time t* (continuum limit)", _fmt(v.continuum_critical_time_s, "s")),
        ("Length at t* (continuum limit)", _fmt(v.continuum_critical_length_m, "m")),
        ("Safe ceiling at the fastest pay-out rate (continuum)", _fmt(v.safe_ceiling_m, "m")),
        ("Safe ceiling at the fastest pay-out rate (finite elements)",
         _fmt(v.safe_ceiling_fe_m, "m")),
        ("Greatest length of the deployment (the target)", _fmt(v.target_length_m, "m")),
        ("Margin to the target (continuum ceiling - target)",
         "&mdash;" if margin is None else
         e(("+" if margin >= 0 else "") + eng(margin, "m")
           + (" (reachable)" if margin >= 0 else " (short)"))),
        ("Required net lift F to reach the greatest length (continuum)",
         _fmt(v.required_net_lift_n, "N")),
        ("Required buoyancy F_b (continuum)", _fmt(v.required_buoyancy_n, "N")),
        ("Required buoyancy F_b (finite elements)", _fmt(v.required_buoyancy_fe_n, "N")),
    ]
    if report.verdict_rows:
        rows = list(report.verdict_rows)
    meta = [f"Scenario: <code>{e(report.source)}</code>"]
    if report.created:
        meta.append(f"analysed {e(report.created)}")
    if report.version:
        meta.append(f"tetherdyn {e(report.version)}")
    out = [
        "<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
        '<meta name="viewport" content="width=device-width, initial-scale=1">',
        f"<title>{e(report.title)}</title>", f"<style>{_CSS}</style>", "</head><body>",
        f"<h1>{e(report.title)}</h1>",
        f'<p class="meta" id="meta">{" &middot; ".join(meta)}</p>',
        "<h2>Verdict</h2>",
        f'<div id="verdict" class="verdict {v.css_class}">'
        f"<strong>{e(word)}</strong> &mdash; {e(sentence)}</div>",
    ]
    if report.actions:
        out += ["<h2>Recommended action</h2>", '<ul id="actions">']
        out += [f"<li>{e(a)}</li>" for a in report.actions]
        out += ["</ul>"]
    out += ['<table id="verdict-table">']
    out += [f"<tr><th>{e(k)}</th><td class=\"num\">{val}</td></tr>" for k, val in rows]
    out += ["</table>", "<h2>Warnings</h2>"]
    if report.warnings:
        out += ['<ul id="warnings">']
        out += [f'<li class="warning">{e(w)}</li>' for w in report.warnings]
        out += ["</ul>"]
    else:
        out += [f'<p id="warnings">{e(report.no_warnings)}</p>']
    out += ["<h2>Inputs</h2>", '<table id="inputs"><tr><th>quantity</th><th>value</th>'
            "<th>unit</th></tr>"]
    out += [f"<tr><td>{e(q)}</td><td>{e(val)}</td><td>{e(u)}</td></tr>"
            for q, val, u in report.inputs]
    out += ["</table>"]
    if report.summary:
        out += ["<h2>Response summary</h2>", '<table id="summary">']
        out += [f"<tr><td>{e(q)}</td><td class=\"num\">{e(val)}</td><td>{e(u)}</td></tr>"
                for q, val, u in report.summary]
        out += ["</table>"]
    out += ["<h2>Figures</h2>"]
    for k, (caption, png) in enumerate(report.figures, start=1):
        b64 = base64.b64encode(png).decode("ascii")
        out += [f'<figure id="figure-{k}"><img alt="{e(caption)}" '
                f'src="data:image/png;base64,{b64}">',
                f"<figcaption>Figure {k}. {e(caption)}</figcaption></figure>"]
    if report.scenario_text:
        out += ["<h2>Scenario</h2>", f'<pre id="scenario-text">{e(report.scenario_text)}</pre>']
    out += [f"<script>{_CHECK_SCRIPT}</script>", "</body></html>", ""]
    return "\n".join(out)


def write_report(scenario, path: str | Path, *, mesh: int | None = None,
                 eigen_points: int = 120, progress: bool = False) -> Path:
    """Build the report of ``scenario`` and write it to ``path`` (HTML); return the path."""
    p = Path(path)
    check_target(p, claim=False)  # refuse before the work, not after it
    warn_extension(p, "HTML", (".html", ".htm"))
    rep = build_report(scenario, mesh=mesh, eigen_points=eigen_points, progress=progress)
    with atomic_path(p) as tmp:
        tmp.write_text(render_html(rep), encoding="utf-8")
    return p
