"""The stored result of an exploration: a SQLite atlas of branches, points and
bifurcations (see :mod:`gaitatlas.atlas.store` for the schema)."""

from .store import Atlas, AtlasError, PointRecord, SCHEMA_VERSION

__all__ = ["Atlas", "AtlasError", "PointRecord", "SCHEMA_VERSION"]
