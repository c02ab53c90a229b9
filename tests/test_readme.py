"""The README's Python examples run as shown.

Every ```python block of README.md is executed in a fresh folder (after the scenario file
the README defines is written there); where the block is followed by a ```text block that
is not a shell transcript, what the block prints must equal it line by line. Numbers are
compared as printed (the examples print rounded values), so a change in the numerics that
moves a printed digit fails here.
"""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"
_BLOCK = re.compile(r"```(\w+)\n(.*?)```", re.S)


def _blocks() -> list[tuple[str, str]]:
    return [(m.group(1), m.group(2)) for m in _BLOCK.finditer(README.read_text())]


def _examples() -> list[tuple[int, str, str | None]]:
    blocks = _blocks()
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
    return next(code for lang, code in _blocks() if lang == "toml")


EXAMPLES = _examples()


def test_the_readme_has_examples_with_output():
    assert len(EXAMPLES) >= 4
    assert sum(e is not None for _, _, e in EXAMPLES) >= 2


@pytest.mark.parametrize(("index", "code", "expected"), EXAMPLES,
                         ids=[f"block{i}" for i, _, _ in EXAMPLES])
def test_readme_example_runs_as_shown(index, code, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "ascent.toml").write_text(_scenario_file())
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        exec(compile(code, f"README.md block {index}", "exec"), {"__name__": "__readme__"})
    if expected is not None:
        assert buf.getvalue().strip().splitlines() == expected.strip().splitlines()
