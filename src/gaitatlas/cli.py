"""The ``gaitatlas`` command line (typer).

Every module in :mod:`gaitatlas.commands` that defines ``register(app)`` adds
its commands here. Bad input prints one line ``error: ...`` on stderr and
exits with code 2; a run that did not converge still prints its result (with
the reason) and exits with code 1.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import typer

import gaitatlas.commands as _commands

app = typer.Typer(add_completion=False, no_args_is_help=True,
                  help="Find, map and explain the passive gaits of legged systems.")

for _info in sorted(pkgutil.iter_modules(_commands.__path__), key=lambda m: m.name):
    if _info.name.startswith("_"):
        continue
    _mod = importlib.import_module(f"{_commands.__name__}.{_info.name}")
    if hasattr(_mod, "register"):
        _mod.register(app)


def main() -> None:  # pragma: no cover - entry point
    try:
        app()
    except KeyboardInterrupt:
        sys.exit(130)


if __name__ == "__main__":  # pragma: no cover
    main()
