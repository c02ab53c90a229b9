"""Envelope extraction on signals with a known envelope."""

import numpy as np
import pytest

from tetherdyn.envelope import envelope, peaks
from tetherdyn.errors import InputError


def _modulated(nu, n=20001, periods=2, phase=0.3):
    """A(t) cos(t + phase) with A = 1 + 0.5 sin(nu t) over whole envelope periods."""
    t = np.linspace(0.0, periods * 2 * np.pi / nu, n)
    A = 1.0 + 0.5 * np.sin(nu * t)
    return t, A, A * np.cos(t + phase)


def test_peaks_exponential_decay_matches_peak_theory():
    # x = e^{-lam t} cos(w t): the peaks lie exactly on e^{-lam t} / sqrt(1 + (lam/w)^2)
    lam, w = 0.01, 1.0
    t = np.linspace(0.0, 300.0, 30001)
    x = np.exp(-lam * t) * np.cos(w * t)
    tp, ap = peaks(t, x)
    expected = np.exp(-lam * tp) / np.sqrt(1 + (lam / w) ** 2)
    # parabolic refinement with w dt = 0.01: vertex error O((w dt)^4) ~ 1e-8
    assert np.max(np.abs(ap / expected - 1)) < 1e-7
    # peaks every half period pi / w
    assert np.allclose(np.diff(tp), np.pi / w, rtol=1e-6)


def test_peaks_envelope_second_order_in_slowness():
    # bias delta^2/2 (delta = A'/(A w)) and PCHIP error O(h^2 A'') are both O(nu^2)
    errs = []
    for nu in (0.02, 0.01, 0.005):
        t, A, x = _modulated(nu)
        e = envelope(t, x)
        ok = np.isfinite(e)
        errs.append(np.max(np.abs(e[ok] / A[ok] - 1)))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 1.8)
    # delta <= 0.5 nu / 0.5 = nu: the bias alone is nu^2/2; interpolation adds h^2 A''/8
    nu = 0.005
    assert errs[-1] < nu**2 / 2 + (np.pi**2 / 8) * 0.5 * nu**2 / 0.5


def test_peaks_nan_outside_first_and_last_peak_and_nonuniform_sampling():
    rng = np.random.default_rng(1)
    t = np.sort(rng.uniform(0, 200, 40000))
    x = 2.0 * np.cos(t)
    e = envelope(t, x)
    first, last = np.flatnonzero(np.isfinite(e))[[0, -1]]
    assert t[first] > 0 and t[first] < np.pi + 0.1
    assert t[last] < 200 and t[last] > 200 - np.pi - 0.1
    assert np.allclose(e[first:last + 1], 2.0, rtol=1e-6)


def test_hilbert_exact_on_periodic_window():
    # Bedrosian: A band-limited below the carrier, whole periods -> exact to rounding
    t, A, x = _modulated(0.01, n=20001)
    t, A, x = t[:-1], A[:-1], x[:-1]          # periodic sampling (drop the repeated end)
    e = envelope(t, x, method="hilbert")
    assert np.max(np.abs(e - A)) < 1e-10


def test_hilbert_interior_on_non_periodic_window():
    t = np.linspace(0, 1303.0, 20001)
    A = 1.0 + 0.5 * np.sin(0.01 * t)
    x = A * np.cos(t + 0.3)
    e = envelope(t, x, method="hilbert")
    inner = (t > 100 * np.pi) & (t < t[-1] - 100 * np.pi)     # 50 periods from the ends
    # end jump of order 1 decays like 1/(2 pi k) at k periods: < 1/(2 pi 50) ~ 3e-3
    assert np.max(np.abs(e[inner] / A[inner] - 1)) < 1 / (2 * np.pi * 50)


def test_columns_processed_independently():
    t, A, x = _modulated(0.01)
    X = np.column_stack([x, 3 * x])
    for method in ("peaks", "hilbert"):
        E = envelope(t, X, method=method)
        assert E.shape == X.shape
        assert np.allclose(E[:, 1], 3 * E[:, 0], equal_nan=True)


def test_bad_input():
    t = np.linspace(0, 10, 100)
    with pytest.raises(InputError):
        envelope(t, np.cos(t), method="spline")
    with pytest.raises(InputError):
        envelope(t[::-1], np.cos(t))
    with pytest.raises(InputError):
        envelope(t, np.cos(t)[:50])
    with pytest.raises(InputError, match="half-cycle"):
        envelope(t[:20], np.cos(t[:20] * 0.01))
    with pytest.raises(TypeError):
        envelope(t, np.cos(t), mode="peaks")


def test_peaks_robust_to_noise_at_zero_crossings():
    # noise sigma makes spurious sign flips within sigma / |x'| of each zero crossing;
    # they must not create spurious (near-zero) peaks. Peak values then err by O(sigma)
    # (the parabola through three noisy samples moves its vertex by about sigma).
    rng = np.random.default_rng(7)
    sigma = 1e-2                        # 500 samples per period: flips at most crossings
    t, A, x = _modulated(0.01, n=100001)
    xn = x + sigma * rng.standard_normal(t.size)
    tp, ap = peaks(t, xn)
    assert tp.size == pytest.approx(t[-1] / np.pi, abs=2)     # one peak per half period
    e = envelope(t, xn)
    ok = np.isfinite(e)
    bias = 0.01**2 / 2 + (np.pi**2 / 8) * 0.5 * 0.01**2 / 0.5
    assert np.max(np.abs(e[ok] - A[ok])) < 5 * sigma + bias
