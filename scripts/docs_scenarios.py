"""Write docs/scenarios.md from the scenario schema (``tetherdyn.scenario.schema_markdown``).

    python scripts/docs_scenarios.py            # rewrite docs/scenarios.md
    python scripts/docs_scenarios.py --check    # exit 1 if docs/scenarios.md is out of date
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _docgen import generated_doc_main

from tetherdyn.scenario import schema_markdown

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
    return schema_markdown().rstrip() + "\n" + FOOTER


def main(argv: list[str] | None = None) -> int:
    return generated_doc_main(render, DOC, "docs_scenarios.py", __doc__.splitlines()[0], argv)


if __name__ == "__main__":
    sys.exit(main())
