"""The shell transcripts of the README and of the hand-written docs pages are real.

Every fenced block of README.md and docs/*.md (the generated cli.md, scenarios.md,
gallery.md and validation.md excepted) whose first line starts with ``$ tetherdyn`` is a
transcript: each ``$ tetherdyn ...`` line is run, through ``tetherdyn.cli.main`` in this
process, in one temporary folder per block (holding the guide's ``ascent.toml`` and
``typo.toml``, the same file with the key ``rate_m_s`` misspelt ``rate_ms``), and what
it prints (stdout and stderr, in the order printed) is compared with the lines under it
up to the next ``$`` line. A ``$ python`` line starts an interactive session: each
``>>>`` line is run as the interpreter runs it (an expression's value is printed with
``repr``) and compared with the lines under it in the same way.

Every line is compared. What may differ, and nothing else:

* a line ``...`` stands for any number of lines (lines the page leaves out);
* ``.../`` at the start of a path stands for the folder the package is installed in;
* numbers are compared to the precision the page prints them with: the printed value
  must be within half a unit of the page's last digit (6758 m matches 6758.3 m, not
  6761 m; a count such as ``1320 accepted`` must be equal);
* wall times are not compared: the number in ``in N s``, ``wall time: N s``, a line
  ``(N s)``, ``N s on the cluster (N cases/s``, ``N s in all`` and the time column of
  ``reproduce``; nor the port of the local Dask scheduler's address, nor a date and time
  ``YYYY-MM-DDThh:mm:ssZ``.

Progress bars are drawn only on a terminal, so none is printed here; every file is
written below the temporary folder, and the pages show paths relative to it. The exit
status must be 2 when the transcript shows a ``tetherdyn: error:`` line and 0 otherwise,
and every file named on a ``wrote`` line of the output must exist, not empty, in the
folder the command ran in. A transcript too slow for the suite is shown on its page as a
faster variant of the command (``tetherdyn demo --model linear``), never skipped here.

The transcripts were copied from runs of the program, so this is a regression pin of the
documented output: it keeps the pages true to the program, it does not verify the
numbers (their independent references are in the numerical tests).
"""

from __future__ import annotations

import contextlib
import io
import re
import shlex
import sys
from pathlib import Path

import pytest

from tetherdyn.cli import main

ROOT = Path(__file__).resolve().parents[1]
GENERATED = {"cli.md", "scenarios.md", "gallery.md", "validation.md"}
PAGES = [ROOT / "README.md"] + sorted(p for p in (ROOT / "docs").glob("*.md")
                                      if p.name not in GENERATED)
_FENCE = re.compile(r"^```[\w-]*\n(.*?)^```", re.S | re.M)
_NUMBER = r"-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?"
_NUMBER_RE = re.compile(rf"(?<![A-Za-z_\d]){_NUMBER}")
_ELLIPSIS_PATH = re.compile(r"(?<!\S)\.\.\./")
# Wall times, the scheduler's port and dates: replaced by '#' on both sides.
_WALL = [re.compile(p) for p in (
    rf"(?<=\bin ){_NUMBER}(?= s\b)",
    rf"(?<=wall time:)\s+{_NUMBER}(?= s\b)",
    rf"{_NUMBER}(?= s on the cluster \()",
    rf"(?<= \(){_NUMBER}(?= cases/s)",
    rf"{_NUMBER}(?= s in all)",
    rf"(?<=\bok)\s+{_NUMBER}(?= s  )",
    r"(?<=tcp://127\.0\.0\.1:)\d+",
    r"\d{4}-\d\d-\d\dT\d\d:\d\d:\d\dZ",
)]
_WROTE = re.compile(r"^wrote (.+)$")


def _mask(line: str) -> str:
    line = line.rstrip()
    stripped = line.lstrip()
    if re.fullmatch(rf"\({_NUMBER} s\)", stripped):
        return line[: len(line) - len(stripped)] + "(# s)"
    for pattern in _WALL:
        line = pattern.sub("#", line)
    return line


def _tolerance(text: str) -> float:
    """Half a unit of the last digit of the number ``text`` (as printed)."""
    mantissa, _, exponent = text.lower().partition("e")
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return 0.5 * 10.0 ** (int(exponent or 0) - decimals) * (1 + 1e-9)


