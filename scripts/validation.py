"""Write docs/validation.md: the verification tables, computed by calling the library.

    python scripts/validation.py            # rewrite docs/validation.md
    python scripts/validation.py --check    # exit 1 if docs/validation.md is out of date

Every table compares a tetherdyn result with a reference that does not share its code
path: closed forms (Bessel-function frequencies, divergence lengths), the exact
solution of the semi-discrete equations (time integration), the frequency-domain
solution (forced response), and refinement studies whose observed order is compared
with the order theory predicts. The computations are kept small (a few seconds) so the
test-suite can regenerate this page and compare it with the committed one.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _docgen import generated_doc_main

from tetherdyn import banded, deployment, envelope, exact, fem, initial, rom, stability
from tetherdyn.deployment import constant_acceleration, constant_rate
from tetherdyn.integrate import simulate
from tetherdyn.model import Tether, TipLoad
from tetherdyn.qep import qep_eigenvalues
from tetherdyn.system import table1

DOC = Path(__file__).resolve().parents[1] / "docs" / "validation.md"


def _e(x: float) -> str:
    return f"{x:.2e}"


def _small(x: float, floor: float) -> str:
    """``x`` in the table's format, or ``< floor`` when it is round-off sized."""
    return f"< {floor:.0e}" if abs(x) < floor else _e(x)


def _order(e_coarse, e_fine, ratio: float = 2.0) -> str:
    if not (e_coarse > 0 and e_fine > 0):
        return "—"
    return f"{math.log(e_coarse / e_fine) / math.log(ratio):.2f}"


