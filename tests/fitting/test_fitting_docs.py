"""docs/data.md: the example runs and prints what the page says."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

DOC = Path(__file__).resolve().parents[2] / "docs" / "data.md"


def _blocks(kind):
    return re.findall(rf"^```{kind}\n(.*?)^```", DOC.read_text(), flags=re.S | re.M)


@pytest.mark.skipif(not DOC.exists(), reason="docs not present (installed package)")
def test_docs_example_runs_and_output_matches(tmp_path, monkeypatch):
    code = _blocks("python")
    assert len(code) == 1
    monkeypatch.chdir(tmp_path)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code[0], str(DOC), "exec"), {"__name__": "__docs__"})
    printed = out.getvalue().strip()
    documented = DOC.read_text().split("Output (", 1)[1].split("```\n", 1)[1].split("```", 1)[0].strip()
    assert printed == documented
