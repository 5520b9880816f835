"""A study on disk, read: :class:`Study` (``DIR/study.sqlite``, the index of
:mod:`gaitatlas.atlas.study_index`, and the atlases in ``DIR/atlases/``), and
``DIR/study.json``, the same for readers without SQLite.

``study.json``::

    {"model", "model_version", "param", "values", "param2", "values2",
     "params" (the fixed parameters), "options" (the explorer's), "status",
     "atlases": [{"id", "value", "value2", "params" (every model parameter),
                  "atlas" (path relative to DIR), "status", "summary"
                  (Atlas.summary(), null until complete), "error"}],
     "critical": null}

``critical`` is the extension point of the two-parameter continuation
(added by the two-parameter continuation): the name of ``DIR/critical.json``
once that has been written from the ``critical`` table of the index; a study
alone leaves it null.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

from gaitatlas.atlas import Atlas
from gaitatlas.atlas.study_index import INDEX_NAME, AtlasEntry, StudyIndex, StudyIndexError

JSON_NAME = "study.json"
#: the file of the two-parameter continuation's points (added by the two-parameter continuation)
CRITICAL_NAME = "critical.json"


class Study:
    """A study folder, read-only: ``meta()``, ``entries()`` (one
    :class:`~gaitatlas.atlas.study_index.AtlasEntry` per atlas),
    ``open_atlas(entry)``, ``summary()``, ``critical()``."""

    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        try:
            self.index = StudyIndex.open(self.root / INDEX_NAME)
        except StudyIndexError as exc:
            raise StudyError(str(exc)) from None

    def close(self) -> None:
        self.index.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def meta(self) -> dict[str, Any]:
        return self.index.meta()

    def entries(self) -> list[AtlasEntry]:
        return self.index.entries()

    def atlas_path(self, entry: AtlasEntry) -> Path:
        return self.root / entry.path

    def open_atlas(self, entry: AtlasEntry | int) -> Atlas:
        """The (read-only) atlas of ``entry`` (or of the entry with that id)."""
        if isinstance(entry, int):
            entry = self.entries()[entry]
        return Atlas.open(self.atlas_path(entry))

    def critical(self) -> list[dict]:
        """The two-parameter continuation's points (added by the two-parameter continuation; [] before)."""
        return self.index.critical()

    def summary(self) -> dict[str, Any]:
        es = self.entries()
        m = self.meta()
        return {"model": m["model"], "param": m["param"], "param2": m.get("param2"),
                "status": m["status"], "atlases": len(es),
                "complete": sum(e.status == "complete" for e in es),
                "failed": sum(e.status == "failed" for e in es),
                "pending": sum(e.status == "pending" for e in es)}

    def as_json(self) -> dict[str, Any]:
        """The content of ``study.json``."""
        m = self.meta()
        out = {k: m.get(k) for k in ("model", "model_version", "param", "values", "param2", "values2",
                                     "params", "options", "status")}
        out["atlases"] = [{"id": e.id, "value": e.value, "value2": e.value2, "params": e.params,
                           "atlas": e.path, "status": e.status, "summary": e.summary, "error": e.error}
                          for e in self.entries()]
        out["critical"] = CRITICAL_NAME if (self.root / CRITICAL_NAME).exists() else None
        return out


class StudyError(ValueError):
    """A study that cannot run as asked (its folder, its scheduler)."""


def write_json_atomic(path: Path, obj) -> None:
    """Write ``obj`` as JSON to ``path``: a temporary file beside it, then renamed over it."""
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "w") as f:
        json.dump(obj, f, indent=1)
        f.write("\n")
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def write_study_json(root: Path, index: StudyIndex) -> None:
    """``DIR/study.json`` from the index (atomically)."""
    study = Study.__new__(Study)
    study.root = Path(root)
    study.index = index
    write_json_atomic(Path(root) / JSON_NAME, study.as_json())


def open_study(root: str | os.PathLike) -> Study:
    """The study in the folder ``root`` (read-only)."""
    return Study(root)


__all__ = ["CRITICAL_NAME", "JSON_NAME", "Study", "StudyError", "open_study", "write_json_atomic",
           "write_study_json"]
