"""The one error type for bad force data."""

from __future__ import annotations

__all__ = ["GrfDataError"]


class GrfDataError(ValueError):
    """A force recording cannot be used; the message names the source and the problem.

    The message is one line: ``"<file>: <problem>"`` (``<array>`` for in-memory data).
    """

    def __init__(self, source: str, problem: str) -> None:
        self.source = str(source)
        self.problem = " ".join(str(problem).split())  # always one line
        super().__init__(f"{self.source}: {self.problem}")

    def __reduce__(self):  # picklable (process pools) despite the two-argument init
        return (type(self), (self.source, self.problem))
