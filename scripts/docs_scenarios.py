"""Write docs/scenarios.md from the scenario schema (``tetherdyn.scenario.schema_markdown``).

    python scripts/docs_scenarios.py            # rewrite docs/scenarios.md
    python scripts/docs_scenarios.py --check    # exit 1 if docs/scenarios.md is out of date
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenarios.md"

FOOTER = """
## Examples

Every figure of the paper has its scenario file(s) in `src/tetherdyn/scenarios/`
(`figNN_*.toml`); `tetherdyn reproduce` runs them (see [gallery.md](gallery.md)).

*This page is generated from the schema by `scripts/docs_scenarios.py` (`make docs`);
do not edit it by hand.*
"""


def render() -> str:
    """The Markdown text of docs/scenarios.md."""
    from tetherdyn.scenario import schema_markdown

    return schema_markdown().rstrip() + "\n" + FOOTER


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true", help="compare instead of writing")
    ap.add_argument("--out", type=Path, default=DOC)
    args = ap.parse_args(argv)
    text = render()
    if args.check:
        if not args.out.exists() or args.out.read_text() != text:
            print(f"{args.out} is out of date: run python scripts/docs_scenarios.py",
                  file=sys.stderr)
            return 1
        return 0
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(text)
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
