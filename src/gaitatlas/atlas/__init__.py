"""The stored result of an exploration: a SQLite atlas of branches, points and
bifurcations (see :mod:`gaitatlas.atlas.store` for the schema). All SQL of
gaitatlas is here; the rows come and go as record types."""

from .store import (SCHEMA_VERSION, Atlas, AtlasError, BifurcationRecord, BranchRecord, PointRecord,
                    TaskRecord)

__all__ = ["Atlas", "AtlasError", "BifurcationRecord", "BranchRecord", "PointRecord", "SCHEMA_VERSION",
           "TaskRecord"]
