"""The Python examples in the user guide run as written (in a scratch folder)."""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
FENCE = re.compile(r"```python\n(.*?)```", re.S)
PAGES = ["guide.md", "engine.md", "atlas.md", "continuation.md", "figures.md", "atlas-views.md"]


@pytest.mark.parametrize("page", PAGES)
def test_python_examples_run(page, tmp_path, monkeypatch):
    blocks = FENCE.findall((DOCS / page).read_text())
    assert blocks, f"no python examples in {page}"
    monkeypatch.chdir(tmp_path)
    if page == "atlas-views.md":  # its examples read an atlas called biped.sqlite
        from gaitatlas.explore import ExploreOptions, explore

        explore("biped.sqlite", "biped", options=ExploreOptions(
            patterns=("asymmetric-double-stance",), energy_max=1.8, max_branches=6)).close()
    ns: dict = {}
    for code in blocks:
        exec(compile(code, page, "exec"), ns)
    written = [f for f in os.listdir(tmp_path) if f.endswith((".png", ".gif", ".html"))]
    if page in ("guide.md", "figures.md", "atlas-views.md"):
        assert written, f"{page}: its examples wrote no figure"