def line_matches(got: str, want: str) -> bool:
    """Whether the printed line ``got`` is the page's line ``want`` (rules above)."""
    got, want = _mask(got), _mask(want)
    pattern, numbers, pos = [], [], 0
    for m in _NUMBER_RE.finditer(want):
        pattern.append(_text_pattern(want[pos:m.start()]))
        pattern.append(f"({_NUMBER})")
        numbers.append(m.group())
        pos = m.end()
    pattern.append(_text_pattern(want[pos:]))
    found = re.fullmatch("".join(pattern), got)
    if not found:
        return False
    return all(abs(float(g) - float(w)) <= _tolerance(w)
               for g, w in zip(found.groups(), numbers, strict=True))


def _text_pattern(text: str) -> str:
    return r"\S*/".join(re.escape(part) for part in _ELLIPSIS_PATH.split(text))


def lines_match(got: list[str], want: list[str]) -> bool:
    """Whether ``got`` is ``want`` line by line, a ``...`` line standing for any lines."""
    @_memo
    def match(i: int, j: int) -> bool:
        if j == len(want):
            return i == len(got)
        if want[j].strip() == "...":
            return any(match(k, j + 1) for k in range(i, len(got) + 1))
        return i < len(got) and line_matches(got[i], want[j]) and match(i + 1, j + 1)
    return match(0, 0)


def _memo(func):
    cache: dict = {}

    def wrapped(*args):
        if args not in cache:
            cache[args] = func(*args)
        return cache[args]
    return wrapped


def _transcripts() -> list[tuple[str, int, str]]:
    out = []
    for page in PAGES:
        text = page.read_text()
        for m in _FENCE.finditer(text):
            if m.group(1).startswith("$ tetherdyn "):
                line = text.count("\n", 0, m.start()) + 2
                out.append((str(page.relative_to(ROOT)), line, m.group(1)))
    return out


TRANSCRIPTS = _transcripts()


def _steps(block: str) -> list[tuple[str, str, list[str]]]:
    """The block as (kind, input, expected lines): kind "shell" for a ``$`` line,
    "python" for a ``>>>`` line (after ``$ python``)."""
    steps: list[tuple[str, str, list[str]]] = []
    for line in block.rstrip("\n").splitlines():
        if line.startswith("$ python"):
            steps.append(("start-python", "", []))
        elif line.startswith("$ "):
            steps.append(("shell", line[2:], []))
        elif line.startswith(">>> "):
            steps.append(("python", line[4:], []))
        else:
            steps[-1][2].append(line)
    return steps


def _write_inputs(folder: Path) -> None:
    guide = (ROOT / "docs" / "guide.md").read_text()
    scenario = re.search(r"^```toml\n(.*?)^```", guide, re.S | re.M).group(1)
    (folder / "ascent.toml").write_text(scenario)
    assert "rate_m_s = " in scenario
    (folder / "typo.toml").write_text(scenario.replace("rate_m_s = ", "rate_ms = "))


# A command that opens two blocks (case study II, on dynamics.md and statics.md) runs
# once: both start in the same fresh folder. command -> (status, lines, folder)
_FIRST_RUNS: dict[str, tuple[int, list[str], Path]] = {}


def _run_command(command: str, folder: Path, first: bool) -> tuple[int, list[str], Path]:
    if first and command in _FIRST_RUNS:
        return _FIRST_RUNS[command]
    argv = shlex.split(command, comments=True)
    assert argv[0] == "tetherdyn", command
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        status = main(argv[1:])
    run = (status, buf.getvalue().splitlines(), folder)
    if first:
        _FIRST_RUNS[command] = run
    return run


def _run_python(source: str, namespace: dict) -> list[str]:
    buf = io.StringIO()
    hook = sys.displayhook

    def display(value):
        if value is not None:
            print(repr(value))
    sys.displayhook = display
    try:
        with contextlib.redirect_stdout(buf):
            exec(compile(source, "<doc session>", "single"), namespace)
    finally:
        sys.displayhook = hook
    return buf.getvalue().splitlines()


