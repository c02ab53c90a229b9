"""Lift planning: maximum safe elevation and required buoyancy."""

from __future__ import annotations

import pytest

import tetherdyn as td
from tetherdyn import exact, planning
from tetherdyn.cli import main
from tetherdyn.errors import InputError

S = td.table1()


def _divergence_length_formula(s, v, a=0.0):
    """``L* = (F - m a - rhoA v^2) / (rhoA (g + a))`` written out (docs/theory.md section 4)."""
    return ((s.net_lift - s.aerostat_mass * a - s.tether_mass_per_length * v**2)
            / (s.tether_mass_per_length * (s.gravity + a)))


@pytest.mark.parametrize("elements", [7, 50])
@pytest.mark.parametrize("rate", [0.5, 1.2, 40.0])
def test_max_safe_elevation_against_the_closed_forms(rate, elements):
    """Continuum ceiling: the zero-effective-base-tension formula; FE ceiling at zero
    acceleration (planning's closed form, Sylvester's law on the first element): the
    length where the Sturm bisection of the stiffness pencil finds K singular."""
    h = planning.max_safe_elevation(S, rate, elements=elements)
    assert h.elements == elements and h.rate_m_s == rate and h.acceleration_m_s2 == 0.0
    assert abs(h.continuum_m - _divergence_length_formula(S, rate)) < 1e-9
    sturm = S.length_to_si(float(td.stability.critical_length_nondim(
        elements, S.Ft, S.rate_to_nondim(rate))))
    assert abs(h.fe_m - sturm) < 1e-8 * h.fe_m
    assert h.fe_m > h.continuum_m
    a = 0.02
    ha = planning.max_safe_elevation(S, rate, a, elements=elements)
    assert abs(ha.continuum_m - _divergence_length_formula(S, rate, a)) < 1e-9
    assert ha.continuum_m < h.continuum_m


def test_max_safe_elevation_at_table1_is_the_zero_base_tension_height():
    h = planning.max_safe_elevation(S, 1.2)
    assert h.elements == 50
    # Table 1 at 1.2 m/s: essentially the zero-base-tension height
    assert abs(h.continuum_m / S.zero_base_tension_length - 1) < 1e-4


@pytest.mark.parametrize("target, rate, acceleration, elements",
                         [(12000.0, 1.2, 0.0, 50), (5000.0, 30.0, 0.0, 20),
                          (8000.0, 1.2, 0.05, 25), (3000.0, 10.0, -0.5, 40)])
def test_required_buoyancy_then_max_safe_elevation_returns_the_target(
        target, rate, acceleration, elements):
    """Inverse identity: the ceiling at the buoyancy required for a target is the target,
    for the continuum and for the FE model of the same mesh."""
    r = planning.required_buoyancy(S, target, rate, acceleration, elements=elements)
    assert r.elements == elements and r.target_elevation_m == target
    h = planning.max_safe_elevation(S.with_buoyancy(r.buoyancy_n), rate, acceleration,
                                    elements=elements)
    assert abs(h.continuum_m / target - 1) < 1e-12
    h_fe = planning.max_safe_elevation(S.with_buoyancy(r.fe_buoyancy_n), rate, acceleration,
                                       elements=elements)
    assert abs(h_fe.fe_m / target - 1) < 1e-9
    assert r.fe_buoyancy_n < r.buoyancy_n
    assert r.margin_n == pytest.approx(S.buoyancy - r.buoyancy_n, rel=1e-15)


def test_max_safe_elevation_with_acceleration_converges_to_continuum():
    a = 0.02
    ref = exact.divergence_length(S, 1.2, a)
    errs = [planning.max_safe_elevation(S, 1.2, a, elements=n).fe_m - ref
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
    with pytest.raises(InputError, match="-g"):
        planning.required_buoyancy(S, 5000.0, 1.0, -20.0)
    with pytest.raises(InputError, match="at least 2 elements"):
        planning.max_safe_elevation(S, 1.0, elements=1)


def test_describe_plan():
    text = planning.describe_plan(S, 12000.0, 1.2, elements=20)
    assert "NOT reachable" in text and "20-element model" in text
    h = planning.max_safe_elevation(S, 1.2, elements=20)
    assert f"{h.continuum_m:.6g} m (continuum)" in text
    assert "margin" in planning.describe_plan(S, 5000.0, 1.2)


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
