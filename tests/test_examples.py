"""The examples run, and print what their own comments say.

Each script in ``examples/`` and each code cell of ``examples/tour.ipynb`` ends with a
comment block ``# Expected output ...:`` holding the lines it prints. The scripts run
with ``python`` and the notebook with ``nbclient``, in a temporary folder; their printed
lines must match the expected ones: the same words, and every number equal to the
expected one within half a unit of its last printed digit plus 0.1 % (so that a change
of platform or library in the last digits does not fail, while a changed result does).

The expected blocks were copied from a run. The numbers with an independent reference
are checked against it by test_closed_form_numbers_of_the_expected_blocks (net lift,
calm equilibrium, the windy aerostat-end tension, the FE and continuum critical lengths
and times, the deployment chart, the deployment's length at a given time). The windy
altitude, blow-by, winch angle and winch tension have no closed form;
test_windy_equilibrium_numbers_are_mesh_converged recomputes them on a finer mesh. The
rest - eigenvalues, the adaptive integrator's step count, tip deflections, the count of
stable instants - only pin the program's output (regression pins), so that a change in
the numerics shows here.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
SCRIPTS = sorted(EXAMPLES.glob("*.py"))
NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")
RTOL = 1e-3


def expected_lines(source: str) -> list[str]:
    """The comment lines after the heading ``# Expected output ...:`` (which may go on
    over several comment lines, up to the one ending with a colon), up to the first
    line that is not a comment."""
    out: list[str] = []
    lines = source.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("# Expected output"):
            j = i
            while not lines[j].rstrip().endswith(":"):
                j += 1
            for text in lines[j + 1:]:
                if not text.startswith("#"):
                    break
                out.append(text[2:] if text.startswith("# ") else text[1:])
    return out


def _tolerance(text: str) -> float:
    """Half a unit of the last printed digit of ``text``."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals)


def assert_matches(printed: list[str], expected: list[str], where: str) -> None:
    assert expected, f"{where}: no '# Expected output' block"
    assert len(printed) == len(expected), (
        f"{where}: printed {len(printed)} lines, expected {len(expected)}:\n"
        + "\n".join(printed))
    for got, want in zip(printed, expected, strict=True):
        assert NUMBER.sub("#", got).split() == NUMBER.sub("#", want).split(), \
            f"{where}: words differ:\n  got  {got}\n  want {want}"
        for g, w in zip(NUMBER.findall(got), NUMBER.findall(want), strict=True):
            ok = abs(float(g) - float(w)) <= _tolerance(w) + RTOL * abs(float(w))
            assert ok, f"{where}: {g} != {w} (+- last digit + 0.1 %):\n  got  {got}"


def test_the_parser_reads_the_heading_and_the_tolerance():
    src = "x = 1\n# Expected output (checked\n# to 0.1 %):\n# a 1.50 m\n# b 2e-03\nprint()\n"
    assert expected_lines(src) == ["a 1.50 m", "b 2e-03"]
    assert _tolerance("1.50") == pytest.approx(0.005)
    assert _tolerance("2e-03") == pytest.approx(5e-4)
    assert_matches(["a 1.5004 m"], ["a 1.50 m"], "t")
    with pytest.raises(AssertionError):
        assert_matches(["a 1.52 m"], ["a 1.50 m"], "t")


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: p.name)
def test_script(script, tmp_path):
    run = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    assert_matches(run.stdout.splitlines(), expected_lines(script.read_text()), script.name)


def test_notebook(tmp_path):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    nb = nbformat.read(EXAMPLES / "tour.ipynb", as_version=4)
    nbclient.NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(tmp_path)}}).execute()
    for k, cell in enumerate(nb.cells):
        if cell.cell_type != "code":
            continue
        errors = [o for o in cell.outputs if o.output_type == "error"]
        assert not errors, f"cell {k}: {errors[0].ename}: {errors[0].evalue}"
        printed = "".join(o.text for o in cell.outputs
                          if o.output_type == "stream" and o.name == "stdout").splitlines()
        assert_matches(printed, expected_lines(cell.source), f"tour.ipynb cell {k}")
    figures = sum(1 for c in nb.cells if c.cell_type == "code" for o in c.outputs
                  if o.output_type == "display_data" and "image/png" in o.get("data", {}))
    assert figures >= 4


def _numbers(line: str) -> list[float]:
    return [float(x) for x in NUMBER.findall(line)]


