"""`tetherdyn reproduce`: the paper's figures with the data they plot.

The checks read the NetCDF file of plotted data written beside each PNG and compare the
curves with closed forms computed here, independently of the figure code.
"""

from __future__ import annotations

import json
import math
import os
import platform
import struct
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from tetherdyn import integrate, reproduce
from tetherdyn.cli import main
from tetherdyn.reproduce import FIGURES, scenario_files
from tetherdyn.system import table1


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    return struct.unpack(">II", head[16:24])


def _each_curve(ds: xr.Dataset):
    """Every plotted line ``(x, y, attrs, label)`` of the dataset: a 1-D variable, or
    one row of a variable stacked on a curve dimension (whose ``<dim>_label``
    coordinate holds the legend entries); ``abscissa`` and ``ordinate`` name what
    was plotted on x and y."""
    for v in ds.variables:
        a = dict(ds[v].attrs)
        if "ordinate" not in a or ds[v].ndim == 0:
            continue
        x, y = ds[a["abscissa"]], ds[a["ordinate"]]
        stack = [d for d in ds[v].dims if f"{d}_label" in ds.coords]
        if not stack:
            yield x.values, y.values, a, a.get("label", "")
            continue
        d = stack[0]
        for i, label in enumerate(ds[f"{d}_label"].values):
            yield (x.isel({d: i}).values if d in x.dims else x.values,
                   y.isel({d: i}).values if d in y.dims else y.values, a, str(label))


def _curve(ds: xr.Dataset, label: str, panel: str = ""):
    """``(x, y)`` of the plotted line with legend entry ``label`` (in panel ``panel``)."""
    found = [(x, y) for x, y, a, lab in _each_curve(ds)
             if a.get("panel") == panel and lab == label]
    assert found, f"no curve labelled {label!r} in panel {panel!r}"
    return found[0]


def _run(tmp_path: Path, *args: str) -> dict:
    out = tmp_path / "out"
    code = main(["reproduce", "--out", str(out), "--no-progress", *args])
    manifest = json.loads((out / "manifest.json").read_text())
    assert code == 0, manifest
    return manifest


def _reproduce_one(tmp_path: Path, figure: int, mesh: int = 8):
    """Make one figure on a reduced mesh; check it succeeded with PNG images of a
    plausible size; return its manifest record and the dataset of its plotted data."""
    manifest = _run(tmp_path, "--figure", str(figure), "--mesh", str(mesh), "--reduced",
                    "--jobs", "1")
    rec = manifest["figures"][0]
    assert rec["status"] == "ok", rec
    assert rec["images"], rec
    out = tmp_path / "out"
    for name in rec["images"]:
        w, h = _png_size(out / name)
        assert w > 300 and h > 150
    return rec, xr.open_dataset(out / f"fig{figure}.nc")


def test_time_domain_figure_2_envelope_follows_the_adiabatic_invariant(tmp_path):
    """Fig. 2 on a reduced mesh: four panels; the WKB envelope is eq. 21 and the FE
    envelope follows it (slow deployment, vt = 5e-4)."""
    rec, ds = _reproduce_one(tmp_path, 2)
    assert rec["images"] == [f"fig2{p}.png" for p in "abcd"]
    s = table1()
    alpha, gamma = math.pi**2 / 4, -(math.pi**2 / 8 + 0.5) / s.Ft
    def invariant(ell):                     # (alpha/l + gamma)(2 mt + l): A0 ~ its -1/4
        return ((alpha / ell + gamma) * (2 * s.mt + ell)) ** 0.25

    for panel, vt, l0 in (("a", 5e-4, 1.0), ("b", -5e-4, 11.0)):
        t, a0 = _curve(ds, "WKB A0", panel)
        ell = l0 + vt * (t - t[0])
        np.testing.assert_allclose(a0, a0[0] * invariant(l0) / invariant(ell), rtol=1e-9)
        te, env = _curve(ds, "FE envelope", panel)
        ok = np.isfinite(env) & (np.interp(te, t, ell) > 1.0)
        ref = np.interp(te[ok], t, a0)
        # the WKB amplitude (eq. 21) carries an O(eps^2) relative error with
        # eps = |vt| / (l psi) <= 0.03 here (psi = 0.0176 at l = 1): below 1e-3
        assert np.max(np.abs(env[ok] - ref) / ref) < 1e-3
    ds.close()


