"""Operating envelope: grid continuation gives the single-point equilibria; limits."""

from __future__ import annotations

import numpy as np
import pytest

from tetherdyn import operating, table1
from tetherdyn.errors import InputError
from tetherdyn.operating import LIMITS, operating_envelope, write_envelope
from tetherdyn.results import read_netcdf
from tetherdyn.statics import StaticsProblem, solve_equilibrium
from tetherdyn.tethermodel import HorizontalWind
from tetherdyn.wind import RepresentativeProfile
from tetherdyn.windplots import envelope_figure

S = table1()
L_STAR = S.net_lift / (S.tether_mass_per_length * S.gravity)


@pytest.fixture(scope="module")
def envelope():
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7, working_load_n=4.2e5)
    return p, operating_envelope(p, [0.0, 16.0, 28.0], np.linspace(2000.0, 11000.0, 6),
                                 mesh=10, min_elevation_deg=20.0)


def test_grid_equals_single_solves(envelope):
    p, ds = envelope
    for i, u in enumerate(ds["wind_speed"].values):
        q = p.with_wind(HorizontalWind.uniform(float(u)) if u else None)
        for j in (0, 3):
            e = solve_equilibrium(q, float(ds["length"][j]), mesh=10)
            assert ds["altitude_m"][i, j] == pytest.approx(e.altitude_m, rel=1e-9)
            assert ds["winch_tension_n"][i, j] == pytest.approx(e.winch_tension_n, rel=1e-8)


def test_limits(envelope):
    _, ds = envelope
    lim = ds["limit"].values
    lengths = ds["length"].values
    # zero wind: touchdown exactly beyond L* = (F_b - m g)/(rhoA g)
    assert np.all((lim[0] == LIMITS.index("touchdown")) == (lengths > L_STAR))
    assert ds["first_limit"][1] == LIMITS.index("min_elevation")
    assert ds["first_limit"][2] == LIMITS.index("working_load")
    assert np.isnan(ds["max_altitude_m"][2])
    assert np.all(np.isfinite(ds["altitude_m"].values))


def test_dataset_files_and_figure(envelope, tmp_path):
    _, ds = envelope
    assert ds.attrs["Conventions"] == "CF-1.10"
    for name in list(ds.data_vars) + ["wind_speed", "length"]:
        assert ds[name].attrs["units"] and ds[name].attrs["long_name"]
    back = read_netcdf(write_envelope(ds, tmp_path / "env.nc"))
    np.testing.assert_allclose(back["altitude_m"], ds["altitude_m"])
    csv = write_envelope(ds, tmp_path / "env.csv").read_text().splitlines()
    assert csv[0].startswith("wind_speed,length,altitude_m") and len(csv) == 1 + 18
    fig = envelope_figure(ds)
    assert fig.axes[0].get_ylabel().startswith("aerostat altitude")
    with pytest.raises(InputError):
        write_envelope(ds, tmp_path / "env.xlsx")


def test_scaled_profile_and_bad_grid():
    p = StaticsProblem.from_system(S, axial_stiffness_n=5e7)
    prof = HorizontalWind(RepresentativeProfile())
    ds = operating_envelope(p, [5.0], [3000.0, 6000.0], profile=prof, mesh=8)
    assert np.all(ds["altitude_m"].values > 0) and "at 10 m" in ds["wind_speed"].long_name
    with pytest.raises(InputError):
        operating_envelope(p, [5.0], [3000.0, 2000.0])


def test_a_failed_solve_with_lift_left_is_an_error_not_a_limit(monkeypatch):
    """A solve that fails while the aerostat still has net lift at that altitude is not
    'lift exhausted': the envelope stops with the wind speed and length named."""
    prob = StaticsProblem.from_system(table1(), axial_stiffness_n=5e7)
    real = operating.solve_equilibrium

    def failing(problem, length_m, **kw):
        if length_m > 3000.0:
            raise InputError("no convergence (injected)")
        return real(problem, length_m, **kw)

    monkeypatch.setattr(operating, "solve_equilibrium", failing)
    with pytest.raises(InputError, match=r"wind speed 5 m/s, L = 4000 m: .*injected"):
        operating_envelope(prob, [5.0], [2000.0, 4000.0], mesh=6)