def _report(where: str, got: list[str], want: list[str]) -> str:
    return (f"{where}: the output differs from the page\n--- page\n" + "\n".join(want)
            + "\n--- printed\n" + "\n".join(got))


def test_the_pages_have_transcripts():
    pages = {page for page, _, _ in TRANSCRIPTS}
    assert {"README.md", "docs/guide.md", "docs/dynamics.md", "docs/statics.md",
            "docs/ensemble.md"} <= pages
    commands = [s for _, _, b in TRANSCRIPTS for s in _steps(b) if s[0] == "shell"]
    assert len(commands) >= 13


@pytest.mark.parametrize(("page", "line", "block"), TRANSCRIPTS,
                         ids=[f"{p}:{n}" for p, n, _ in TRANSCRIPTS])
def test_transcript_is_real(page, line, block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MPLBACKEND", "Agg")
    _write_inputs(tmp_path)
    namespace: dict = {"__name__": "__console__"}
    for index, (kind, source, want) in enumerate(_steps(block)):
        where = f"{page}:{line}: {'$' if kind == 'shell' else '>>>'} {source}"
        if kind == "start-python":
            import matplotlib  # noqa: PLC0415 - heavy, loaded when used

            matplotlib.use("Agg", force=True)
            continue
        if kind == "python":
            got = _run_python(source, namespace)
            assert lines_match(got, want), _report(where, got, want)
            continue
        status, got, folder = _run_command(source, tmp_path, index == 0)
        assert lines_match(got, want), _report(where, got, want)
        shows_error = any(w.startswith("tetherdyn: error:") for w in want)
        assert status == (2 if shows_error else 0), f"{where}: exit status {status}"
        for text in got:
            if m := _WROTE.match(text):
                for name in m.group(1).split(", "):
                    path = folder / name
                    assert path.is_file() and path.stat().st_size > 0, f"{where}: {name}"


@pytest.mark.parametrize(("got", "want", "same"), [
    ("altitude 6758.3 m", "altitude 6758 m", True),
    ("altitude 6757.6 m", "altitude 6758 m", True),
    ("altitude 6761 m", "altitude 6758 m", False),
    ("altitude 6758 m", "altitude 6758.3 m", False),
    ("1321 accepted", "1320 accepted", False),
    ("offset 1.67e+03 m", "offset 1.67e+03 m", True),
    ("offset 1.68e+03 m", "offset 1.67e+03 m", False),
    ("blow-by 5078 m", "blow-by 5078 km", False),
    ("fig8a.png", "fig9a.png", False),
    ("computed in 5.47 s", "computed in 20.8 s", True),
    ("wall time:           1.01 s", "wall time:           0.833 s", True),
    ("  (28.76 s)", "  (11.2 s)", True),
    ("reached after 5727 s", "reached after 5730 s", False),
    ("history: 2026-12-15T12:01:31Z: created", "history: 2026-01-02T03:04:05Z: created", True),
    ("scheduler tcp://127.0.0.1:35629", "scheduler tcp://127.0.0.1:39107", True),
    ("table /usr/lib/python3/site-packages/tetherdyn/data/w.csv: 81 rows",
     "table .../tetherdyn/data/w.csv: 81 rows", True),
    ("table /usr/lib/tetherdyn/data/w.csv: 81 rows", "table .../tetherdyn/data/x.csv: 81 rows",
     False),
])
def test_line_rule(got, want, same):
    """The comparison rule of this module's docstring, on lines that must (not) match."""
    assert line_matches(got, want) is same


def test_elided_lines():
    assert lines_match(["a", "b", "c"], ["a", "...", "c"])
    assert lines_match(["a", "c"], ["a", "...", "c"])
    assert not lines_match(["a", "b", "c"], ["a", "c"])
    assert not lines_match(["a", "b"], ["a", "...", "c"])


def test_session_prints_what_the_interpreter_prints():
    namespace: dict = {}
    assert _run_python("x = 21", namespace) == []
    assert _run_python("x * 2", namespace) == ["42"]
    assert _run_python("'a', None", namespace) == ["('a', None)"]
    assert _run_python("None", namespace) == []
