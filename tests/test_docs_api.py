"""The API reference in docs/api/ (``scripts/docs_api.py``, pdoc) is complete and current.

For each public module the page exists and documents exactly the names of the
module's ``__all__`` (pdoc gives each a ``<section id="name">``; exported submodules
are links to their own pages). Only the lists of names are compared, not the HTML, so
a docstring edit does not make the pages stale, while a name added, removed or renamed
does: then run ``python scripts/docs_api.py`` (``make docs``).
"""

from __future__ import annotations

import importlib
import re
import sys
import types
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
docs_api = pytest.importorskip("docs_api", reason="pdoc is a dev dependency")

SECTION = re.compile(r'<section id="([A-Za-z_][A-Za-z_0-9]*)"')
STALE = "docs/api is stale: run python scripts/docs_api.py"


@pytest.mark.parametrize("name", docs_api.MODULES)
def test_page_lists_the_names_of_all(name):
    page = docs_api.page(docs_api.OUT, name)
    assert page.is_file(), f"no page {page.relative_to(ROOT)}: {STALE}"
    html = page.read_text(encoding="utf-8")
    module = importlib.import_module(name)
    names = list(module.__all__)
    submodules = {n for n in names if isinstance(getattr(module, n), types.ModuleType)}
    documented = set(SECTION.findall(html))
    want = set(names) - submodules
    assert documented == want, (f"{name}: missing {sorted(want - documented)}, "
                                f"extra {sorted(documented - want)}: {STALE}")
    for sub in sorted(submodules):
        assert f'href="{name.rsplit(".", 1)[-1]}/{sub}.html"' in html, f"{name}.{sub}: {STALE}"


def test_every_public_module_has_all():
    for name in docs_api.MODULES:
        assert hasattr(importlib.import_module(name), "__all__"), name
