"""The MoorDyn peer benchmark's own pieces: frequency measurement, MoorDyn model set-up.

References are closed forms (sinusoids, a linear chirp, the lumped string's statics) and,
where MoorDyn is installed, tetherdyn's lumped-mass elements (the same discrete string).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "benchmarks"))

import peer_moordyn as bench

from tetherdyn import exact
from tetherdyn.system import table1


def _hermite_bound(omega: float, h: float) -> float:
    """Relative frequency error bound of crossings from cubic Hermite interpolation.

    The interpolation error of a unit sinusoid is at most ``(omega h)^4 / 384``; divided
    by the slope ``omega`` it shifts a crossing by that over ``omega`` seconds, i.e. a
    phase error of ``(omega h)^4 / 384`` against a half period of ``pi``.
    """
    return (omega * h) ** 4 / 384.0 / math.pi


@pytest.mark.parametrize("samples_per_period", [20, 40])
def test_fitted_frequency_of_a_sinusoid(samples_per_period):
    omega, phase = 0.37, 0.4
    h = 2 * math.pi / omega / samples_per_period
    t = np.arange(0.0, 9 * 2 * math.pi / omega, h)
    x = 0.2 * np.cos(omega * t + phase)
    v = -0.2 * omega * np.sin(omega * t + phase)
    w = bench.fitted_frequency(bench.zero_crossings(t, x, v))
    assert abs(w / omega - 1.0) <= _hermite_bound(omega, h)


def test_crossings_are_located_to_the_interpolation_error():
    omega = 1.3
    h = 2 * math.pi / omega / 40
    t = np.arange(0.0, 20.0, h)
    c = bench.zero_crossings(t, np.sin(omega * t), omega * np.cos(omega * t))
    exact_c = np.arange(1, c.size + 1) * math.pi / omega
    # first sample is exactly zero: no sign change there, crossings start at pi/omega
    assert np.max(np.abs(c - exact_c)) <= (omega * h) ** 4 / 384.0 / omega


def test_period_frequencies_of_a_linear_chirp():
    # theta = w0 t + a t^2 / 2: a full period's 2 pi / duration is the mean of
    # omega = w0 + a t over it, which for linear omega is omega at the mid-time.
    w0, a = 0.5, 2e-4
    h = 0.05
    t = np.arange(0.0, 600.0, h)
    theta = w0 * t + 0.5 * a * t**2
    x, v = np.sin(theta), (w0 + a * t) * np.cos(theta)
    t0, t1, w = bench.period_frequencies(bench.zero_crossings(t, x, v))
    w_mid = w0 + a * 0.5 * (t0 + t1)
    assert np.max(np.abs(w / w_mid - 1.0)) < 1e-6


def test_too_short_a_record_is_refused():
    t = np.linspace(0.0, 1.0, 50)
    with pytest.raises(RuntimeError, match="two periods"):
        bench.fitted_frequency(bench.zero_crossings(t, np.sin(3 * t), 3 * np.cos(3 * t)))


def test_lumped_static_matches_length_mass_and_node_balance():
    s = table1()
    L, n, strain = 1000.0, 8, 1e-4
    st = bench._lumped_static(s, L, n, strain)
    assert st.z[-1] == pytest.approx(L, rel=1e-12)
    assert st.mass_per_length * st.unstretched == pytest.approx(
        s.tether_mass_per_length * L, rel=1e-12)
    # segment tensions from the stretches grow upwards by each internal node's weight
    tension = st.ea * (st.seg_stretch - 1.0)
    area = math.pi / 4 * bench.LINE_DIAMETER**2
    w_node = s.gravity * (st.mass_per_length - s.air_density * area) * st.unstretched / n
    np.testing.assert_allclose(tension[1:] - tension[:-1], w_node, rtol=1e-9)
    assert tension[-1] == pytest.approx(s.net_lift - 0.5 * w_node, rel=1e-12)
    assert st.ea == pytest.approx(s.net_lift / strain, rel=1e-15)   # strain F / EA at the top


def test_state_file_round_trip(tmp_path):
    blocks = [np.zeros((1, 6)), np.arange(6.0).reshape(1, 6), np.arange(18.0).reshape(3, 6)]
    bench._write_state(tmp_path / "s.bin", blocks, b"\x02\x07")
    version, back = bench._read_state(tmp_path / "s.bin")
    assert version == b"\x02\x07"
    for a, b in zip(blocks, back, strict=True):
        np.testing.assert_array_equal(a, b)


def test_input_numbers_are_plain_text():
    assert bench._num(np.float64(-300.0)) == "-300"
    assert float(bench._num(1 / 3)) == 1 / 3


def test_benchmark_skips_without_moordyn(monkeypatch, capsys):
    monkeypatch.setitem(sys.modules, "moordyn", None)   # makes `import moordyn` fail
    bench.main()
    out = capsys.readouterr().out
    assert out.startswith("skipped: MoorDyn is not installed")
    assert "pip install -e '.[peers]'" in out


def test_moordyn_string_matches_tetherdyn_lumped_elements():
    """Same lumped-mass string in both codes: frequencies agree to the stretch + time error.

    MoorDyn's stretch at strain 1e-4 moves the frequency by a few 1e-6; tetherdyn's time
    error at 40 steps per period is (2 pi / 40)^4 / 720 = 8.5e-7. The lumped-mass error
    itself (about 7e-4 at N = 5, the same in both) cancels.
    """
    pytest.importorskip("moordyn")
    s = table1()
    L, n = 1000.0, 5
    duration = 3 * 2 * math.pi / exact.natural_frequencies(s, L, 1)[0]
    md = bench.evaluate_fixed(bench.run_moordyn(s, "t", L, n, duration), s, L)
    td = bench.evaluate_fixed(bench.run_tetherdyn(s, "t", L, n, 40, duration, repeats=1), s, L)
    assert md.error < -1e-4                     # the lumped string's error is visible...
    assert abs(md.measured / td.measured - 1.0) < 1e-5   # ...and the same in both codes
