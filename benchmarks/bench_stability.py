"""Benchmark: eigenvalue histories (modes continued by Newton between sparse shift-invert
full solves, vs the dense companion form at every instant; and the paper's histories
with and without the continuation) and the deployment chart (vectorised Sturm pencil vs
per-point root finding).

Eigenvalues: the first 3 modes of the Table 1 aerostat ascending at vt = 0.2 from L0 = 1 m
to 1.2 t*, at 500 instants, n = 50, 200, 800 elements. The baseline is
``scipy.linalg.eig`` on the dense companion matrix at every instant. At n = 200 and 800
a full dense history would take minutes to an hour, so the baseline is timed on an
evenly spaced subset of the instants and its time per instant scaled to 500 (stated in
the table); the accuracy column is the largest relative distance from each tracked
sparse eigenvalue to the nearest dense one at the subset's instants.

Continuation: the eigenvalue histories of the paper's Figs. 9 (four ascents through
divergence) and 11 (two descents), as ``tetherdyn reproduce`` computes them
(:func:`tetherdyn.charts.stability_analysis`), with a full solve at every instant
(``continuation=False``, the method before) and with Newton continuation between full
solves (the default): CPU time (less sensitive than wall time to a shared machine),
full eigen-solves (a count, deterministic) and the largest relative difference of the
eigenvalues (the full solves' own tolerance: ARPACK's error estimates reach 1e-7).

Chart: 4 buoyancies x 100 rates, 50 elements. Baseline: for each point, Brent's method
in the length on the smallest eigenvalue of the symmetric stiffness
(:func:`scipy.linalg.eigvalsh_tridiagonal`); accuracy against the closed form
:func:`tetherdyn.exact.fe_divergence_length`.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
from scipy.optimize import brentq

import tetherdyn as td
from tetherdyn import exact
from tetherdyn import stability as st
from tetherdyn.qep import dense_eigenpairs


def _eigen_rows():
    s = td.table1()
    vt = 0.2
    rows = []
    for n, subset in ((50, 500), (200, 50), (800, 8)):
        lstar = exact.fe_divergence_length(s, s.rate_to_si(vt), n)
        dep = td.constant_rate(s, s.rate_to_si(vt), 1.2 * s.time_to_si(lstar / vt))
        tether = td.Tether(dep, mesh=n)
        times = np.linspace(*dep.horizon_nondim, 500)
        times_s = s.time_to_si(times)
        t0 = time.perf_counter()
        h = st.eigenvalues(tether, times_s, 3, method="sparse")
        t_sparse = time.perf_counter() - t0
        idx = np.linspace(0, times.size - 1, subset).round().astype(int)
        t0 = time.perf_counter()
        dense = []
        for i in idx:
            M, G, K = tether.matrices_nondim(h.t_nondim[i])
            w, _ = dense_eigenpairs(M, G, K)
            dense.append(w)
        t_dense = (time.perf_counter() - t0) * times.size / idx.size
        err = 0.0
        for j, i in enumerate(idx):
            for lam in h.lam_nondim[i]:
                err = max(err, float(np.min(np.abs(dense[j] - lam)) / abs(lam)))
        rows.append((n, t_sparse, t_dense, idx.size, t_dense / t_sparse, err,
                     h.options["substeps"]))
    return rows


def _chart_rows():
    s = td.table1()
    rates = np.linspace(0.1, 150.0, 100)
    buoy = [400e3, 500e3, 600e3, 700e3]
    n = 50
    td.deployment_chart(s, rates[:2], buoy[:1], n)  # warm-up (imports)
    t0 = time.perf_counter()
    ds = td.deployment_chart(s, rates, buoy, n)
    t_chart = time.perf_counter() - t0
    d = td.discretize(n)
    t0 = time.perf_counter()
    base = np.empty((len(buoy), rates.size))
    for i, fb in enumerate(buoy):
        ss = s.with_buoyancy(fb)
        for j, v in enumerate(rates):
            vt = ss.rate_to_nondim(v)

            def kmin(ell, vt=vt, ss=ss):
                K = td.matrices(d, ell, vt, 0.0, ss.Ft, ss.mt).K
                return sla.eigvalsh_tridiagonal(K[1] * ell, K[0, 1:] * ell, select="i",
                                                select_range=(0, 0))[0]

            base[i, j] = ss.length_to_si(brentq(kmin, 1e-3, 2 * ss.Ft, xtol=1e-12, rtol=1e-14))
    t_base = time.perf_counter() - t0
    ref = np.array([[exact.fe_divergence_length(s.with_buoyancy(fb), v, n) for v in rates]
                    for fb in buoy])
    err_chart = float(np.max(np.abs(ds["fe_elevation"].values / ref - 1)))
    err_base = float(np.max(np.abs(base / ref - 1)))
    return t_chart, err_chart, t_base, err_base


FIGURE_HISTORIES = ("fig09a_ascent_vt02", "fig09b_ascent_vt03", "fig09c_ascent_vt04",
                    "fig09d_ascent_vt05", "fig11a_descent_vt1e-4", "fig11b_descent_vt1e-3")


def _continuation_rows():
    from tetherdyn.charts import stability_analysis  # noqa: PLC0415 - as reproduce runs it
    from tetherdyn.scenario import load_scenario  # noqa: PLC0415

    real = st.eigenvalues
    rows = []
    try:
        for name in FIGURE_HISTORIES:
            sc = load_scenario(name)
            got = {}
            for cont in (False, True, False, True):          # paired A B A B
                def patched(*a, cont=cont, **kw):
                    return real(*a, continuation=cont, **kw)

                st.eigenvalues = patched
                c0 = time.process_time()
                hist, _, _ = stability_analysis(sc)
                cpu = time.process_time() - c0
                prev = got.get(cont)
                got[cont] = (min(cpu, prev[0]) if prev else cpu, hist)
            full, cont = got[False], got[True]
            rel = np.abs(cont[1].lam_nondim - full[1].lam_nondim) / np.abs(full[1].lam_nondim)
            rows.append((name, full[0], cont[0], full[1].options["full_solves"],
                         cont[1].options["full_solves"], float(rel.max()),
                         bool(np.array_equal(full[1].classification, cont[1].classification))))
    finally:
        st.eigenvalues = real
    return rows


def main() -> None:
    print("Eigenvalue histories of Figs. 9 and 11 (500 instants, 3 modes, 50 elements): "
          "full solve at every instant vs Newton continuation; CPU [s], best of 2 paired")
    hdr = (f"{'scenario':24s} {'full CPU':>9s} {'cont. CPU':>9s} {'ratio':>6s} "
           f"{'full solves':>12s} {'max rel diff':>12s} {'same class.':>11s}")
    print(hdr)
    print("-" * len(hdr))
    tot = [0.0, 0.0]
    for name, a, b, na, nb, e, same in _continuation_rows():
        tot[0] += a
        tot[1] += b
        print(f"{name:24s} {a:9.2f} {b:9.2f} {a / b:6.1f} {na:5d} -> {nb:4d} {e:12.1e} "
              f"{str(same):>11s}")
    print(f"{'total':24s} {tot[0]:9.2f} {tot[1]:9.2f} {tot[0] / tot[1]:6.1f}\n")
    print("Eigenvalue history, first 3 modes, 500 instants, Table 1 ascent at vt = 0.2 "
          "through divergence")
    print(f"{'n':>5} {'sparse [s]':>11} {'dense [s]':>11} {'dense timed on':>15} "
          f"{'speed-up':>9} {'max rel diff':>13} {'substeps':>9}")
    for n, ts, tdn, m, r, e, sub in _eigen_rows():
        note = "all" if m == 500 else f"{m} (scaled)"
        print(f"{n:5d} {ts:11.3f} {tdn:11.3f} {note:>15} {r:9.1f} {e:13.2e} {sub:9d}")
    t_chart, e_chart, t_base, e_base = _chart_rows()
    print("\nDeployment chart, 4 buoyancies x 100 rates, 50 elements")
    print(f"{'method':<34} {'wall [s]':>9} {'ratio':>7} {'max rel err vs closed form':>27}")
    print(f"{'Sturm pencil, vectorised':<34} {t_chart:9.4f} {1.0:7.1f} {e_chart:27.2e}")
    print(f"{'per point brentq + eigvalsh_trid.':<34} {t_base:9.4f} {t_base / t_chart:7.1f} "
          f"{e_base:27.2e}")


if __name__ == "__main__":
    main()
