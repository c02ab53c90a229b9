"""`tetherdyn reproduce`: the paper's figures with the data they plot.

The checks read the NetCDF file of plotted data written beside each PNG and compare the
curves with closed forms computed here, independently of the figure code.
"""

from __future__ import annotations

import json
import math
import struct
from pathlib import Path

import numpy as np
import xarray as xr

from tetherdyn.cli import main
from tetherdyn.system import table1


def _png_size(path: Path) -> tuple[int, int]:
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n", f"{path.name} is not a PNG"
    return struct.unpack(">II", head[16:24])


def _curve(ds: xr.Dataset, label: str, panel: str = ""):
    """``(x, y)`` of the plotted line with legend entry ``label`` (in panel ``panel``)."""
    prefix = f"{panel}_" if panel else ""
    names = [v for v in ds.data_vars if v.startswith(prefix) and v.endswith("_y")
             and ds[v].attrs.get("label") == label]
    assert names, f"no curve labelled {label!r} in panel {panel!r}"
    y = names[0]
    return ds[y[:-2] + "_x"].values, ds[y].values


def _run(tmp_path: Path, *args: str) -> dict:
    out = tmp_path / "out"
    code = main(["reproduce", "--out", str(out), "--no-progress", *args])
    manifest = json.loads((out / "manifest.json").read_text())
    assert code == 0, manifest
    return manifest


def test_time_domain_figure_2_envelope_follows_the_adiabatic_invariant(tmp_path):
    """Fig. 2 on a reduced mesh: four panels; the WKB envelope is eq. 21 and the FE
    envelope follows it (slow deployment, vt = 5e-4)."""
    manifest = _run(tmp_path, "--figure", "2", "--mesh", "8", "--reduced", "--jobs", "1")
    rec = manifest["figures"][0]
    assert rec["status"] == "ok" and rec["images"] == [f"fig2{p}.png" for p in "abcd"]
    out = tmp_path / "out"
    for name in rec["images"]:
        w, h = _png_size(out / name)
        assert w > 300 and h > 150
    ds = xr.open_dataset(out / "fig2.nc")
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


def test_unknown_figure_is_one_line_error(capsys):
    assert main(["reproduce", "--figure", "1", "--no-progress"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "no paper figure 1" in err[0]


def test_registry_names_every_figure_of_the_paper():
    from tetherdyn.reproduce import FIGURES, scenario_files

    assert sorted(FIGURES) == list(range(2, 18))
    for n in FIGURES:
        assert scenario_files(n), f"figure {n} has no scenario file"
