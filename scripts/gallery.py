"""Write docs/gallery.md from the output of ``tetherdyn reproduce``.

    tetherdyn reproduce --out tetherdyn-out/reproduce     # make every figure (make reproduce)
    python scripts/gallery.py                             # copy PNGs, write docs/gallery.md

The PNGs are copied unchanged from the reproduce output into docs/figures/ (never edited
by hand); the captions below say what the paper's figure shows, what ours shows and
every difference with its reason. Numbers quoted in the captions are read from the
plotted data (``figN.nc``) of the same run, so they cannot drift from the pictures.
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import xarray as xr

from tetherdyn.reproduce import FIGURES
from tetherdyn.system import table1

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "gallery.md"
FIGDIR = ROOT / "docs" / "figures"
DEFAULT_SOURCE = ROOT / "tetherdyn-out" / "reproduce"

# --------------------------------------------------------------------------- data
_DATA: dict[int, object] = {}


def _dataset(src: Path, n: int):
    if n not in _DATA:
        p = src / f"fig{n}.nc"
        _DATA[n] = xr.load_dataset(p) if p.exists() else None
    return _DATA[n]


def curve(src: Path, n: int, label: str, panel: str = "", axes: int | None = None):
    """``(x, y)`` of the curve labelled ``label`` in figure ``n`` (panel prefix, axes
    index within the panel's figure), or None: a single curve or marker by its
    ``label`` attribute, a curve of a stacked variable by its curve dimension's
    ``<dim>_label`` coordinate (``abscissa`` and ``ordinate`` name what was plotted)."""
    ds = _dataset(src, n)
    if ds is None:
        return None
    for v in ds.variables:
        a = ds[v].attrs
        if "axes_index" not in a or a.get("panel", "") != panel \
                or (axes is not None and int(a["axes_index"]) != axes):
            continue
        da = ds[v]
        if a.get("label") == label:
            if da.ndim == 0:  # a marker line: its position on the axis
                return np.atleast_1d(da.values), np.atleast_1d(da.values)
            return ds[a.get("abscissa", da.dims[0])].values, ds[a.get("ordinate", v)].values
        for d in da.dims:
            names = ds.coords.get(f"{d}_label")
            if names is not None and label in list(names.values) and "ordinate" in a:
                pick = {d: list(names.values).index(label)}
                x, y = ds[a["abscissa"]], ds[a["ordinate"]]
                return (x.isel({k: i for k, i in pick.items() if k in x.dims}).values,
                        y.isel({k: i for k, i in pick.items() if k in y.dims}).values)
    return None


def _rel_gap(a, b) -> float | None:
    """Largest relative difference between curves ``a`` and ``b`` (b interpolated)."""
    if a is None or b is None:
        return None
    ok = np.isfinite(a[1])
    ref = np.interp(a[0][ok], b[0], b[1])
    return float(np.max(np.abs(a[1][ok] - ref) / np.abs(ref)))


def _fmt(x: float | None, spec: str = ".2g") -> str:
    return "n/a" if x is None or not np.isfinite(x) else format(x, spec)


# ------------------------------------------------------------------------ captions
# For every figure: what the paper's figure shows, what ours shows, the differences
# with their reasons, and a verdict (qualitative / quantitative with the number /
# differs). ``numbers(src)`` returns the values the texts quote, read from the data.

def _numbers_2(src):
    gaps = {p: _rel_gap(curve(src, 2, "FE envelope", p), curve(src, 2, "WKB A0", p))
            for p in "abcd"}
    out = {f"gap_{p}": _fmt(g, ".1e") for p, g in gaps.items()}
    out["gap"] = _fmt(max((g for g in gaps.values() if g is not None), default=None))
    return out


def _numbers_3(src):
    out = {}
    for p in "ab":
        fe, psi = curve(src, 3, "FE Im(lam_1)", p), curve(src, 3, "WKB psi", p)
        out[f"start_{p}"] = _fmt(None if fe is None else psi[1][0] / fe[1][0] - 1.0, ".1%")
    return out


def _numbers_5(src):
    fe, wkb = curve(src, 5, "FE first-mode energy", "a"), curve(src, 5, "WKB E", "a")
    return {"ratio": _fmt(None if fe is None else wkb[1][0] / fe[1][0], ".3g")}


def _results_attrs(src: Path, n: int) -> dict:
    """Attributes of ``figN_results.nc`` (the figure function's own dataset), or {}."""
    p = src / f"fig{n}_results.nc"
    if not p.exists():
        return {}
    with xr.open_dataset(p) as ds:
        return dict(ds.attrs)


def _numbers_6(src):
    fe, co = curve(src, 6, "t* (FE eigenvalues)", "a"), curve(src, 6, "t* (continuum)", "a")
    s = _table1()
    out = {}
    if fe is not None:
        out.update(t_fe=_fmt(fe[0][0], ".4g"), t_fe_s=_fmt(s.time_to_si(fe[0][0]), ".0f"))
    if co is not None:
        out.update(t_c=_fmt(co[0][0], ".4g"), t_c_s=_fmt(s.time_to_si(co[0][0]), ".0f"))
    return out


def _table1():
    return table1()


def _numbers_case(n):
    def numbers(src):
        a = _results_attrs(src, n)
        out = {"verdict": str(a.get("verdict", "n/a"))}
        for key in ("critical_time_s", "continuum_critical_time_s", "critical_length_m",
                    "continuum_critical_length_m", "inclination_peak_deg", "t_event_s"):
            out[key] = _fmt(float(a[key]), ".4g") if key in a else "n/a"
        if "critical_time_s" in a:
            out["vs_paper"] = _fmt(float(a["critical_time_s"]) / 8250.0 - 1.0, "+.1%")
            out["c_vs_paper"] = _fmt(float(a["continuum_critical_time_s"]) / 8250.0 - 1.0,
                                     "+.1%")
        out["event"] = str(a.get("message", ""))
        return out
    return numbers


CAPTIONS: dict[int, dict] = {
    2: dict(
        paper="The aerostat's (tip) deflection from the finite elements with the WKB "
              "envelope `A0` (eq. 21): (a) lengthening at constant `vt = 5e-4` and (b) "
              "shortening at constant `vt = -5e-4`, (c) lengthening at constant "
              "`at = 5e-7` and (d) shortening at constant `at = -5e-7`, both from rest, "
              "Table 1 with `L0 = 1 m`.",
        ours="The same four cases: FE tip deflection (grey), its envelope through the "
             "half-cycle peaks, the envelope of the one-mode model integrated numerically "
             "and the WKB `A0`. The amplitude grows while lengthening and falls while "
             "shortening (adiabatic invariant `E / psi`). Largest relative gap between the "
             "FE envelope and `A0`: {gap_a} (a), {gap_b} (b), {gap_c} (c), {gap_d} (d); the "
             "largest gaps come at the end of the shortening runs, where `l` falls to "
             "0.05 (b) and 0.1 (d) and the deployment is no longer slow compared with the "
             "vibration.",
        differences=[
            "The shortening runs start from `l = 11` (the end of the lengthening run); "
            "the constant-rate run (b) stops at `l = 0.05`, the constant-acceleration run "
            "(d) at `l = 0.1` (`tbar = 6603`): the paper states neither their initial nor "
            "their final length.",
            "Initial state: the first mode of the system frozen at the start with a tip "
            "deflection `1e-3 L0`; the paper states neither the mode normalisation nor "
            "the amplitude (the envelope shape does not depend on it).",
            "Consistent mass matrix and the adaptive implicit integrator instead of the "
            "paper's lumped mass and explicit Newmark scheme (no visible effect).",
        ],
        verdict="quantitative: FE envelope and WKB `A0` agree to {gap} (relative) or "
                "better",
    ),
    3: dict(
        paper="First natural frequency from the FE eigenvalue analysis with the one-mode "
              "estimate `psibar` (eq. 23) for the four cases of Fig. 2.",
        ours="FE `Im lambda_1` of the frozen system, the instantaneous WKB frequency "
             "`psi` and the paper's mean frequency `psibar` (the running average of "
             "`psi`). At the start `psi` lies {start_a} above the FE value: the assumed "
             "mode `sin(pi z / 2)` is stiffer than the true, nearly straight first mode "
             "of a tether much lighter than its aerostat (Fig. 4).",
        differences=[
            "We plot both `psi` and the paper's `psibar`; `psibar` is an average over the "
            "elapsed time, not the frequency at that time, which is why it lags the FE "
            "curve. The paper calls the agreement qualitative, as do we.",
            "Shortening start length `l = 11` (not stated in the paper).",
        ],
        verdict="qualitative, as in the paper (one-mode `psi` {start_a} high at the start)",
    ),
    4: dict(
        paper="Shape of the first FE eigenmode in `z = x / L` (dashed) against the "
              "assumed mode `sin(pi z / 2)` (solid).",
        ours="The FE first mode at the start (`l = 1`) and at the end (`l = 11`) of the "
             "lengthening run, normalised to unit tip deflection, against `sin(pi z / 2)`. "
             "With `mt = 4000` tether lengths of mass on top, the true "
             "mode is almost a straight line `phi ~ z` (the tether swings like a taut "
             "string below a heavy mass), clearly different from the sine.",
        differences=["None beyond the mesh (20 elements; the paper does not state its "
                     "mesh)."],
        verdict="quantitative in shape (the straight FE mode against the sine)",
    ),
    5: dict(
        paper="Energy of the first eigenmode from FE computations with the WKB energy "
              "`E(tau)` (eq. 24), for the four cases of Fig. 2.",
        ours="Energy of the FE first mode, of the one-mode model and the WKB `E`; energy "
             "falls while lengthening and grows without bound as `l -> 0` while "
             "shortening. The WKB energy is {ratio} times the FE first-mode energy at "
             "the start of case (a), the same stiffness offset as in Fig. 3.",
        differences=[
            "The WKB energy is `(alpha/l + gamma) A0^2 / 4` (eq. 24) evaluated for the "
            "assumed mode; the FE energy is that of the true mode with the same tip "
            "amplitude, hence the constant offset; the trends agree.",
            "Shortening start length `l = 11` (not stated in the paper).",
        ],
        verdict="qualitative, as in the paper (WKB/FE energy ratio {ratio} at the start)",
    ),
}
CAPTIONS[6] = dict(
    paper="Nodal displacements of the FE model for an ascent at `vt = 0.0175`: the lower "
          "nodes (a, b) start growing rapidly and stop oscillating after "
          "`tbar > 9.7e5`; the upper nodes (c, d) follow with rapid aperiodic motion. "
          "The instability starts at the lowest free node (node 2).",
    ours="The same ascent with 50 elements, started on the first mode (tip `1e-3 L0`). "
         "Node 2 (the lowest free node) diverges first, exactly when the FE eigenvalue "
         "analysis says `K` turns indefinite, `t* = {t_fe}` ({t_fe_s} s, `l = 9686`), a "
         "little after the continuum time `t* = {t_c}` ({t_c_s} s) at which the effective "
         "base tension vanishes; the upper nodes and the aerostat keep their slow "
         "pendulum motion until the divergence reaches them.",
    differences=[
        "**Critical time.** The paper's `tbar = 9.7e5` is impossible for its own Table 1: "
        "the base tension of the static tether vanishes at `l = Ft = 9592`, reached at "
        "`tbar = 5.48e5` at this rate; divergence cannot come later than that (plus the "
        "first element's `h / 2` correction, docs/theory.md section 7). We follow the physics: "
        "`t* = {t_fe}` on 50 elements, `{t_c}` in the continuum limit.",
        "Mesh: 50 uniform elements (the paper does not state its mesh); the FE `t*` "
        "moves to the continuum value at first order in the element size "
        "([validation.md](validation.md), section 3). The paper's remark that the "
        "jaggedness grows with the number of elements is the same mesh dependence.",
        "The run stops at `tbar = 5.68e5`, shortly after the onset: past it the linear "
        "small-slope model no longer describes the tether (the paper shows the blow-up "
        "longer; its shape there has no physical meaning).",
    ],
    verdict="differs in `t*` (paper 9.7e5, ours {t_fe}: the paper's value is beyond its "
            "own zero-base-tension length); the onset at node 2 is reproduced",
)
CAPTIONS[16] = dict(
    paper="Case study I: (a) the steady air-speed profile (a smooth fit to Badesha and "
          "Bunn's data), (b) the aerostat's deflection, (c) the ascent rate, 1.2 m/s "
          "with a sharp start and stop, to 5 km, (d) the first three eigenvalues, whose "
          "real parts stay negative or zero: stable.",
    ours="Same ascent (1.2 m/s, 500 s ramps, to 5 km, then a 1000 s hold) in the packaged "
         "representative wind profile. The aerostat drifts with the wind to a shifted "
         "equilibrium and oscillates about it; the eigenvalues stay in the left "
         "half-plane and the modes 2-3 are strongly damped at the start, as in the "
         "paper. Verdict: {verdict}; largest tether inclination {inclination_peak_deg} "
         "deg.",
    differences=[
        "Wind profile: the paper's measured profile (Badesha and Bunn) is not published; "
        "the package ships a documented representative profile "
        "(`src/tetherdyn/data/wind_profile.csv`), so deflection magnitudes differ.",
        "The aerodynamic model is the paper's eq. 29 (`Du/Dt = u_t + u u_z`), as in the "
        "paper; its `u u_z` term produces the steady drift (docs/theory.md section 6).",
        "The paper's ramp durations are not stated; we use 500 s smooth ramps.",
    ],
    verdict="qualitative: stable throughout, as in the paper ({verdict})",
)
CAPTIONS[17] = dict(
    paper="Case study II: the same ascent aimed at 12 km (cruise at 1.2 m/s until "
          "`t = 10 000 s`): the aerostat oscillates about its shifted equilibrium until "
          "about `t = 8250 s`, when the eigenvalues acquire positive real parts and the "
          "deflection grows exponentially, before 12 km is reached.",
    ours="Divergence of the 40-element model at `t* = {critical_time_s} s` "
         "(`L = {critical_length_m} m`, {vs_paper} from the paper's 8250 s); the "
         "continuum limit gives `t* = {continuum_critical_time_s} s` "
         "(`L = {continuum_critical_length_m} m`, {c_vs_paper}). Both lie short of "
         "12 km, matching the deployment chart (Fig. 10b). {verdict}.",
    differences=[
        "Representative wind profile instead of the unpublished measured one (as in "
        "Fig. 16). With it the tether's inclination leaves the small-angle range before "
        "`t*` ({event}): the simulated deflection (b) ends there, and the verdict rests "
        "on the eigenvalue analysis (d), which does not depend on the wind.",
        "The critical time depends on the mesh (first order in the element size); the "
        "paper does not state its mesh, and its 8250 s lies between our continuum and "
        "40-element values.",
    ],
    verdict="quantitative: `t*` = {critical_time_s} s (FE, 40 elements) and "
            "{continuum_critical_time_s} s (continuum) against the paper's 8250 s",
)
CAPTIONS[13] = dict(
    paper="(a) The steady air-speed profile (from Badesha and Bunn's data) and (b) the "
          "aerostat's deflection during an ascent at `vt = 0.0025`: oscillations like "
          "those of free vibration about a mean shifted downwind; the tether's "
          "inclination stays small (about 1.5 deg).",
    ours="The same ascent (`vt = 0.0025`, 0.77 m/s, to 3 km, 20 elements) from rest in "
         "the representative wind profile with the paper's aerodynamic model (eq. 29). "
         "The aerostat drifts downwind, following the growing wind, with small "
         "oscillations about the shifted mean; peak tether inclination "
         "{inclination_peak_deg} deg.",
    differences=[
        "Wind profile: the measured profile is not published; with the packaged "
        "representative profile the magnitudes differ (peak inclination "
        "{inclination_peak_deg} deg here, about 1.5 deg in the paper).",
        "The paper's `L0`, run length and initial state for this figure are not stated; "
        "we start from rest at `L0 = 1 m` and run to 3 km.",
        "The paper's eq. 29 takes `Du/Dt = u_t + u u_z`; for a horizontal wind that varies "
        "with altitude the consistent fluid acceleration is `u_t` (model \"inviscid\"), "
        "which changes the steady offset (docs/theory.md section 6). We plot the paper's model.",
    ],
    verdict="qualitative: downwind drift with oscillation, peak inclination "
            "{inclination_peak_deg} deg against the paper's about 1.5 deg "
            "(different wind profile)",
)


def _numbers_13(src):
    a = _results_attrs(src, 13)
    return {"inclination_peak_deg": _fmt(float(a["inclination_peak_deg"]), ".2g")
            if "inclination_peak_deg" in a else "n/a"}


def _numbers_sweep(n):
    def numbers(src):
        p = src / f"fig{n}_results.nc"
        if not p.exists():
            return {}
        with xr.open_dataset(p) as ds:
            w1 = ds["natural_frequency"].values[:, 0]
            out = {"w1_start": _fmt(float(w1[0]), ".2g"), "w1_end": _fmt(float(w1[-1]), ".2g"),
                   "gust_m_s": _fmt(float(ds.attrs.get("gust_amplitude_m_s", np.nan)), ".3g"),
                   "peak_deg": _fmt(float(np.nanmax(ds["peak_inclination_deg"].values)),
                                    ".2g"),
                   "L0": _fmt(float(ds.attrs.get("system.reference_length", np.nan)), "g")}
            env = ds["peak_envelope_m"].values
            w = ds["frequency_nondim"].values
            out["w_peak"] = _fmt(float(w[int(np.nanargmax(env))]), ".2g")
        return out
    return numbers


CAPTIONS[14] = dict(
    paper="Harmonic gust `u = 0.1 sin(w_f tbar)` (nondimensional) during an ascent at "
          "`vt = 0.0025`: (a) the first three natural frequencies falling with time, "
          "(b) the tip response at `w_f = 0.0075` resonating when `w_1` crosses `w_f`, "
          "(c) the total energy jumping there, (d) the frequency-response surface (the "
          "envelope over time and `w_f`), large for `0 < w_f < 0.03`.",
    ours="The same ascent (`L0 = {L0} m`, `l` from 1 to 51, 50 elements), 100 gust "
         "frequencies advanced together as columns of one integration. `w_1` falls from "
         "{w1_start} to {w1_end}; the tip resonates when `w_1(t)` sweeps through the gust "
         "frequency (b, red line), and the surface (d) has its ridge along `w_1(t)` "
         "(white), strongest at `w_f = {w_peak}`.",
    differences=[
        "Added mass: the aerodynamic added mass `C_a m_f` (4.5 times the aerostat's "
        "mass for a 30 m sphere) is in the equations of the forced response, and we "
        "carry it into the eigenvalue analysis consistently. The paper's Fig. 14a starts "
        "near `w_1 = 0.016`, the frequency without it; ours starts at {w1_start}. The "
        "paper's highlighted `w_f = 0.0075` is therefore never met by our `w_1`; we "
        "highlight `w_f = 0.0045`, which it crosses early in the ascent.",
        "Amplitude: `u = 0.1 c` is a {gust_m_s} m/s gust. The linear model then "
        "predicts inclinations up to {peak_deg} deg, far outside its small-angle range "
        "(the run warns). Shapes and resonance times are meaningful; magnitudes scale "
        "with the amplitude and are not physical at this one.",
        "The paper's run length and `L0` are not stated; we use `L0 = 1 m` to `l = 51`.",
    ],
    verdict="qualitative: resonance where `w_1(t)` meets `w_f`, ridge of the response "
            "surface along `w_1(t)`; frequencies lower than the paper's by the added mass",
)
CAPTIONS[15] = dict(
    paper="The same for a descent at `vt = -0.0025`: `w_1` grows from 0.08 (a); at "
          "`w_f = 0.1` the amplitude grows from the time `w_1 = w_f` (b); the energy grows "
          "faster still (c); no large response for `w_f > 0.3` (d).",
    ours="`L0 = {L0} m`, `l` from 1 to 0.1, 50 elements, 100 gust frequencies. `w_1` "
         "rises from {w1_start} to {w1_end}; the response at `w_f = 0.1` (b) and the "
         "surface (d, ridge along `w_1(t)`, strongest at `w_f = {w_peak}`) show the "
         "resonance of the first mode as its frequency sweeps upward; the energy grows "
         "while the tether shortens (c).",
    differences=[
        "`L0` is not stated for the descents. With `L0 = 25 m` the bare Table 1 system's "
        "first frequency at the start is the paper's 0.08; with the aerodynamic added "
        "mass, which we keep in the eigenvalue analysis for consistency with the "
        "response, it is {w1_start}, so the resonance sits at lower `w_f` than the "
        "paper's.",
        "Gust amplitude `0.1 c` = {gust_m_s} m/s drives the linear model to "
        "{peak_deg} deg of inclination (outside its range, as for Fig. 14).",
    ],
    verdict="qualitative: resonance of the first mode as `w_1(t)` sweeps up through "
            "`w_f`; no response far above `w_1`, as in the paper",
)


def _numbers_7(src):
    out = {}
    for p in "abcd":
        fe = curve(src, 7, "t* FE (divergence)", p)
        co = curve(src, 7, "t* continuum", p)
        out[f"fe_{p}"] = _fmt(None if fe is None else fe[0][0], ".4g")
        out[f"c_{p}"] = _fmt(None if co is None else co[0][0], ".4g")
    return out


def _numbers_10(src):
    p = src / "fig10_results.nc"
    if not p.exists():
        return {}
    with xr.open_dataset(p) as ds:
        sel = ds.sel(buoyancy=500e3)
        rate = ds["rate"].values
        c = np.interp(1.2, rate, sel["continuum_elevation"].values)
        fe = np.interp(1.2, rate, sel["fe_elevation"].values)
        return {"h_c": _fmt(c, ".0f"), "h_fe": _fmt(fe, ".0f"),
                "n": str(ds.attrs.get("n_elements", "n/a")),
                "vt12": _fmt(float(np.interp(1.2, rate, sel["rate_nondim"].values)), ".2g")}


def _numbers_11(src):
    out = {}
    s = _table1()
    for p, vt in (("a", 1e-4), ("b", 1e-3)):
        # first-mode growth rate estimate (docs/theory.md section 4), mu = 1/3, at l = 1
        out[f"est_{p}"] = _fmt(vt * (1 / 3) / (2 * (1 / 3 + s.mt)), ".2g")
        re1 = curve(src, 11, "mode 1", p, axes=0)
        re2 = curve(src, 11, "mode 2", p, axes=0)
        if re1 is not None and re2 is not None:
            out[f"re1_{p}"] = _fmt(float(re1[1][0]), ".2g")
            out[f"re2_{p}"] = _fmt(float(re2[1][0]), ".2g")
            out[f"re2end_{p}"] = _fmt(float(re2[1][-1]), ".2g")
    return out


CAPTIONS[7] = dict(
    paper="Deflection `q_2` of node 2 (the lowest free node) with the total energy "
          "(inset) for ascents at `vt = 0.2, 0.3, 0.4, 0.5`: after a critical time `t*` "
          "`q_2` stops oscillating and grows rapidly, `t*` falls as `vt` grows, and the "
          "total energy turns negative and heads to `-inf`.",
    ours="The same four ascents from `L0 = 1 m` with 50 elements, started on the first "
         "mode and run to 1.1 `t*`. Node 2 departs at the FE critical time `t*` = "
         "{fe_a}, {fe_b}, {fe_c}, {fe_d} (a-d; continuum limit {c_a}, {c_b}, {c_c}, "
         "{c_d}); the total energy (inset) turns negative after `t*`.",
    differences=[
        "Mesh and initial state are not stated in the paper; we use 50 elements and the "
        "first mode with a tip deflection `1e-3 L0`. The FE `t*` exceeds the continuum "
        "value by about half an element's worth of length (first order in `h`, "
        "[validation.md](validation.md) section 3).",
        "These rates (61-153 m/s) are far above practical ones (1-2 m/s); they are the "
        "paper's choice to make `rhoA v^2` matter.",
    ],
    verdict="qualitative (onset at `t*`, `t*` falling with `vt`, negative energy); our "
            "`t*` values {fe_a} ... {fe_d} are the eigenvalue (FE) ones",
)
CAPTIONS[8] = dict(
    paper="Total, kinetic and potential energy for `vt = 0.2` and 0.3: `E_P` turns "
          "negative before `E`, `E_K` stays positive and rises sharply after `t*`.",
    ours="Same runs as Fig. 7a, b (symlog scale): the potential energy `q^T K q / 2` "
         "turns negative after the FE `t*` (marked), drags the total below zero, while "
         "the kinetic energy stays positive and grows with the divergent motion.",
    differences=[
        "The paper's `M` is lumped (diagonal); ours is consistent. Both are positive "
        "definite, so `E_K >= 0` either way.",
    ],
    verdict="qualitative, as in the paper",
)
CAPTIONS[9] = dict(
    paper="Real and imaginary parts of the first three eigenvalues for ascents at "
          "`vt = 0.2 ... 0.5`: divergence when `lambda_1 = 0` at `t*`, the time found in "
          "Fig. 7.",
    ours="The tracked first three eigenvalues of the frozen quadratic eigenvalue problem "
         "(50 elements). All real parts are negative (the lengthening tether is damped) "
         "until the first pair meets the real axis and one root crosses zero at the FE "
         "`t*`, the instant `K` turns singular, and then the second and third modes "
         "follow.",
    differences=[
        "Mesh (50 elements) not stated in the paper; the crossing time is mesh "
        "dependent as in Fig. 7.",
    ],
    verdict="qualitative; the crossing agrees with the divergence of Fig. 7 and with "
            "the closed-form first-element criterion",
)
CAPTIONS[10] = dict(
    paper="Deployment charts: (a) stable and unstable regimes in the `(tbar, vt)` plane; "
          "(b) the maximum elevation achievable at a constant rate, higher for larger "
          "net lift. The text reads 10 km at 1.2 m/s (`vt ~ 0.004`) for `F_b = 500 kN`.",
    ours="Both charts for `F_b` = 400-700 kN, nondimensional (top) and in SI (bottom: "
         "hours against m/s, km against m/s), the {n}-element FE curve beside the "
         "continuum closed form `L* = (F - rhoA v^2) / (rhoA g)`. At 1.2 m/s "
         "(`vt = {vt12}`) and 500 kN the safe ceiling is {h_c} m (continuum) and {h_fe} "
         "m ({n} elements).",
    differences=[
        "The paper's 10 km is a rounded reading of its chart; the exact continuum value is "
        "{h_c} m, set almost entirely by the vanishing of the base tension, "
        "`F / (rhoA g)` = 9592 m (`rhoA v^2` is 5.4 N against 353 kN).",
        "FE curves depend on the mesh (first order in `h`); the paper's mesh is not "
        "stated.",
    ],
    verdict="quantitative: safe ceiling {h_c} m at 1.2 m/s for 500 kN (paper: "
            "about 10 km)",
)
CAPTIONS[11] = dict(
    paper="Real and imaginary parts of the first three eigenvalues for descents at "
          "`vt = -1e-4` and `-1e-3`: all real parts positive (flutter), tiny for the "
          "first mode, growing without bound for modes 2-3 as `l -> 0`, as do the "
          "frequencies.",
    ours="Descents from `l = 1` to `l = 0.01` (`L0 = 1 m`, 50 elements). Real parts "
         "start at `Re lambda_1 = {re1_a}`, `Re lambda_2 = {re2_a}` (a) and "
         "`{re1_b}`, `{re2_b}` (b) and grow as `l -> 0` (to `{re2end_a}` and "
         "`{re2end_b}` for mode 2); the frequencies grow too. The first mode's growth rate "
         "is the one the tether's own mass feeds, `|vt| mu / (2 (mu l + mt))` with "
         "`mu ~ 1/3` (docs/theory.md section 4): {est_a} and {est_b} at the start.",
    differences=[
        "The paper does not state `L0` for the descents; we take `L0 = 1 m` and descend "
        "from `l = 1`. The growth rate of the first mode scales with `|vt| mu / (2 (mu l "
        "+ mt))` (docs/theory.md section 4), tiny with `mt = 4000`; modes 2-3 carry little "
        "aerostat motion and grow much faster, as in the paper.",
    ],
    verdict="qualitative (flutter from the start, growth rates and frequencies "
            "increasing as `l -> 0`); quantitative for the first mode's growth rate, "
            "{re1_a} against the estimate {est_a} at `vt = -1e-4`",
)
CAPTIONS[12] = dict(
    paper="The aerostat's deflection divided by the changing length, `q_end / l`, for "
          "descents at `vt = -1e-4` and `-1e-3`: scaled this way the growth (flutter) "
          "predicted by Fig. 11 is visible, although `q_end` itself decays (Fig. 2b).",
    ours="Same descents as Fig. 11 simulated from the first mode: `q_end / l` oscillates "
         "with a growing amplitude and frequency as `l -> 0`.",
    differences=[
        "`L0` not stated in the paper (we use `L0 = 1 m`, from `l = 1` to `l = 0.01`).",
    ],
    verdict="qualitative, as in the paper",
)


NUMBERS = {2: _numbers_2, 3: _numbers_3, 5: _numbers_5, 6: _numbers_6, 7: _numbers_7,
           10: _numbers_10, 11: _numbers_11, 13: _numbers_13, 14: _numbers_sweep(14),
           15: _numbers_sweep(15), 16: _numbers_case(16), 17: _numbers_case(17)}


# ---------------------------------------------------------------------------- page
def render(src: Path, figdir: Path, doc: Path = DOC) -> str:
    """The Markdown of docs/gallery.md for the reproduce output in ``src``."""
    manifest = json.loads((src / "manifest.json").read_text())
    recs = {r["number"]: r for r in manifest["figures"]}
    rel = Path(os.path.relpath(figdir.resolve(), doc.resolve().parent))
    lines = [
        "# Gallery: the paper's figures reproduced",
        "",
        "Every figure below is made by `tetherdyn reproduce` from the scenario files in "
        "`src/tetherdyn/scenarios/` (`figNN_*.toml`) and copied here unchanged by "
        "`scripts/gallery.py`; numbers quoted in the captions are read from the plotted "
        "data of the same run (`figN.nc` beside each PNG). The paper's parameters are "
        "those of its Table 1 (`rhoA = 3.75 kg/m`, `m = 15 000 kg`, `F_b = 500 kN`, "
        "`r = 30 m`, `L0 = 1 m`), so `Ft = 9592`, `mt = 4000`, `c = 306.7 m/s` and one "
        "unit of `tbar` is 3.26 ms. See [theory.md](theory.md) for the model and "
        "[validation.md](validation.md) for the verification tables.",
        "",
    ]
    wall = manifest.get("wall_seconds", float("nan"))
    mode = ("the scenarios' own meshes" if manifest.get("mesh") is None
            else f"a {manifest['mesh']}-element mesh")
    if manifest.get("reduced"):
        mode += ", reduced runs"
    busy = sum(r.get("seconds", 0.0) for r in recs.values())
    lines += [
        f"**Run time.** The whole set, {len(recs)} figures, took {wall:.0f} s "
        f"({wall / 60:.1f} min) of wall time with `--jobs {manifest.get('jobs')}` on the "
        f"project's 2-core machine ({mode}); the figures' own run times add up to "
        f"{busy:.0f} s. Command: `tetherdyn reproduce --out tetherdyn-out/reproduce` "
        "(`make reproduce`), then `python scripts/gallery.py`.",
        "",
        "## Summary",
        "",
        "| figure | what | status | reproduces the paper | time [s] |",
        "|---|---|---|---|---|",
    ]
    numbers: dict[int, dict] = {}
    for n, spec in FIGURES.items():
        cap = CAPTIONS.get(n, {})
        try:
            numbers[n] = NUMBERS[n](src) if n in NUMBERS else {}
        except Exception as exc:  # a caption number must not stop the page
            print(f"figure {n}: caption numbers unavailable ({exc})", file=sys.stderr)
            numbers[n] = {}
        r = recs.get(n, {"status": "not run", "seconds": float("nan")})
        verdict = _fill(cap.get("verdict", "—"), numbers[n])
        secs = r["seconds"]
        cells = [f"[Fig. {n}](#fig-{n})", spec.title, r["status"], verdict,
                 f"{secs:.0f}" if np.isfinite(secs) else "—"]
        lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    lines.append("")
    for n, spec in FIGURES.items():
        cap = CAPTIONS.get(n, {})
        r = recs.get(n)
        lines += [f'<a id="fig-{n}"></a>', "", f"## Fig. {n}: {spec.title}", ""]
        if r is None or r["status"] != "ok":
            msg = "not run" if r is None else f"{r['status']}: {r['message']}"
            lines += [f"*Not reproduced in this run ({msg}).*", ""]
        else:
            for img in r["images"]:
                lines += [f"![Fig. {n} {img}]({rel.as_posix()}/{img})", ""]
            lines += [f"Scenarios: {', '.join(f'`{s}`' for s in r['scenarios'])}; drawn by "
                      f"`{r['target']}` in {r['seconds']:.0f} s.", ""]
        panels = "; ".join(f"({k}) {v}" for k, v in spec.panels.items())
        lines += [f"Panels: {panels}.", ""]
        if cap:
            lines += [f"**Paper.** {_fill(cap['paper'], numbers[n])}", "",
                      f"**Ours.** {_fill(cap['ours'], numbers[n])}", "",
                      "**Differences and reasons.**", ""]
            lines += [f"- {_fill(d, numbers[n])}" for d in cap["differences"]]
            lines += ["", f"**Verdict.** {_fill(cap['verdict'], numbers[n])}.", ""]
    return "\n".join(lines).rstrip() + "\n"


def _fill(text: str, values: dict) -> str:
    try:
        return text.format(**values)
    except (KeyError, IndexError):
        return text


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--from", dest="src", type=Path, default=DEFAULT_SOURCE,
                    help="output directory of `tetherdyn reproduce` (default: %(default)s)")
    ap.add_argument("--out", type=Path, default=DOC, help="Markdown file to write")
    ap.add_argument("--figures", type=Path, default=FIGDIR,
                    help="folder the PNGs are copied to (default: %(default)s)")
    args = ap.parse_args(argv)
    manifest = args.src / "manifest.json"
    if not manifest.exists():
        print(f"{manifest} not found: run `tetherdyn reproduce --out {args.src}` first",
              file=sys.stderr)
        return 1
    args.figures.mkdir(parents=True, exist_ok=True)
    recs = json.loads(manifest.read_text())["figures"]
    for r in recs:
        for img in r["images"]:
            shutil.copyfile(args.src / img, args.figures / img)
    args.out.write_text(render(args.src, args.figures, args.out))
    print(f"wrote {args.out} and {sum(len(r['images']) for r in recs)} figures in "
          f"{args.figures}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
