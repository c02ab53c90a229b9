"""The examples run, and print what their own comments say.

Each script in ``examples/`` and each code cell of ``examples/tour.ipynb`` ends with a
comment block ``# Expected output ...:`` holding the lines it prints. The scripts run
with ``python`` and the notebook with ``nbclient``, in a temporary folder; their printed
lines must match the expected ones: the same words, and every number equal to the
expected one within half a unit of its last printed digit plus 0.1 % (so that a change
of platform or library in the last digits does not fail, while a changed result does).
"""

from __future__ import annotations

import json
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
    where P(0) - rhoA v^2 = F - rhoA g L - rhoA v^2 vanishes, reached at (L - 1 m) / v.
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
