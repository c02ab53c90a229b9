"""Deployment profiles: consistency of l, ldot, lddot, the builders' promises, refusals."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from tetherdyn import InputError, table1
from tetherdyn.deployment import (
    Deployment,
    concatenate,
    constant_acceleration,
    constant_rate,
    from_table,
    hold,
    start_cruise_stop,
)

S = table1(reference_length=10.0)


def _si(dep, t_s):
    return dep.state_si(np.asarray(t_s, dtype=float))


def _check_derivatives_by_finite_differences(dep):
    """Central differences of l (nondimensional) against ldot and lddot, away from joints."""
    t0, t1 = dep.horizon_nondim
    dt = 1e-3 * (t1 - t0)
    joints = dep.ppoly.x
    t = np.linspace(t0 + 2 * dt, t1 - 2 * dt, 101)
    t = t[np.min(np.abs(t[:, None] - joints[None, :]), axis=1) > 2 * dt]
    ell, ld, ldd = dep.state_nondim(t)
    lp, lm = dep.length_nondim(t + dt), dep.length_nondim(t - dt)
    scale = np.max(np.abs(dep.length_nondim(np.linspace(t0, t1, 50))))
    # truncation of the central differences ~ dt^2 l''' / 6 and dt^2 l'''' / 12 (the
    # profiles are polynomials of degree <= 4 between joints); roundoff ~ eps l / dt
    fd1 = (lp - lm) / (2 * dt)
    fd2 = (lp - 2 * ell + lm) / dt**2
    d3 = np.abs(dep.ppoly(t, 3)) if dep.ppoly.c.shape[0] > 3 else 0.0
    d4 = np.abs(dep.ppoly(t, 4)) if dep.ppoly.c.shape[0] > 4 else 0.0
    np.testing.assert_array_less(np.abs(fd1 - ld), dt**2 * d3 / 6 * 1.01 + 1e-13 * scale / dt)
    np.testing.assert_array_less(np.abs(fd2 - ldd), dt**2 * d4 / 12 * 1.01
                                 + 1e-13 * scale / dt**2)


PROFILES = {
    "constant_rate": lambda: constant_rate(S, 1.2, 3000.0),
    "reel_in": lambda: constant_rate(S, -0.8, 1000.0, initial_length_m=2000.0),
    "constant_acceleration": lambda: constant_acceleration(S, 0.01, 400.0),
    "start_cruise_stop": lambda: start_cruise_stop(S, 1.2, 300.0, target_length_m=5000.0),
    "cruise_until": lambda: start_cruise_stop(S, 1.2, 300.0, cruise_until_s=1000.0,
                                              hold_time_s=200.0),
    "hold": lambda: hold(S, 100.0, length_m=300.0),
}


@pytest.mark.parametrize("name", list(PROFILES))
def test_rate_and_acceleration_are_derivatives_of_length(name):
    _check_derivatives_by_finite_differences(PROFILES[name]())


def test_constant_rate():
    dep = constant_rate(S, 1.2, 3000.0, initial_length_m=50.0)
    t = np.linspace(0.0, 3000.0, 7)
    L, v, a = _si(dep, t)
    np.testing.assert_allclose(L, 50.0 + 1.2 * t, rtol=1e-14)
    np.testing.assert_allclose(v, 1.2, rtol=1e-14)
    np.testing.assert_allclose(a, 0.0, atol=1e-15)
    assert dep.duration_s == pytest.approx(3000.0, rel=1e-14)
    # default initial length L0, and l(0) = 1 in nondimensional terms
    assert constant_rate(S, 1.0, 10.0).length_nondim(0.0) == pytest.approx(1.0)
    assert dep.time_at_length_nondim(S.length_to_nondim(1250.0)) == pytest.approx(
        S.time_to_nondim(1000.0), rel=1e-12)
    assert dep.time_at_length_nondim(S.length_to_nondim(1e6)) is None


def test_time_at_length_first_crossing_and_after():
    # L = 200 - 2 t + 0.01 t^2 [m]: 150 m at t = 100 (1 -+ 1/sqrt(2)) s
    dep = constant_acceleration(S, 0.02, 300.0, initial_length_m=200.0, initial_rate_m_s=-2.0)
    l150 = S.length_to_nondim(150.0)
    t_a, t_b = 100.0 * (1.0 - 0.5 ** 0.5), 100.0 * (1.0 + 0.5 ** 0.5)
    assert S.time_to_si(dep.time_at_length_nondim(l150)) == pytest.approx(t_a, rel=1e-12)
    t = dep.time_at_length_nondim(l150, after=S.time_to_nondim(100.0))
    assert S.time_to_si(t) == pytest.approx(t_b, rel=1e-12)
    assert dep.time_at_length_nondim(l150, after=S.time_to_nondim(200.0)) is None


def test_a_deployment_built_on_a_scipy_spline():
    """``Deployment(system, ppoly)`` takes any scipy piecewise polynomial, a subclass such
    as ``CubicSpline`` too: the length crossings (critical time, length floor) and the
    check that the length stays positive work on it. Here the spline of the exact
    quadratic ``l(t) = 1 + 0.01 t^2`` is exact, so ``l = 1.0025`` is crossed at ``t = 0.5``."""
    t = np.linspace(0.0, 1.0, 6)
    dep = Deployment(S, CubicSpline(t, 1.0 + 0.01 * t * t))
    assert dep.time_at_length_nondim(1.0025) == pytest.approx(0.5, rel=1e-12)
    assert dep.time_at_length_nondim(3.0) is None
    with pytest.raises(InputError, match="length reaches zero"):
        Deployment(S, CubicSpline(t, 0.005 - 0.01 * t))


def test_constant_acceleration_from_rest_and_from_a_rate():
    dep = constant_acceleration(S, 0.02, 100.0, initial_length_m=30.0)
    t = np.linspace(0.0, 100.0, 5)
    L, v, a = _si(dep, t)
    np.testing.assert_allclose(L, 30.0 + 0.01 * t**2, rtol=1e-14)
    np.testing.assert_allclose(v, 0.02 * t, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(a, 0.02, rtol=1e-13)
    dep = constant_acceleration(S, -0.01, 100.0, initial_length_m=30.0, initial_rate_m_s=1.0)
    L, v, _ = _si(dep, t)
    np.testing.assert_allclose(L, 30.0 + t - 0.005 * t**2, rtol=1e-14)
    np.testing.assert_allclose(v, 1.0 - 0.01 * t, rtol=1e-13)


def test_hold():
    dep = hold(S, 60.0, length_m=400.0)
    L, v, a = _si(dep, [0.0, 30.0, 60.0])
    np.testing.assert_allclose(L, 400.0, rtol=1e-15)
    assert np.all(v == 0.0) and np.all(a == 0.0)


def _joint_values(dep, k):
    """``(left, right)`` values of l, ldot, lddot at joint ``k``: the piece ending there
    evaluated at its end, and the piece starting there at its start."""
    pp = dep.ppoly
    dx = pp.x[k] - pp.x[k - 1]
    out = []
    for d in range(3):
        left = np.polyval(np.polyder(pp.c[:, k - 1], d), dx)
        right = np.polyval(np.polyder(pp.c[:, k], d), 0.0)
        out.append((left, right))
    return out


def test_start_cruise_stop_reaches_the_target_at_rest_smoothly():
    v, T = 1.2, 400.0
    dep = start_cruise_stop(S, v, T, target_length_m=5000.0)
    t_end = dep.duration_s
    L, Ld, Ldd = _si(dep, t_end)
    assert float(L) == pytest.approx(5000.0, rel=1e-13)
    assert abs(float(Ld)) < 1e-12 and abs(float(Ldd)) < 1e-12
    L0, Ld0, Ldd0 = _si(dep, 0.0)
    assert float(L0) == pytest.approx(S.reference_length) and float(Ld0) == 0 == float(Ldd0)
    # duration: two ramps (each covering v T / 2) and a cruise
    assert t_end == pytest.approx(2 * T + (5000.0 - 10.0 - v * T) / v, rel=1e-12)
    # cruise at the rate, peak rate = v
    _, rates, accs = _si(dep, np.linspace(0.0, t_end, 2001))
    assert rates.max() == pytest.approx(v, rel=1e-12)
    assert np.all(rates >= -1e-12)
    # acceleration is continuous at every joint (and so are l and ldot)
    for k in range(1, dep.ppoly.x.size - 1):
        for d, (left, right) in enumerate(_joint_values(dep, k)):
            scale = [5000.0 / S.length_scale, S.rate_to_nondim(v),
                     S.acceleration_to_nondim(1.5 * v / T)][d]
            assert abs(left - right) < 1e-12 * scale, (k, d)
    # the peak acceleration of the smoothstep ramp: 1.5 v / T
    assert np.abs(accs).max() == pytest.approx(1.5 * v / T, rel=1e-4)


def test_start_cruise_stop_cruise_until_and_hold():
    v, T = -0.5, 100.0
    dep = start_cruise_stop(S, v, T, cruise_until_s=1000.0, initial_length_m=2000.0,
                            hold_time_s=50.0)
    # stop begins at 1000 s, ends at rest 1100 s, then hold 50 s
    assert dep.duration_s == pytest.approx(1150.0, rel=1e-13)
    L_end = 2000.0 + v * T / 2 + v * (1000.0 - T) + v * T / 2
    for t in (1100.0, 1125.0, 1150.0):
        L, Ld, Ldd = _si(dep, t)
        assert float(L) == pytest.approx(L_end, rel=1e-13)
        assert abs(float(Ld)) < 1e-12 and abs(float(Ldd)) < 1e-12
    _, Ld, _ = _si(dep, 500.0)
    assert float(Ld) == pytest.approx(v, rel=1e-13)
    with pytest.raises(InputError, match="exactly one"):
        start_cruise_stop(S, 1.0, 10.0)
    with pytest.raises(InputError, match="exactly one"):
        start_cruise_stop(S, 1.0, 10.0, target_length_m=500.0, cruise_until_s=100.0)
    with pytest.raises(InputError, match="ramp"):
        start_cruise_stop(S, 1.0, 100.0, target_length_m=20.0)
    with pytest.raises(InputError, match="before the ramp ends"):
        start_cruise_stop(S, 1.0, 100.0, cruise_until_s=50.0)
    with pytest.raises(InputError, match="non-zero"):
        start_cruise_stop(S, 0.0, 100.0, cruise_until_s=500.0)
    with pytest.raises(InputError, match="hold_time"):
        start_cruise_stop(S, 1.0, 100.0, cruise_until_s=500.0, hold_time_s=-5.0)


# ------------------------------------------------------------------------- tables
def _write(tmp_path, text, name="profile.csv"):
    p = tmp_path / name
    p.write_text(text)
    return p


@pytest.mark.parametrize("coef", [(20.0, 0.5, 0.002, 0.0), (20.0, 0.5, 0.002, -3e-6)],
                         ids=["quadratic", "cubic"])
def test_from_table_reproduces_cubics_exactly(tmp_path, coef):
    c0, c1, c2, c3 = coef
    t = np.array([0.0, 13.0, 40.0, 41.0, 90.0, 150.0, 200.0])   # uneven spacing
    L = c0 + c1 * t + c2 * t**2 + c3 * t**3
    rows = "\n".join(f"{a:.17g},{b:.17g}" for a, b in zip(t, L, strict=True))
    p = _write(tmp_path, "# comment line\ntime_s,length_m\n" + rows + "\n")
    dep = from_table(S, p)
    tt = np.linspace(0.0, 200.0, 37)
    Lq, Vq, Aq = _si(dep, tt)
    np.testing.assert_allclose(Lq, c0 + c1 * tt + c2 * tt**2 + c3 * tt**3, rtol=1e-12)
    np.testing.assert_allclose(Vq, c1 + 2 * c2 * tt + 3 * c3 * tt**2, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(Aq, 2 * c2 + 6 * c3 * tt, rtol=1e-8, atol=1e-12)
    # same profile from arrays
    dep2 = from_table(S, time_s=t, length_m=L)
    np.testing.assert_allclose(dep2.length_nondim(dep.ppoly.x), dep.length_nondim(dep.ppoly.x),
                               rtol=1e-15)


def test_from_table_times_not_starting_at_zero(tmp_path):
    t = np.array([100.0, 150.0, 200.0, 300.0])
    dep = from_table(S, time_s=t, length_m=50.0 + 2.0 * t)
    # the profile starts at its first row
    assert dep.duration_s == pytest.approx(200.0, rel=1e-13)
    L, v, _ = _si(dep, 0.0)
    assert float(L) == pytest.approx(250.0, rel=1e-13) and float(v) == pytest.approx(2.0)


@pytest.mark.parametrize(
    "text, match",
    [
        ("time_s,length_m\n0,10\n20,30\n10,40\n", "strictly increasing"),
        ("time_s,len\n0,10\n20,30\n", "missing column 'length_m'"),
        ("time_s,length_m\n0,10\n20,abc\n40,50\n", "line 3 is not numeric"),
        ("time_s,length_m\n0,10\n", "at least two rows"),
        ("time_s,length_m\n0,10\n10,-5\n20,30\n", "positive"),
        ("time_s,length_m\n0,10\n10,nan\n20,30\n", "column 'length_m' at line 3"),
        ("# profile\n\ntime_s,length_m\n0,10\n20,x\n", "line 5 is not numeric"),
        ("", "empty"),
    ],
    ids=["unsorted", "missing-column", "non-numeric", "one-row", "negative", "nan",
         "line-after-comments", "empty"],
)
def test_from_table_refusals_name_the_problem(tmp_path, text, match):
    p = _write(tmp_path, text)
    with pytest.raises(InputError, match=match) as err:
        from_table(S, p)
    assert "\n" not in str(err.value)
    if text:
        assert str(p) in str(err.value)


def test_from_table_missing_file_and_missing_arrays(tmp_path):
    with pytest.raises(InputError, match="no such file"):
        from_table(S, tmp_path / "nope.csv")
    with pytest.raises(InputError, match="path or both"):
        from_table(S, time_s=np.array([0.0, 1.0]))


# -------------------------------------------------------------------- concatenate
def test_concatenate_joins_continuously():
    up = start_cruise_stop(S, 1.2, 100.0, target_length_m=1000.0)
    stay = hold(S, 300.0, length_m=1000.0)
    down = constant_acceleration(S, -0.001, 200.0, initial_length_m=1000.0)
    dep = concatenate(up, stay, down)
    assert dep.duration_s == pytest.approx(up.duration_s + 300.0 + 200.0, rel=1e-12)
    t_up = up.duration_s
    for t in (0.3 * t_up, 0.9 * t_up):
        np.testing.assert_allclose(_si(dep, t), _si(up, t), rtol=1e-12, atol=1e-14)
    L, _, _ = _si(dep, t_up + 150.0)
    assert float(L) == pytest.approx(1000.0, rel=1e-12)
    L, v, a = _si(dep, t_up + 300.0 + 100.0)
    assert float(L) == pytest.approx(1000.0 - 0.0005 * 100.0**2, rel=1e-12)
    assert float(v) == pytest.approx(-0.1, rel=1e-10)
    assert float(a) == pytest.approx(-0.001, rel=1e-10)
    _check_derivatives_by_finite_differences(dep)


def test_concatenate_rejects_jumps():
    with pytest.raises(InputError, match="jumps"):
        concatenate(constant_rate(S, 1.0, 100.0), hold(S, 50.0, length_m=500.0))
    # length continuous but the rate jumps from 1 m/s to 0
    first = constant_rate(S, 1.0, 100.0)
    with pytest.raises(InputError, match="jumps at t = 100"):
        concatenate(first, hold(S, 50.0, length_m=110.0))
    with pytest.raises(InputError, match="different systems"):
        concatenate(first, constant_rate(table1(), 1.0, 10.0, initial_length_m=110.0))
    with pytest.raises(InputError, match="at least one"):
        concatenate()


# ------------------------------------------------------------------- refusals
def test_descent_that_empties_the_tether_is_refused_naming_the_time():
    with pytest.raises(InputError, match=r"reaches zero at t = 1000 s") as err:
        constant_rate(S, -1.0, 2000.0, initial_length_m=1000.0)
    assert "\n" not in str(err.value)
    with pytest.raises(InputError, match=r"reaches zero at t = 100 s"):
        constant_acceleration(S, -0.1, 300.0, initial_length_m=500.0)
    # just short of empty is fine
    dep = constant_rate(S, -1.0, 999.0, initial_length_m=1000.0)
    lmin, tmin = dep.minimum_length_nondim()
    assert S.length_to_si(lmin) == pytest.approx(1.0, rel=1e-9)
    assert S.time_to_si(tmin) == pytest.approx(999.0, rel=1e-12)


def test_check_times():
    dep = constant_rate(S, 1.0, 100.0)
    t1 = dep.horizon_nondim[1]
    np.testing.assert_array_equal(dep.check_times_nondim([0.0, t1]), [0.0, t1])
    with pytest.raises(InputError, match="horizon"):
        dep.check_times_nondim([0.0, 1.01 * t1])
    with pytest.raises(InputError, match="horizon"):
        dep.check_times_nondim(-0.01 * t1)
    with pytest.raises(InputError, match="finite"):
        dep.check_times_nondim([0.0, float("nan")])


@pytest.mark.parametrize("kwargs, match", [
    (dict(rate_m_s=float("nan"), duration_s=10.0), "rate_m_s"),
    (dict(rate_m_s=1.0, duration_s=0.0), "duration_s"),
    (dict(rate_m_s=1.0, duration_s=10.0, initial_length_m=-1.0), "initial_length_m"),
    (dict(rate_m_s=1.0, duration_s=float("inf")), "duration_s"),
])
def test_builders_refuse_bad_numbers(kwargs, match):
    with pytest.raises(InputError, match=match):
        constant_rate(S, **kwargs)


def test_as_attrs():
    d = constant_rate(S, 1.0, 100.0, initial_length_m=20.0).as_attrs()
    assert d["deployment_kind"] == "constant_rate"
    assert d["initial_length_m"] == pytest.approx(20.0)
    assert d["final_length_m"] == pytest.approx(120.0)
    assert d["deployment_duration_s"] == pytest.approx(100.0)
