"""Write docs/cli.md from the command line's own argument parser.

    python scripts/docs_cli.py            # rewrite docs/cli.md
    python scripts/docs_cli.py --check    # exit 1 if docs/cli.md is out of date
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _docgen import generated_doc_main

from tetherdyn.cli import build_parser

DOC = Path(__file__).resolve().parents[1] / "docs" / "cli.md"
WIDTH = "100"

INTRO = """\
# Command line

`tetherdyn COMMAND [options]`. Every command reads SI inputs (units in the option names
or their help), prints one line and exits with status 2 on bad input (never a
traceback), and shows a progress bar on stderr for long runs. Scenario files are
described in [scenarios.md](scenarios.md).

This page is generated from the parser by `scripts/docs_cli.py` (`make docs`); do not
edit it by hand.
"""


def render() -> str:
    """The Markdown text of docs/cli.md."""
    saved = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH  # argparse wraps help at the terminal width
    try:
        parser = build_parser()
        parser.prog = "tetherdyn"
        out = [INTRO, "```text", parser.format_help().rstrip(), "```", ""]
        subs = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
        for action in subs:
            helps = {c.dest: c.help for c in action._choices_actions}
            for name in sorted(action.choices):
                sp = action.choices[name]
                out += [f"## `tetherdyn {name}`", ""]
                if helps.get(name):
                    out += [helps[name][0].upper() + helps[name][1:] + ".", ""]
                out += ["```text", sp.format_help().rstrip(), "```", ""]
    finally:  # leave the caller's environment (e.g. the test process) as it was
        if saved is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = saved
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    return generated_doc_main(render, DOC, "docs_cli.py", __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    sys.exit(main())
