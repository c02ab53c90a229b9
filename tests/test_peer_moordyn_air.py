"""MoorDyn in air against the nonlinear tether, on the same segments (NONLINEAR.md section 7).

With what differs matched (gravity, the tether's air buoyancy, tether drag off, no
unsteady-wind force, lumped masses) the two codes solve the same discrete equations: a
lumped line with half-segment weights, elastic segments ``EA eps``, the aerostat's
buoyancy, weight and drag on the top node. What separates them is MoorDyn's settling
residual (equilibrium) and the two time integrators' errors (gust response).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import peer_moordyn_air as bench

LENGTH = 1000.0     # m: small cases, so the tests are quick
SEGMENTS = 5


@pytest.fixture(scope="module")
def spec():
    return bench.physical_spec()


def test_benchmark_skips_without_moordyn(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "moordyn", None)   # makes `import moordyn` fail
    bench.main()
    out = capsys.readouterr().out
    assert out.startswith("skipped: MoorDyn is not installed")
    assert "pip install -e '.[peers]'" in out


def test_matched_gravity_keeps_the_weights_and_the_net_lift(spec):
    gp, bp = bench.matched_gravity(spec)
    rho_a, m, g = spec["mass_per_length"], spec["aerostat_mass"], spec["g"]
    # MoorDyn's tether weight per metre: (rhoA - rho pi d^2 / 4) g
    md_weight = (rho_a - spec["rho"] * math.pi / 4 * spec["diameter"] ** 2) * g
    assert rho_a * gp == pytest.approx(md_weight, rel=1e-14)
    assert bp - m * gp == pytest.approx(spec["buoyancy"] - m * g, rel=1e-14)


def test_vertical_lumped_state_balances_every_node(spec):
    z = bench.vertical_lumped_state(spec, LENGTH, 8)
    ell = LENGTH / 8
    tension = spec["ea"] * (np.diff(z) / ell - 1.0)
    w_node = bench.matched_gravity(spec)[0] * spec["mass_per_length"] * ell
    np.testing.assert_allclose(np.diff(tension), w_node, rtol=1e-8)
    _, V = bench.aerostat_forces(spec, 0.0)
    assert tension[-1] + 0.5 * w_node == pytest.approx(V, rel=1e-12)


def test_moordyn_equilibrium_equals_the_fe_equilibrium_on_the_same_segments(spec):
    """Equilibrium within about 1e-6 relative (aerostat position, winch tension).

    Both codes' static equations are the same lumped line, so the difference is MoorDyn's
    settling residual: it stops when the aerostat moved less than SETTLE_TOL = 1e-8 L in
    SETTLE_WINDOW_S = 100 s. A mode decaying with time constant tau then has
    ``SETTLE_TOL L / (1 - exp(-100 s / tau))`` left; the slowest (overdamped pendulum)
    mode has tau of order 100 s (1.6e-8 L), and the bound 1e-6 L allows tau up to 1e4 s.
    The tensions follow the position to the same relative order (a displacement
    ``delta`` turns the line's pull by ``delta / L``). Against the closed form both carry
    the same second-order discretisation error, far above that.
    """
    pytest.importorskip("moordyn")
    dtm = bench.md_step_limit(spec, LENGTH, SEGMENTS)
    md, _ = bench.md_equilibrium(spec, LENGTH, SEGMENTS, dtm)
    td, _ = bench.td_equilibrium(spec, LENGTH, SEGMENTS)
    tau_max = 1e4                                   # s
    settle = bench.SETTLE_TOL / (1.0 - math.exp(-bench.SETTLE_WINDOW_S / tau_max))
    assert settle < 1.1e-6
    assert np.linalg.norm(md.top - td.top) <= settle * np.linalg.norm(td.top)
    assert md.winch_tension == pytest.approx(td.winch_tension, rel=settle)
    assert md.first_segment_tension == pytest.approx(td.first_segment_tension, rel=settle)
    # the equal discretisation error against the closed form is visible, and shared
    cf = bench.closed_form(spec, LENGTH)
    r_cf = np.array([cf["x_top_m"], 0.0, cf["z_top_m"]])
    e_md, e_td = np.linalg.norm(md.top - r_cf), np.linalg.norm(td.top - r_cf)
    assert e_td > 1e3 * np.linalg.norm(md.top - td.top)
    assert e_md == pytest.approx(e_td, rel=1e-2)
    # the FE winch reaction is exact for linear elements
    assert td.winch_tension == pytest.approx(cf["winch_tension_n"], rel=1e-9)


def test_gust_response_on_the_same_segments(spec, monkeypatch):
    """Gust step 10 -> 15 m/s at fixed length: the aerostat paths agree within 1e-3.

    Measure: the largest aerostat displacement difference over the run divided by the
    response amplitude (the largest displacement from the start). Both start from the
    same FE equilibrium. MoorDyn's RK4 at its axial step has a lateral time error of order
    (omega dt)^4 with omega dt below 1e-2; tetherdyn's generalized-alpha holds the local
    position error to 1e-6 (+ 1e-6 m) per step, some 1e-5 of the amplitude over the run.
    That the difference is tetherdyn's time error is checked by its order: with the local
    error held to rtol, a second-order method takes steps ~ rtol^(1/3), so its global error
    goes as rtol^(2/3): ten times smaller rtol, 10^(2/3) = 4.6 times smaller difference.
    """
    pytest.importorskip("moordyn")
    monkeypatch.setattr(bench, "LENGTH_M", LENGTH)
    monkeypatch.setattr(bench, "GUST_DURATION_S", 200.0)
    dtm = bench.md_step_limit(spec, LENGTH, SEGMENTS)
    start = bench.td_start(spec, "b", SEGMENTS)
    md = bench.md_track(spec, "b", SEGMENTS, dtm, start)
    td = bench.td_track(spec, "b", SEGMENTS, 1e-6)
    np.testing.assert_allclose(md.top[0], td.top[0], atol=1e-9)
    amplitude = np.max(np.linalg.norm(td.top - td.top[0], axis=1))
    assert amplitude > 0.05 * LENGTH            # a real response, not a twitch
    diff = np.max(np.linalg.norm(md.top - td.top, axis=1))
    assert diff <= 1e-3 * amplitude
    finer = bench.td_track(spec, "b", SEGMENTS, 1e-7)
    ratio = diff / np.max(np.linalg.norm(md.top - finer.top, axis=1))
    assert 10 ** (2 / 3) / 1.5 < ratio < 10 ** (2 / 3) * 1.5, ratio


def test_mean_stretch_is_the_elastic_catenarys_mean_stretch(spec):
    """(c)'s drag factor against the closed form, tether drag off and a slow pay-out.

    Without tether drag the quasi-static states are elastic catenaries: tension
    ``T(s) = sqrt(H^2 + (V_b + w s)^2)``, stretched length ``L + int T ds / EA``. The lumped
    line's segment tension is the continuum tension at the segment's middle, so its sum
    is the midpoint rule (relative error ``h^2 w^2 H^2 / (24 T^4)``, below 1e-7 here); at
    1 mm/s the aerostat's drag changes by ``H v / U``, 1e-5 of the tension. The mean of
    the stretch over the lengths then agrees to 1e-4 of the strain.
    """
    still = dict(spec, cdn=0.0, cdt=0.0)
    rate = 1e-3
    got = bench.mean_stretch(still, 10, rate_m_s=rate)
    H, V = bench.aerostat_forces(spec, spec["wind"])
    w = (spec["mass_per_length"] - bench.displaced_mass_per_length(spec)) * spec["g"]

    def tension_integral(u):       # int sqrt(H^2 + u^2) du
        return 0.5 * (u * math.hypot(H, u) + H * H * math.asinh(u / H))

    lengths = np.linspace(bench.PAYOUT_START_M, bench.PAYOUT_END_M, bench.STRETCH_SAMPLES)
    strain = [(tension_integral(V) - tension_integral(V - w * L)) / (w * spec["ea"] * L)
              for L in lengths]
    want = 1.0 + float(np.mean(strain))
    assert got - 1.0 == pytest.approx(want - 1.0, rel=1e-4)
    # and the factor (c) gives MoorDyn: only the tether drag coefficients change
    md = bench.matched_drag(spec, got)
    assert md["cdn"] == spec["cdn"] * got and md["cdt"] == spec["cdt"] * got
    assert {k: v for k, v in md.items() if k not in ("cdn", "cdt")} == \
        {k: v for k, v in spec.items() if k not in ("cdn", "cdt")}