def test_unknown_figure_is_one_line_error(capsys, tmp_path):
    assert main(["reproduce", "--figure", "1", "--no-progress", "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no paper figure 1" in err[0]


def test_registry_names_every_figure_of_the_paper():
    assert sorted(FIGURES) == list(range(2, 18))
    for n in FIGURES:
        assert scenario_files(n), f"figure {n} has no scenario file"
        assert callable(FIGURES[n].function), f"figure {n} has no figure function"
        assert FIGURES[n].function.__name__ == f"figure_{n}"


def _curves(ds: xr.Dataset, panel: str = "", xlabel: str = ""):
    """Every plotted line ``(x, y, attrs)`` of panel ``panel`` (all panels for "") on
    axes whose x label starts with ``xlabel``."""
    out = []
    for x, y, a, _ in _each_curve(ds):
        if (not panel or a.get("panel") == panel) and a["xlabel"].startswith(xlabel):
            if x.size >= 5 and np.all(np.isfinite(x)) and np.all(np.isfinite(y)):
                out.append((x, y, a))
    return out


def _matches(curves, rate_of, value_of, scales=(1.0,)):
    """True if some curve is the graph of ``value(rate)``, in either orientation and in
    one of the given unit scales (e.g. m or km): agreement to 1e-6 relative."""
    for x, y, _ in curves:
        for rates, values in ((x, y), (y, x)):
            for sc in scales:
                r = rate_of(rates)
                ok = np.isfinite(r) & (r > 0) & (r < 0.95)
                if ok.sum() < 5:
                    continue
                expect = value_of(r[ok]) * sc
                if np.allclose(values[ok], expect, rtol=1e-6, atol=0):
                    return True
    return False


def test_figure_10_deployment_charts_match_the_closed_forms(tmp_path):
    """Fig. 10 on a reduced mesh: the plotted stability boundary and safe elevation are
    the continuum closed form ``l* = Ft (1 - vt^2)`` and, on the n-element mesh, the FE
    form ``l*_FE = Ft (1 - vt^2 (1 - h + h^2/3)) / (1 - h/2)`` (docs/theory.md section 4)."""
    n = 8
    _, ds = _reproduce_one(tmp_path, 10, n)
    s = table1()
    h = 1.0 / n
    lc = lambda vt: s.Ft * (1.0 - vt**2)                                    # noqa: E731
    lfe = lambda vt: s.Ft * (1.0 - vt**2 * (1 - h + h * h / 3)) / (1 - h / 2)  # noqa: E731
    # one figure of four axes: panel (a) is drawn against the critical time (tbar*,
    # and its SI twin in hours below it), panel (b) against the rate
    pa = _curves(ds, xlabel="critical time")
    assert len(pa) == 16, [a["xlabel"] for _, _, a in pa]
    ident = lambda r: r                                                     # noqa: E731
    si_rate = lambda r: s.rate_to_nondim(r)                                 # noqa: E731
    # (a) t*(vt) = (l* - 1) / vt: nondimensional, or seconds against m/s
    t_c = lambda vt: (lc(vt) - 1.0) / vt                                    # noqa: E731
    t_fe = lambda vt: (lfe(vt) - 1.0) / vt                                  # noqa: E731
    assert (_matches(pa, ident, t_c) or _matches(pa, si_rate, t_c, (s.time_scale,))), \
        "no continuum boundary t*(vt) in panel a"
    assert (_matches(pa, ident, t_fe) or _matches(pa, si_rate, t_fe, (s.time_scale,))), \
        f"no {n}-element boundary t*(vt) in panel a"
    # (b) the safe elevation of the Table 1 system, l* L0 (m or km, or nondimensional)
    pb = _curves(ds, xlabel="rate")
    assert len(pb) == 16 and all(a["ylabel"] in ("h* / L0", "maximum safe elevation [km]")
                                 for _, _, a in pb)
    scales = (1.0, s.reference_length, s.reference_length / 1e3)
    assert (_matches(pb, ident, lc, scales) or _matches(pb, si_rate, lc, scales)), \
        "no continuum safe elevation h*(vt) for F_b = 500 kN in panel b"
    # the filter is by panel: neither closed form is found in the other panel
    assert not (_matches(pb, ident, t_c) or _matches(pa, ident, lc, scales)), \
        "panel a and b data are mixed up"
    ds.close()


def test_parallel_run_matches_serial_run(tmp_path):
    """Figures made in worker processes (--jobs 2) carry the same data as in-process."""
    par = _run(tmp_path / "par", "--figure", "4", "10", "--mesh", "8", "--reduced",
               "--jobs", "2")
    assert [r["status"] for r in par["figures"]] == ["ok", "ok"]
    assert par["jobs"] == 2 and par["wall_seconds"] > 0
    _run(tmp_path / "ser", "--figure", "10", "--mesh", "8", "--reduced", "--jobs", "1")
    a = xr.open_dataset(tmp_path / "par" / "out" / "fig10.nc")
    b = xr.open_dataset(tmp_path / "ser" / "out" / "fig10.nc")
    assert set(a.variables) == set(b.variables) and len(a.data_vars) >= 3
    for v in a.variables:
        np.testing.assert_array_equal(a[v].values, b[v].values)
    a.close()
    b.close()


def test_bad_jobs_is_one_line_error(capsys, tmp_path):
    assert main(["reproduce", "--figure", "4", "--jobs", "0", "--out", str(tmp_path),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "jobs" in err[0]


def test_figures_integrate_with_the_figure_kernels_and_restore_the_default(tmp_path,
                                                                             monkeypatch):
    """The time integrations of a figure use ``FIGURE_KERNELS`` (recorded in the results'
    ``integrator.kernels``), and the caller's default of ``simulate`` is left as it was."""
    before = integrate.DEFAULT_KERNELS
    for kernels in ("numpy", "numba"):
        monkeypatch.setattr(reproduce, "FIGURE_KERNELS", kernels)
        rec = reproduce.run_figure(13, tmp_path / kernels, mesh=8, reduced=True)
        assert rec.status == "ok", rec
        with xr.open_dataset(tmp_path / kernels / "fig13_results.nc") as ds:
            assert ds.attrs["integrator.kernels"] == kernels
        assert integrate.DEFAULT_KERNELS == before


def test_a_figure_process_does_not_load_the_compiled_kernels(tmp_path):
    """Without ``TETHERDYN_KERNELS`` a process making a time-domain figure never imports
    numba (about 110 MB of resident memory per worker, docs/performance.md)."""
    env = {k: v for k, v in os.environ.items() if k != "TETHERDYN_KERNELS"}
    code = ("import sys; from tetherdyn.reproduce import run_figure; "
            f"r = run_figure(13, {str(tmp_path)!r}, mesh=8, reduced=True); "
            "print(r.status, 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, check=True).stdout.split()
    assert out == ["ok", "False"], out


@pytest.mark.skipif(platform.libc_ver()[0] != "glibc", reason="glibc's malloc_trim")
def test_release_memory_hands_freed_heap_pages_back():
    """Freed blocks in the middle of the C heap stay resident until ``release_memory``
    returns them: 19 freed 4 MB arrays below a live one (after a 16 MB array freed, glibc
    serves 4 MB blocks from the heap). After it, the process holds no more than the live
    array and a margin above what it held before the arrays (without it, about 76 MB
    more: ``gc.collect`` alone returns none of it)."""
    code = """
import os, numpy as np
from tetherdyn.reproduce import release_memory
def rss():
    with open("/proc/self/statm") as fh:
        return int(fh.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
start = rss()
big = np.ones(2_000_000)
del big
blocks = [np.ones(500_000) for _ in range(20)]
last = blocks.pop()
del blocks
held = rss()
release_memory()
print((held - start) / 1e6, (rss() - start) / 1e6)
"""
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    held, after = (float(x) for x in res.stdout.split())
    if held < 40.0:     # this allocator returned the blocks at free: nothing to release
        pytest.skip(f"the freed blocks were not kept resident ({held:.0f} MB held)")
    # the live 4 MB array, plus 12 MB for the allocator's and the interpreter's own pages
    assert after < 16.0, (held, after)
