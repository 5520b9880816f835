"""Every concrete ``gaitatlas ...`` command shown in the README and the user guide runs as written."""

from __future__ import annotations

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

DOCS = Path(__file__).resolve().parents[1] / "docs"
PLACEHOLDER = re.compile(r"\[|\||\bFILE\b|\bDIR\b|\.\.\.")


def commands(page: Path) -> list[str]:
    out = []
    for lang, block in re.findall(r"```(\w*)\n(.*?)```", page.read_text(), re.S):
        if lang == "python":
            continue
        for line in block.replace("\\\n", " ").splitlines():
            line = " ".join(line.split("#", 1)[0].split())
            if line.startswith("gaitatlas ") and not PLACEHOLDER.search(line):
                out.append(line)
    return out


PAGES = [p for p in [DOCS.parent / "README.md", *sorted(DOCS.glob("*.md"))] if commands(p)]


@pytest.mark.parametrize("page", PAGES, ids=[p.name for p in PAGES])
def test_documented_commands_run(page, tmp_path):
    cmds = commands(page)
    if any("atlas.sqlite" in c for c in cmds) and not any("--out atlas.sqlite" in c for c in cmds):
        from gaitatlas.explorer import ExploreOptions, explore

        explore(tmp_path / "atlas.sqlite", "biped", options=ExploreOptions(
            patterns=("asymmetric-double-stance",), energy_max=1.8, max_branches=6)).close()
    for cmd in cmds:
        args = shlex.split(cmd)[1:]
        p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", *args], cwd=tmp_path,
                           capture_output=True, text=True, timeout=600)
        assert p.returncode == 0, (page.name, cmd, p.stderr[-2000:])
        assert p.stdout.strip() or any(tmp_path.iterdir()), (page.name, cmd)
