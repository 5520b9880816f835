"""The Python examples in the user guide run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
FENCE = re.compile(r"```python\n(.*?)```", re.S)


@pytest.mark.parametrize("page", ["engine.md", "atlas.md"])
def test_python_examples_run(page, capsys):
    blocks = FENCE.findall((DOCS / page).read_text())
    assert blocks, f"no python examples in {page}"
    ns: dict = {}
    for code in blocks:
        exec(compile(code, f"{page}", "exec"), ns)
    assert capsys.readouterr().out.strip()
