"""The plug-in boundary: generic layers name no model and no leg.

Every model is one package under ``gaitatlas/models/`` that declares
everything about itself; the generic layers ask it. These tests scan the
source for what would break that rule, so a model-specific shortcut in
generic code fails the suite instead of surviving review.
"""

from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "src" / "gaitatlas"

#: model names and leg keys that generic code must not contain
FORBIDDEN = re.compile(
    r"biped|quadruped|slip|bouncing|hopper"
    r"|alpha_l\b|alpha_r\b|alphad_l\b|alphad_r\b"
    r"|(?<![A-Za-z])(LH|RH|LF|RF)(?![A-Za-z])"
)


def _docstring_ids(tree: ast.AST) -> set[int]:
    ids = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) \
                    and isinstance(body[0].value.value, str):
                ids.add(id(body[0].value))
    return ids


def _names_in(tree: ast.AST):
    """(line, text) of every identifier, attribute, import, argument, keyword and
    non-docstring string constant (f-string parts included)."""
    docs = _docstring_ids(tree)
    for node in ast.walk(tree):
        text = None
        if isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docs:
            text = node.value
        elif isinstance(node, ast.Name):
            text = node.id
        elif isinstance(node, ast.Attribute):
            text = node.attr
        elif isinstance(node, ast.alias):
            text = f"{node.name} {node.asname or ''}"
        elif isinstance(node, ast.ImportFrom):
            text = node.module or ""
        elif isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            text = node.name
        elif isinstance(node, ast.arg):
            text = node.arg
        elif isinstance(node, ast.keyword):
            text = node.arg or ""
        if text:
            yield getattr(node, "lineno", 0), text


def generic_sources() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if "models" not in p.relative_to(PACKAGE).parts[:1])


def test_the_scan_finds_a_model_name_where_one_is_planted():
    planted = ast.parse('"""docstring: biped is fine here."""\nx = pmap.state["alpha_l"]\n'
                        'from gaitatlas.models.biped import AL\n')
    hits = [t for _, t in _names_in(planted) if FORBIDDEN.search(t)]
    assert sorted(hits) == ["alpha_l", "gaitatlas.models.biped"]
    assert not [t for _, t in _names_in(ast.parse('"""a biped docstring"""')) if FORBIDDEN.search(t)]


def test_generic_layers_name_no_model_and_no_leg():
    hits = []
    for path in generic_sources():
        tree = ast.parse(path.read_text(), str(path))
        for line, text in _names_in(tree):
            if FORBIDDEN.search(text):
                hits.append(f"{path.relative_to(ROOT)}:{line}: {text[:70]!r}")
    assert not hits, "generic code names a model or a leg:\n" + "\n".join(hits)


def test_nothing_in_the_repository_points_outside_it():
    outside = re.compile(r"\.\./shared|\bMODELS\.md|\bDESIGN\.md")
    bad = []
    for path in ROOT.rglob("*"):
        if not path.is_file() or any(part in (".git", ".venv", ".cache", "out", "node_modules", "build")
                                     or part.endswith(".egg-info") for part in path.relative_to(ROOT).parts):
            continue
        if path.suffix.lower() in (".png", ".gif", ".sqlite", ".mp4", ".pyc", ".csv"):
            continue
        try:
            text = path.read_text()
        except (UnicodeDecodeError, OSError):
            continue
        for k, line in enumerate(text.splitlines(), 1):
            if outside.search(line) and path.name != Path(__file__).name:
                bad.append(f"{path.relative_to(ROOT)}:{k}")
    assert not bad, "references outside the repository:\n" + "\n".join(bad)


def test_every_registered_model_is_a_package_that_declares_itself():
    from gaitatlas.models import get_model, model_names

    names = model_names(all=True)
    assert {"biped", "biped_slip", "quadruped_aoa", "quadruped_headed", "bouncing_ball"} <= set(names)
    for name in names:
        m = get_model(name)
        assert m.name == name == m.spec.name
        assert m.dynamics.startswith(f"gaitatlas.models.{name}.") or not m.dynamics.startswith("gaitatlas.")
        assert (PACKAGE / "models" / name / "__init__.py").exists()
        for p in m.spec.parameters:
            assert p.unit and p.doc, f"{name}.{p.name} lacks a unit or a doc"
            p.check(p.default)


def test_an_unknown_model_is_a_clear_error_naming_the_known_ones():
    from gaitatlas.hybrid.model import ParameterError
    from gaitatlas.models import get_model

    with pytest.raises(ParameterError, match=r"unknown model 'bipod'; known: .*biped"):
        get_model("bipod")
