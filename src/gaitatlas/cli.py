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


try:  # recent typer vendors click
    from typer._click.exceptions import ClickException as _ClickException
except ImportError:  # pragma: no cover - older typer on click
    from click.exceptions import ClickException as _ClickException
_Abort = typer.Abort

#: set to 1 to let an unexpected exception print its traceback
DEBUG_ENV = "GAITATLAS_DEBUG"


def _error(text: str) -> None:
    sys.stderr.write("error: " + " ".join(str(text).split()) + "\n")
    sys.stderr.flush()


def run_cli(argv: list[str] | None = None) -> int:
    """Run the command line on ``argv`` (default ``sys.argv[1:]``) and return
    its exit code: 0 done, 1 a result that did not converge, 2 bad input.
    Whatever goes wrong ends in at most one line ``error: ...`` on stderr,
    never a traceback: a usage error (unknown option, bad value) with exit
    code 2, a file the system refuses (missing, read-only, disk full) with
    exit code 2, an unexpected internal error with exit code 2 and its
    type (``GAITATLAS_DEBUG=1`` re-raises it, with its traceback)."""
    import os
    import sqlite3

    try:
        rv = app(args=argv, prog_name="gaitatlas", standalone_mode=False)
        return rv if isinstance(rv, int) else 0
    except _ClickException as exc:
        if type(exc).__name__ != "NoArgsIsHelpError":  # the help is already printed
            _error(exc.format_message())
        return int(getattr(exc, "exit_code", 2) or 2)
    except (KeyboardInterrupt, _Abort):
        _error("interrupted")
        return 130
    except SystemExit as exc:
        return exc.code if isinstance(exc.code, int) else (0 if exc.code is None else 2)
    except OSError as exc:
        if os.environ.get(DEBUG_ENV) == "1":
            raise
        where = f": {exc.filename}" if getattr(exc, "filename", None) else ""
        _error(f"{exc.strerror or exc}{where}")
        return 2
    except sqlite3.Error as exc:
        if os.environ.get(DEBUG_ENV) == "1":
            raise
        _error(f"atlas database error: {exc}")
        return 2
    except Exception as exc:  # noqa: BLE001 - never a traceback for the user
        if os.environ.get(DEBUG_ENV) == "1":
            raise
        _error(f"internal error ({type(exc).__name__}: {exc}); set {DEBUG_ENV}=1 for the traceback")
        return 2


def main() -> None:  # pragma: no cover - entry point
    sys.exit(run_cli())


if __name__ == "__main__":  # pragma: no cover
    main()
