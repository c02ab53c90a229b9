"""Lift planning: maximum safe elevation and required buoyancy."""

from __future__ import annotations

import pytest

import tetherdyn as td
from tetherdyn import exact, planning
from tetherdyn.cli import main
from tetherdyn.errors import InputError

S = td.table1()


def test_max_safe_elevation_is_the_divergence_length():
    h = planning.max_safe_elevation(S, 1.2)
    assert abs(h.continuum_m - exact.divergence_length(S, 1.2)) < 1e-9
    assert abs(h.fe_m - exact.fe_divergence_length(S, 1.2, 50)) < 1e-8 * h.fe_m
    # Table 1 at 1.2 m/s: essentially the zero-base-tension height
    assert abs(h.continuum_m / S.zero_base_tension_length - 1) < 1e-4


def test_max_safe_elevation_with_acceleration_converges_to_continuum():
    a = 0.02
    ref = exact.divergence_length(S, 1.2, a)
    errs = [planning.max_safe_elevation(S, 1.2, a, n_elements=n).fe_m - ref
            for n in (25, 50, 100)]
    assert errs[0] > errs[1] > errs[2] > 0
    assert abs(errs[0] / errs[1] - 2) < 0.05 and abs(errs[1] / errs[2] - 2) < 0.05


def test_required_buoyancy_round_trip():
    target = 12000.0
    r = planning.required_buoyancy(S, target, 1.2)
    s2 = S.with_buoyancy(r.buoyancy_n)
    assert abs(exact.divergence_length(s2, 1.2) / target - 1) < 1e-12
    s3 = S.with_buoyancy(r.fe_buoyancy_n)
    assert abs(exact.fe_divergence_length(s3, 1.2, 50) / target - 1) < 1e-9
    assert r.margin_n < 0 and r.fe_buoyancy_n < r.buoyancy_n


def test_plan_bad_input():
    with pytest.raises(InputError, match="empties the tether"):
        planning.max_safe_elevation(S, -1.0)
    with pytest.raises(InputError):
        planning.required_buoyancy(S, -5.0, 1.0)
    with pytest.raises(TypeError):
        planning.max_safe_elevation(S, 1.0, elements=3)


def test_plan_command(capsys):
    assert main(["plan", "--target-elevation", "12km", "--rate", "1.2"]) == 0
    out = capsys.readouterr().out
    assert "NOT reachable" in out and "9591" in out and "588.6" in out
    assert main(["plan", "--target-elevation", "5km", "--rate", "1.2"]) == 0
    assert "margin" in capsys.readouterr().out
    assert main(["plan", "--target-elevation", "12 furlongs", "--rate", "1.2"]) == 2
    assert "furlongs" in capsys.readouterr().err
    assert main(["plan", "--target-elevation", "5km", "--rate", "1.2", "--elements", "0"]) == 2
    assert "--elements must be a positive integer" in capsys.readouterr().err
