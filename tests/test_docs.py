"""The generated documentation is up to date with the code that generates it.

docs/scenarios.md comes from the scenario schema, docs/cli.md from the argument parser,
docs/validation.md from the validation script (which calls the library). Each is
regenerated here and compared with the committed file: a schema key, a command-line
option or a validation number that changed without ``make docs`` fails the suite.
"""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

from tetherdyn.cli import COMMANDS
from tetherdyn.reproduce import FIGURES
from tetherdyn.scenario import sections

ROOT = Path(__file__).resolve().parents[1]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(f"_docs_{name}", ROOT / "scripts" / f"{name}.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("script, doc", [("docs_scenarios", "scenarios.md"),
                                         ("docs_cli", "cli.md"),
                                         ("validation", "validation.md")])
def test_generated_doc_is_up_to_date(script, doc, tmp_path):
    mod = _script(script)
    out = tmp_path / doc
    assert mod.main(["--out", str(out)]) == 0
    committed = (ROOT / "docs" / doc).read_text()
    assert out.read_text() == committed, (
        f"docs/{doc} is out of date: run `make docs` (python scripts/{script}.py)")


def test_scenario_reference_lists_every_key_with_unit_and_default():
    text = (ROOT / "docs" / "scenarios.md").read_text()
    for sec in sections():
        assert f"## [{sec.name}]" in text
        for f in sec.fields:
            row = re.search(rf"^\| `{re.escape(f.name)}` \|([^\n]*)$", text, re.M)
            assert row, f"{sec.name}.{f.name} missing from docs/scenarios.md"
            if f.unit not in ("", "1"):
                assert f.unit in row.group(1)


def test_cli_reference_covers_every_command():
    text = (ROOT / "docs" / "cli.md").read_text()
    for name in COMMANDS:
        command = name.replace("_", "-")  # module case_study registers `case-study`
        assert re.search(rf"^## `tetherdyn {re.escape(command)}`", text, re.M), name


def test_validation_orders_match_theory():
    """The observed orders printed on the validation page are the theoretical ones."""
    text = (ROOT / "docs" / "validation.md").read_text()
    sec = {m.group(1): m.group(2) for m in re.finditer(r"^## (\d)\. [^\n]*\n(.*?)(?=^## |\Z)",
                                                        text, re.S | re.M)}

    def orders(block):
        """Every number in every column headed "order" of the tables in ``block``."""
        out = []
        for table in re.findall(r"((?:^\|[^\n]*\n)+)", block, re.M):
            rows = [[c.strip() for c in r.split("|")[1:-1]] for r in table.splitlines()]
            cols = [j for j, h in enumerate(rows[0]) if h == "order"]
            out += [float(r[j]) for r in rows[2:] for j in cols if r[j] != "—"]
        return out

    fe = orders(sec["1"])
    assert len(fe) == 24 and all(abs(p - 2.0) < 0.05 for p in fe)     # linear elements: h^2
    crit = orders(sec["3"])
    assert len(crit) == 11 and all(abs(p - 1.0) < 0.1 for p in crit)  # first element: h^1
    rows = re.findall(r"^\| (gauss4|newmark|central) \|[^\n]*\| ([0-9.]+) \|$", sec["2"], re.M)
    expect = {"gauss4": 4.0, "newmark": 2.0, "central": 2.0}
    fine = {m: float(p) for m, p in rows}                           # finest step of each
    assert fine and all(abs(fine[m] - expect[m]) < 0.1 for m in expect)


def test_gallery_shows_every_figure_of_the_paper_from_the_committed_images():
    """docs/gallery.md has a section per paper figure (2-17) whose images exist in
    docs/figures/ and are named for the figure (copied from `tetherdyn reproduce`)."""
    text = (ROOT / "docs" / "gallery.md").read_text()
    for n in FIGURES:
        m = re.search(rf"^## Fig\. {n}: (.*?)(?=^## |\Z)", text, re.S | re.M)
        assert m, f"no gallery section for Fig. {n}"
        imgs = re.findall(r"!\[[^\]]*\]\(figures/([^)]+)\)", m.group(1))
        assert imgs, f"Fig. {n} has no image in the gallery"
        for name in imgs:
            assert re.fullmatch(rf"fig{n}[a-z]?\.png", name), name
            assert (ROOT / "docs" / "figures" / name).stat().st_size > 1000
        assert "**Paper.**" in m.group(1) and "**Differences and reasons.**" in m.group(1)
    assert re.search(r"took \d+ s", text)            # the measured wall time is stated