def test_closed_form_numbers_of_the_expected_blocks():
    """The expected numbers that have a closed form, from Table 1's stated values
    (rhoA 3.75 kg/m, m 15 t, F_b 500 kN, g 9.81 m/s^2), not from a run: the net lift
    F_b - m g; the calm winch tension of 2 km of tether, F - rhoA g L, and its elastic
    altitude L + (V_b L + rhoA g L^2 / 2) / EA; the continuum critical length at 1.2 m/s,
    where P(0) - rhoA v^2 = F - rhoA g L - rhoA v^2 vanishes, reached at (L - 1 m) / v;
    the FE divergence length of linear elements and the deployment chart built on it;
    the windy aerostat-end tension sqrt(F^2 + D^2); the deployment's length at a time.
    The other numbers are the program's own (regression) values."""
    rhoa, m, fb, g = 3.75, 15000.0, 500e3, 9.81
    F, w = fb - m * g, rhoa * g
    ok = lambda got, want, text: abs(got - want) <= _tolerance(text)  # noqa: E731

    cells = json.loads((EXAMPLES / "tour.ipynb").read_text())["cells"]
    tour = [line for c in cells if c["cell_type"] == "code"
            for line in expected_lines("".join(c["source"]))]
    net = next(line for line in tour if line.startswith("net lift"))
    assert ok(_numbers(net)[0], F, NUMBER.findall(net)[0]), net

    static = expected_lines((EXAMPLES / "static_equilibrium.py").read_text())
    calm = next(line for line in static if line.startswith("calm:"))
    L, ea = 2000.0, 5e7
    vb = F - w * L
    texts = NUMBER.findall(calm)
    alt, blow, angle, tension = (float(x) for x in texts)
    assert ok(alt, L + (vb * L + w * L**2 / 2) / ea, texts[0]), calm
    assert blow == 0.0 and angle == 0.0
    assert ok(tension, vb / 1e3, texts[3]), calm

    v, L0 = 1.2, 1.0
    Lc = (F - rhoa * v * v) / w
    tc = (Lc - L0) / v
    for source, prefix in ((expected_lines((EXAMPLES / "ascent_stability.py").read_text()),
                            "continuum"), (tour, "t* =")):
        line = next(x for x in source if x.startswith(prefix))
        texts = NUMBER.findall(line.split("continuum")[-1])
        assert ok(float(texts[0]), tc, texts[0]), line
        assert ok(float(texts[1]), Lc, texts[1]), line

    # the windy state (10 m/s): the top element's tension is the largest, and balances
    # the aerostat's net lift and drag 1/2 rho C_D pi r^2 U^2 (rho 1.205 kg/m^3, C_D 0.2,
    # r 30 m): sqrt(F^2 + D^2), whatever the tether's shape
    drag = 0.5 * 1.205 * 0.2 * math.pi * 30.0**2 * 10.0**2
    top = next(line for line in static if line.startswith("largest tension"))
    texts = NUMBER.findall(top)
    assert ok(float(texts[0]), math.hypot(F, drag) / 1e3, texts[0]), top

    # the FE divergence of linear elements at constant rate (exact.fe_divergence_length
    # in SI): the first element's mean effective tension
    # F - rhoA g L (1 - h/2) - rhoA v^2 (1 - h + h^2/3) vanishes, h = 1 / elements
    def fe_length(fb, rate, elements):
        h = 1.0 / elements
        return ((fb - m * g - rhoa * rate**2 * (1 - h + h * h / 3))
                / (w * (1 - h / 2)))

    ascent = expected_lines((EXAMPLES / "ascent_stability.py").read_text())
    Lfe = fe_length(fb, v, 50)
    for line in (next(x for x in ascent if x.startswith("critical time")),
                 next(x for x in tour if x.startswith("t* =")).split("continuum")[0]):
        texts = NUMBER.findall(line)
        assert ok(float(texts[0]), (Lfe - L0) / v, texts[0]), line
        assert ok(float(texts[1]), Lfe, texts[1]), line
        assert texts[2] == "50"
    line = next(x for x in tour if x.endswith("m/s, 500 kN"))
    texts = NUMBER.findall(line)
    assert texts[1:] == ["1", "500"] and ok(float(texts[0]), fe_length(fb, 1.0, 50),
                                            texts[0]), line
    for line in (x for x in ascent if x.startswith("F_b =")):
        texts = NUMBER.findall(line)
        buoyancy = float(texts[0]) * 1e3
        for rate, z in zip(texts[1::2], texts[2::2], strict=True):
            assert ok(float(z), fe_length(buoyancy, float(rate), 50), z), line

    # the deployment run: 1 m, a 60 s ramp to 1.2 m/s (36 m), then 1.2 m/s, to 2000 m
    run = expected_lines((EXAMPLES / "deployment_run.py").read_text())
    final = next(x for x in run if x.startswith("status"))
    assert float(NUMBER.findall(final)[-1]) == 2000.0, final
    at = next(x for x in run if x.startswith("at t ="))
    texts = NUMBER.findall(at)
    t = float(texts[0])
    assert ok(float(texts[1]), 1.0 + 0.5 * 1.2 * 60.0 + 1.2 * (t - 60.0), texts[1]), at


def test_windy_equilibrium_numbers_are_mesh_converged():
    """The windy state of static_equilibrium.py (40 elements) has no closed form; a
    second computation on four times the elements (the error falls at second order, by
    16) gives the same printed numbers within half a unit of their last digit, so they
    are the converged values of the stated physics, not of the mesh."""
    from tetherdyn import table1  # noqa: PLC0415
    from tetherdyn.statics import StaticsProblem, solve_equilibrium  # noqa: PLC0415
    from tetherdyn.tethermodel import HorizontalWind  # noqa: PLC0415

    static = expected_lines((EXAMPLES / "static_equilibrium.py").read_text())
    line = next(x for x in static if x.startswith("10 m/s:"))
    texts = NUMBER.findall(line.split(":", 1)[1])
    problem = StaticsProblem.from_system(table1(), axial_stiffness_n=5e7, diameter_m=0.03)
    e = solve_equilibrium(problem.with_wind(HorizontalWind.uniform(10.0)), 2000.0,
                          mesh=160)
    fine = (e.altitude_m, e.blow_by_m, e.winch_angle_deg, e.winch_tension_n / 1e3)
    for got, text in zip(fine, texts, strict=True):
        assert abs(got - float(text)) <= _tolerance(text), (line, fine)
