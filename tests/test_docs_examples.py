"""Every Python example in the README and the docs runs as written (in a scratch folder).

Pages whose examples another test runs, and checks against the numbers the
page prints, are listed in ``RUN_ELSEWHERE``; every other page with a Python
block is run here, so a new page's examples cannot go untested.
"""

from __future__ import annotations

import os
import re
from pathlib import Path

import pytest
from conftest import copy_atlas

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
FENCE = re.compile(r"```python\n(.*?)```", re.S)

#: page -> the test that runs (or checks) its Python blocks
RUN_ELSEWHERE = {
    "fitting.md": "tests/test_fitting_fit.py (checks the printed numbers)",
    "data.md": "tests/fitting/test_fitting_docs.py (checks the printed numbers)",
    "new-model.md": "tests/test_tutorial_model.py (the blocks are the package's files)",
}
#: pages whose examples write a figure or a page
DRAWING = ("guide.md", "figures.md", "atlas-views.md", "api.md")


def pages_with_examples() -> list[Path]:
    pages = [p for p in [ROOT / "README.md", *sorted(DOCS.glob("*.md"))] if FENCE.search(p.read_text())]
    return [p for p in pages if p.name not in RUN_ELSEWHERE]


PAGES = pages_with_examples()


def test_the_pages_run_elsewhere_have_their_tests():
    for page, where in RUN_ELSEWHERE.items():
        assert FENCE.search((DOCS / page).read_text()), f"{page} has no Python example any more"
        test_file = ROOT / where.split()[0]
        assert page in test_file.read_text(), f"{test_file} does not read {page}"


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_python_examples_run(page, tmp_path, monkeypatch, request, capsys):
    blocks = FENCE.findall(page.read_text())
    monkeypatch.chdir(tmp_path)
    if page.name == "atlas-views.md":  # its examples read an atlas called biped.sqlite
        copy_atlas(request.getfixturevalue("docs_atlas_path"), tmp_path / "biped.sqlite")
    ns: dict = {}
    capsys.readouterr()
    for code in blocks:
        exec(compile(code, page.name, "exec"), ns)
    printed = capsys.readouterr().out
    written = [f for f in os.listdir(tmp_path) if f.endswith((".png", ".gif", ".html"))
               or (tmp_path / f).is_dir()]
    if page.name in DRAWING:
        assert written, f"{page.name}: its examples wrote no figure"
        for f in written:
            p = tmp_path / f
            size = sum(q.stat().st_size for q in p.rglob("*")) if p.is_dir() else p.stat().st_size
            assert size > 1000, f"{page.name}: {f} is (nearly) empty"
    check_printed(page.name, "\n".join(blocks), printed)


def check_printed(page: str, code: str, printed: str) -> None:
    """What the examples print is checked, not only that they run: a page
    that prints prints something; a printed line that starts with a flag
    (``converged``, ``ok``, ``stable`` first in the examples' prints) does
    not start with False; no printed number is NaN."""
    if "print(" not in code:
        return
    assert printed.strip(), f"{page}: the examples print nothing"
    for line in printed.splitlines():
        words = line.replace(",", " ").split()
        assert not (words and words[0] == "False"), f"{page}: printed {line!r}"
        assert "nan" not in [w.strip("()[]{}'\"").lower() for w in words], f"{page}: printed {line!r}"