def _table(header: list[str], rows: list[list[str]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(r) + " |" for r in rows]
    return out


# ----------------------------------------------------------------------- frequencies
def fe_frequencies() -> list[str]:
    """FE natural frequencies of the fixed-length tether against the Bessel closed form."""
    s = table1()
    out = [
        "## 1. Natural frequencies: finite elements against the exact solution",
        "",
        "Table 1 aerostat held at a fixed length (`ldot = lddot = 0`). Reference: the roots "
        "of the Bessel-function characteristic equation (`tetherdyn.exact."
        "continuum_frequencies`). FE: the quadratic eigenvalue problem of the consistent-"
        "mass model (`tetherdyn.qep.qep_eigenvalues`) on uniform meshes of `n` linear "
        "elements. Relative error of `omega_1..3`; *order* is the observed order "
        "`log2(e(n/2) / e(n))`, expected 2 for linear elements.",
        "",
    ]
    for length in (1000.0, 5000.0):
        ell = s.length_to_nondim(length)
        ref = exact.continuum_frequencies(ell, s.Ft, s.mt, 3)
        w_si = s.frequency_to_si(ref)
        out += [f"**L = {length:g} m** (`l = {ell:g}`): exact `omega_1..3` = "
                + ", ".join(f"{w:.5g}" for w in w_si) + " rad/s", ""]
        rows, prev = [], None
        for n in (10, 20, 40, 80, 160):
            M, G, K = fem.matrices(fem.discretize(n), ell, 0.0, 0.0, s.Ft, s.mt)
            lam, _ = qep_eigenvalues(M, G, K, 3)
            err = np.abs(lam.imag[:3] - ref) / ref
            row = [str(n)]
            for j in range(3):
                row += [_e(err[j]), _order(prev[j], err[j]) if prev is not None else "—"]
            rows.append(row)
            prev = err
        out += _table(["n", "err omega_1", "order", "err omega_2", "order", "err omega_3",
                       "order"], rows) + [""]
    return out


# ------------------------------------------------------------------------ integrator
def integrator_order() -> list[str]:
    """Time-integration error against the exact solution of the semi-discrete system."""
    s = table1()
    ell, n = 1000.0, 8
    disc = fem.discretize(n)
    out = [
        "## 2. Time integration: order of accuracy",
        "",
        f"Fixed length `l = {ell:g}` (Table 1), `n = {n}` elements, started on the first "
        "mode `phi` of the discrete system. The exact solution of the semi-discrete "
        "equations is `q = a phi cos(omega_1 t)`; the error is "
        "`max_i sqrt(dq_i^2 + (dv_i / omega_1)^2) / a` after 3.25 periods (so that phase "
        "errors show at first order), at fixed steps `dt = T_1 / k`. Expected orders: 4 "
        "for `gauss4`, 2 for `newmark` and the explicit `central` scheme (lumped mass; "
        "its steps must stay below the stability limit `2 / omega_max`).",
        "",
    ]
    rows = []
    for method, lumped, ks in (("gauss4", False, (5, 10, 20, 40)),
                               ("newmark", False, (20, 40, 80, 160)),
                               ("central", True, (200, 400, 800, 1600))):
        M, G, K = fem.matrices(disc, ell, 0.0, 0.0, s.Ft, s.mt, lumped_mass=lumped)
        lam, X = qep_eigenvalues(M, G, K, n, method="dense")
        w = float(lam.imag[0])
        phi = np.real(X[:, 0] / X[-1, 0])
        period = 2.0 * math.pi / w
        a = 0.01
        dep = deployment.hold(s, s.time_to_si(3.25 * period), length_m=s.length_to_si(ell))
        tether = Tether(dep, mesh=disc, lumped_mass=lumped)
        t0, t1 = dep.horizon_nondim
        prev = None
        for k in ks:
            sol = simulate(tether, s.length_to_si(a * phi), method=method,
                           step_s=s.time_to_si(period / k), t_eval_s=tether.horizon_s,
                           slope_limit_rad=None)
            q_ex = a * phi * math.cos(w * (t1 - t0))
            v_ex = -a * w * phi * math.sin(w * (t1 - t0))
            err = float(np.max(np.hypot(sol.q_nondim[-1, :, 0] - q_ex,
                                        (sol.v_nondim[-1, :, 0] - v_ex) / w)) / a)
            rows.append([method, str(k), str(sol.nsteps), _e(err),
                         _order(prev, err) if prev is not None else "—"])
            prev = err
    return out + _table(["method", "steps per period k", "steps", "error", "order"], rows) + [""]


# --------------------------------------------------------------------- critical time
def critical_times() -> list[str]:
    """FE divergence length against the closed forms; convergence to the continuum."""
    s = table1()
    out = [
        "## 3. Divergence: critical time against the continuum limit",
        "",
        "Constant-rate ascents of the Table 1 aerostat from `L0 = 1 m`. *FE* is the "
        "length at which the FE stiffness turns singular, from Sturm-sequence bisection "
        "on the stiffness pencil (`tetherdyn.stability.critical_length_nondim`); *closed form FE* "
        "is `l*_FE = Ft (1 - vt^2 (1 - h + h^2/3)) / (1 - h/2)` (first element's average "
        "effective tension vanishes, `tetherdyn.exact.fe_divergence_length`); *continuum* "
        "is `l* = Ft (1 - vt^2)`. The critical time is `t* = (l* - 1) / vt`. The FE value "
        "converges to the continuum at first order in the element size.",
        "",
    ]
    for vt in (0.004, 0.2):
        v = s.rate_to_si(vt)
        lc = s.length_to_nondim(exact.divergence_length(s, v))
        tc = (lc - 1.0) / vt
        out += [f"**vt = {vt:g}** (`v = {v:.4g} m/s`): continuum `l* = {lc:.6g}`, "
                f"`t* = {tc:.6g}` (`{s.time_to_si(tc):.6g} s`)", ""]
        rows, prev = [], None
        for n in (10, 20, 40, 80, 160):
            lfe = float(stability.critical_length_nondim(n, s.Ft, vt))
            lcf = s.length_to_nondim(exact.fe_divergence_length(s, v, n))
            tfe = (lfe - 1.0) / vt
            rel = (tfe - tc) / tc
            rows.append([str(n), f"{lfe:.6g}", _small(abs(lfe - lcf) / lcf, 1e-12), f"{tfe:.6g}",
                         f"{s.time_to_si(tfe):.6g}", _e(rel),
                         _order(prev, rel) if prev is not None else "—"])
            prev = rel
        out += _table(["n", "FE l*", "rel. diff. to closed form FE", "FE t*", "FE t* [s]",
                       "(t*_FE - t*) / t*", "order"], rows) + [""]
    # a non-constant profile: the general eigenvalue path
    a = 2.0
    dep = constant_acceleration(s, a, 90.0)
    cont = stability.continuum_critical_time(dep)
    out += [
        f"**Constant acceleration** `a = {a:g} m/s^2` from rest (`at = "
        f"{s.acceleration_to_nondim(a):.4g}`): the general path (eigenvalues sampled and "
        "the first crossing located by root finding, `tetherdyn.stability.critical_time`) "
        "against the continuum time at which `P(0, t) - rhoA Ldot^2` vanishes, "
        f"`t* = {cont.time_s:.6g} s` (`L* = {cont.length_m:.6g} m`).",
        "",
    ]
    rows, prev = [], None
    for n in (10, 20, 40, 80):
        r = stability.critical_time(Tether(dep, mesh=n))
        rel = (r.t_nondim - cont.t_nondim) / cont.t_nondim
        rows.append([str(n), r.kind, f"{r.time_s:.6g}", f"{r.length_m:.6g}", _e(rel),
                     _order(prev, rel) if prev is not None else "—"])
        prev = rel
    return out + _table(["n", "kind", "FE t* [s]", "FE L* [m]", "(t*_FE - t*) / t*",
                         "order"], rows) + [""]


# ------------------------------------------------------------------------ ROM / WKB
def reduced_order() -> list[str]:
    """One-mode model and WKB against the finite elements."""
    s = table1()
    out = [
        "## 4. One-mode model and WKB against the finite elements",
        "",
        "First natural frequency at fixed length: exact (Bessel), FE (`n = 100`), and the "
        "one-mode estimate `psi = sqrt((alpha/l + gamma) / (2 mt + l))` (paper eq. 18) "
        "with the consistent (*galerkin*) and the printed (*paper*) coefficients (they "
        "differ only in deployment terms, so they agree here). While the aerostat "
        "dominates (`l << mt`) the true first mode is nearly straight (`phi ~ z`, the "
        "tether swings as a pendulum string) and the assumed mode `sin(pi z / 2)` "
        "overestimates its stiffness by `pi^2/8`: `psi` is `sqrt(pi^2/8) - 1 = 11 %` high "
        "(the paper's Figs. 3-4 show the same offset). Near the zero-base-tension length "
        "(`l -> Ft = 9592`) the true mode concentrates at the base and the estimate "
        "degrades again.",
        "",
    ]
    rows = []
    disc = fem.discretize(100)
    for ell in (1.0, 10.0, 100.0, 1000.0, 5000.0, 9000.0):
        w_ex = exact.continuum_frequencies(ell, s.Ft, s.mt, 1)[0]
        M, G, K = fem.matrices(disc, ell, 0.0, 0.0, s.Ft, s.mt)
        w_fe = qep_eigenvalues(M, G, K, 1)[0].imag[0]
        w_g = float(rom.coefficients(s.Ft, s.mt, model="galerkin").frequency(ell))
        w_p = float(rom.coefficients(s.Ft, s.mt, model="paper").frequency(ell))
        rows.append([f"{ell:g}", f"{w_ex:.6g}", _small(abs(w_fe - w_ex) / w_ex, 1e-9),
                     _e((w_g - w_ex) / w_ex), _e((w_p - w_ex) / w_ex)])
    out += _table(["l", "exact omega_1", "FE rel. err.", "psi galerkin rel. diff.",
                   "psi paper rel. diff."], rows) + [""]
    out += [
        "Amplitude envelope of the aerostat's deflection: FE simulation (`n = 10`, started "
        "on the first mode with 1 cm tip deflection, envelope through the half-cycle "
        "peaks, `tetherdyn.envelope`) against the WKB envelope `A0` (paper eq. 21) at "
        "`vt = +-5e-4` (Fig. 2a, b). The envelope depends only on how the modal stiffness "
        "and mass scale with `l` (the adiabatic invariant `E / psi`), which the assumed "
        "mode gets right even where its frequency is 11 % off.",
        "",
    ]
    rows = []
    disc = fem.discretize(10)
    for vt, l0, span in ((5e-4, 1.0, 2e4), (-5e-4, 10.0, 1.6e4)):
        dep = constant_rate(s, s.rate_to_si(vt), s.time_to_si(span),
                            initial_length_m=s.length_to_si(l0))
        tether = Tether(dep, mesh=disc)
        t0, t1 = dep.horizon_nondim
        q0, v0 = initial.mode(tether, tip_amplitude_m=0.01)
        te = np.linspace(t0, t1, 8001)
        sol = simulate(tether, q0, v0, t_eval_s=s.time_to_si(te), rtol=1e-8,
                       slope_limit_rad=None)
        env = envelope.envelope(sol.t_nondim, sol.tip_nondim[:, 0])
        w = rom.wkb(dep, sol.t_nondim, amplitude=s.length_to_nondim(0.01))
        for frac in (0.25, 0.5, 0.75):
            i = int(round(frac * (te.size - 1)))
            rows.append([f"{vt:+g}", f"{sol.t_nondim[i] - t0:.4g}",
                         f"{sol.length_nondim[i]:.4g}",
                         f"{s.length_to_si(env[i]) * 100:.4f}",
                         f"{s.length_to_si(w.envelope[i]) * 100:.4f}",
                         f"{(env[i] - w.envelope[i]) / w.envelope[i]:.1e}"])
    return out + _table(["vt", "tbar - t0", "l", "FE envelope [cm]", "WKB A0 [cm]",
                         "rel. diff."], rows) + [""]


# -------------------------------------------------------------------- forced response
def forced_response() -> list[str]:
    """Time-domain forced response against the frequency-domain solution."""
    s = table1()
    ell, n = 1000.0, 10
    disc = fem.discretize(n)
    c_si = 500.0
    c = s.damping_to_nondim(c_si)
    f0_n = 100.0
    f0 = s.force_to_nondim(f0_n)
    M, G, K = fem.matrices(disc, ell, 0.0, 0.0, s.Ft, s.mt, tip_damping=c)
    w1 = float(qep_eigenvalues(M, G, K, 1)[0].imag[0])
    out = [
        "## 5. Forced response against the frequency-domain solution",
        "",
        f"Fixed length `L = {s.length_to_si(ell):g} m` (Table 1, `n = {n}`), lateral "
        f"damping {c_si:g} N s/m and a harmonic force of {f0_n:g} N on the aerostat at "
        "`Omega = r omega_1`. Frequency domain: `(K - Omega^2 M + i Omega G) Q = f`, one "
        "complex tridiagonal solve. Time domain: `tetherdyn.integrate.simulate` started on "
        "the steady state `q = Im(Q e^{i Omega t})`, which it must then follow; error = "
        "largest tip-deflection difference over 5 periods relative to `|Q_tip|`, at "
        "fixed steps `dt = T / k` (orders 2 and 4 expected) and adaptive (`gauss4`, "
        "`rtol = 1e-8`, shown against the bound `1e-6` it must meet).",
        "",
    ]
    rows = []
    for r in (0.5, 0.95, 1.05, 2.0):
        W = r * w1
        A = K - W**2 * M + 1j * W * G
        f = np.zeros(n, dtype=complex)
        f[-1] = f0
        Q = banded.solve(A.astype(complex), f)
        period = 2.0 * math.pi / W
        dep = deployment.hold(s, s.time_to_si(5.0 * period), length_m=s.length_to_si(ell))
        t0, t1 = dep.horizon_nondim

        def force_n(time_s, W=W, t0=t0):
            return f0_n * math.sin(W * (s.time_to_nondim(time_s) - t0))

        tether = Tether(dep, mesh=disc, load=TipLoad(damping_n_s_m=c_si, force_n=force_n))
        te = np.linspace(t0, t1, 401)
        ref = np.imag(Q[-1] * np.exp(1j * W * (te - t0)))
        row = [f"{r:g}", f"{s.length_to_si(abs(Q[-1])):.4g}"]
        q0 = s.length_to_si(np.imag(Q))
        v0 = np.imag(1j * W * Q) * s.velocity_scale
        for method, ks in (("newmark", (20, 40)), ("gauss4", (10, 20))):
            errs = []
            for k in ks:
                sol = simulate(tether, q0, v0, method=method, step_s=s.time_to_si(period / k),
                               t_eval_s=s.time_to_si(te), slope_limit_rad=None)
                errs.append(float(np.max(np.abs(sol.tip_nondim[:, 0] - ref)) / abs(Q[-1])))
            row += [_e(errs[0]), _e(errs[1]), _order(errs[0], errs[1])]
        sol = simulate(tether, q0, v0, rtol=1e-8, t_eval_s=s.time_to_si(te),
                       slope_limit_rad=None)
        err = float(np.max(np.abs(sol.tip_nondim[:, 0] - ref)) / abs(Q[-1]))
        # adaptive steps depend on the controller's details: report the bound it meets
        row.append("< 1e-6" if err < 1e-6 else _e(err))
        rows.append(row)
    return out + _table(["r = Omega / omega_1", "tip amplitude [m]", "newmark k=20", "k=40",
                         "order", "gauss4 k=10", "k=20", "order", "adaptive"], rows) + [""]


# ---------------------------------------------------------------------------- page
INTRO = """\
# Validation

Each table below compares tetherdyn with a reference that is independent of the code
under test. The same comparisons, with tolerances derived from the expected orders, are
asserted by the test-suite (`tests/`). This page is generated by
`scripts/validation.py` (`make docs`), which computes every number by calling the
library; a test regenerates it and checks that it is up to date. Nondimensional
variables as in [theory.md](theory.md): lengths over `L0 = 1 m`, times over `L0 / c`.
"""

SECTIONS = (fe_frequencies, integrator_order, critical_times, reduced_order,
            forced_response)


def render() -> str:
    """The Markdown text of docs/validation.md."""
    lines = [INTRO]
    for section in SECTIONS:
        lines += section()
    return "\n".join(lines).rstrip() + "\n"


def main(argv: list[str] | None = None) -> int:
    return generated_doc_main(render, DOC, "validation.py", __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    sys.exit(main())
