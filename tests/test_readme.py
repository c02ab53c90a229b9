"""The Python examples of the README and of the hand-written docs pages run as shown.

Every ```python block of README.md, docs/guide.md, docs/models.md and docs/statics.md is
executed in a fresh folder (after the scenario file these pages define, the first
```toml block, is written there as ``ascent.toml``); where the block is followed by a
```text block that is not a shell transcript, what the block prints must equal it line by
line. Numbers are compared as printed (the examples print rounded values), so a change in
the numerics that moves a printed digit fails here.

The ```text blocks were copied from runs of the program: this is a regression pin of the
documented output, keeping the pages true to the program; it does not verify the numbers
(their independent references are in the numerical tests).
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
PAGES = [README, ROOT / "docs" / "guide.md", ROOT / "docs" / "models.md",
         ROOT / "docs" / "statics.md"]
_BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def _blocks(page: Path) -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in _BLOCK.finditer(page.read_text())]


def _examples(page: Path) -> list[tuple[int, str, str | None]]:
    blocks = _blocks(page)
    out = []
    for i, (lang, code) in enumerate(blocks):
        if lang != "python":
            continue
        expected = None
        if i + 1 < len(blocks) and blocks[i + 1][0] == "text":
            text = blocks[i + 1][1]
            if not text.startswith("$"):
                expected = text
        out.append((i, code, expected))
    return out


def _scenario_file() -> str:
    return next(code for page in PAGES for lang, code in _blocks(page) if lang == "toml")


EXAMPLES = [(page, i, code, expected) for page in PAGES
            for i, code, expected in _examples(page)]


def test_the_readme_has_an_example_with_output():
    readme = [e for p, *_, e in EXAMPLES if p == README]
    assert readme and all(e is not None for e in readme)


def test_the_pages_have_examples_with_output():
    assert len(EXAMPLES) >= 4
    assert sum(e is not None for *_, e in EXAMPLES) >= 3


@pytest.mark.parametrize(("page", "index", "code", "expected"), EXAMPLES,
                         ids=[f"{p.name}-block{i}" for p, i, _, _ in EXAMPLES])
def test_example_runs_as_shown(page, index, code, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ascent.toml").write_text(_scenario_file())
    buf = io.StringIO()
    where = f"{page.relative_to(ROOT)} block {index}"
    with contextlib.redirect_stdout(buf):
        exec(compile(code, where, "exec"), {"__name__": "__readme__"})
    if expected is not None:
        assert buf.getvalue().strip().splitlines() == expected.strip().splitlines(), where
