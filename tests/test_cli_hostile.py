"""Hostile options: every command driven with random options and values
(hypothesis) exits 0, 1 or 2 with at most one line on stderr and never a
traceback (issue 18, item 3).

The commands run in this process through :func:`gaitatlas.cli.run_cli` (the
entry point's own function), each example under a wall-clock alarm: a valid
combination that starts a long computation (an exploration with the default
budget) is cut off after ``ALARM_S`` and counted as "ran", not as a failure.
A few fixed hostile command lines also go through the real entry point in a
subprocess.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from collections import Counter

import pytest
import typer
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gaitatlas.cli import app, run_cli

ALARM_S = 6.0
#: values that break parsers, ranges and files
HOSTILE = ["", " ", "-1", "0", "1", "2", "1e309", "-1e309", "nan", "inf", "-inf", "1e-320", "3.5", "abc",
           "k_leg=nan", "k_leg=1e400", "k_leg=-1", "=,=", "x=1,x=2", "k_leg=20,k_leg=20", "xd=0.5,yd",
           "biped", "hopper", "bouncing_ball", "quadruped_aoa", "nope", "walk", "run", "trot",
           "symmetric-single-stance", "hop", "missing.sqlite", "out.sqlite", ".", "..", "/", "/dev/null",
           "junk.sqlite", "truncated.sqlite", "small.sqlite", "dir", "junk.csv", "none", "all", "-",
           "--", "-q", "--json", "\u00e9\u00e8\U0001F642", "a" * 3000, "9" * 400, "0x10", "1_000", "%s%n",
           "$(echo hi)", "speed-energy", "3d", "0.00001", "-0"]


NUMBERS = ["-1", "0", "1", "2", "1e309", "nan", "inf", "-inf", "1e-320", "3.5", "0.5", "1e6", "-0", "9" * 400,
           "100000000"]
PATHS = ["missing.sqlite", "out.sqlite", "small.sqlite", "truncated.sqlite", "junk.sqlite", "dir", "junk.csv",
         "/", "/dev/null", "dir/new.html", "out.html", "out.png", "out.gif", "nodir/x.sqlite"]
NAMES = ["biped", "hopper", "nope", "bouncing_ball", "walk", "run", "hop", "symmetric-single-stance",
         "k_leg=20", "xd=0.5,yd=-1", "yd=-1", "xd", "", "speed-energy", "3d", "hopping"]
#: a value of the option's own kind most of the time, so commands get past parsing
POOLS = {"float": NUMBERS, "int": NUMBERS, "integer": NUMBERS, "path": PATHS, "posixpath": PATHS}
EXAMPLES = int(os.environ.get("GAITATLAS_HOSTILE_EXAMPLES", "150"))


def _value(draw, p):
    try:
        kind = p.bare_type().lower() if hasattr(p, "bare_type") else p.type.name.lower()
    except Exception:  # noqa: BLE001 - another typer/click version: any pool
        kind = "text"
    pool = POOLS.get(kind, NAMES)
    if p.name in ("out", "file", "data"):
        pool = PATHS
    return draw(st.sampled_from(pool if draw(st.integers(0, 9)) < 7 else HOSTILE))


class _Slow(BaseException):
    """The example's alarm: the command ran past ALARM_S."""


def _alarm(signum, frame):
    raise _Slow()


def _walk(cmd, path=()):
    subs = getattr(cmd, "commands", None)
    if subs:
        for name, sub in sorted(subs.items()):
            yield from _walk(sub, (*path, name))
    else:
        yield path, cmd


COMMANDS = list(_walk(typer.main.get_command(app)))


@st.composite
def command_lines(draw):
    path, cmd = draw(st.sampled_from(COMMANDS))
    argv = list(path)
    args = [p for p in cmd.params if p.param_type_name == "argument"]
    opts = [p for p in cmd.params if p.param_type_name == "option"]
    for p in args:
        if draw(st.integers(0, 9)):  # sometimes missing
            argv.append(_value(draw, p))
    for p in draw(st.lists(st.sampled_from(opts), max_size=6)) if opts else []:
        name = draw(st.sampled_from(list(p.opts) + list(getattr(p, "secondary_opts", []) or [])))
        argv.append(name)
        if not getattr(p, "is_flag", False) and draw(st.integers(0, 9)):
            argv.append(_value(draw, p))
    if draw(st.integers(0, 5)) == 0:
        argv.insert(draw(st.integers(0, len(argv))), draw(st.sampled_from(["--bogus", "-Z", "--out=", "---"])))
    return argv


@pytest.fixture(scope="module")
def hostile_dir(tmp_path_factory):
    from gaitatlas.explorer import ExploreOptions, explore

    d = tmp_path_factory.mktemp("hostile")
    explore(d / "small.sqlite", "hopper", options=ExploreOptions(patterns=("hop",), energy_max=1.4,
                                                                 max_branches=3)).close()
    data = (d / "small.sqlite").read_bytes()
    (d / "truncated.sqlite").write_bytes(data[: len(data) // 3])
    (d / "junk.sqlite").write_bytes(b"not a database\n" * 100)
    (d / "junk.csv").write_text("t,fz\n0,abc\n1,\n")
    (d / "dir").mkdir()
    return d


STATS: Counter = Counter()


def test_every_command_with_hostile_options_exits_cleanly(hostile_dir, monkeypatch, capsys):
    monkeypatch.chdir(hostile_dir)
    old = signal.signal(signal.SIGALRM, _alarm)

    @settings(max_examples=EXAMPLES, deadline=None, derandomize=EXAMPLES <= 150,
              suppress_health_check=list(HealthCheck))
    @given(argv=command_lines())
    def check(argv):
        capsys.readouterr()
        signal.setitimer(signal.ITIMER_REAL, ALARM_S, 1.0)  # again every second if swallowed
        try:
            code = run_cli(argv)
        except _Slow:
            STATS["ran past the alarm"] += 1
            capsys.readouterr()
            return
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
        out, err = capsys.readouterr()
        STATS[f"exit {code}"] += 1
        assert code in (0, 1, 2), (argv, code, err[-2000:])
        assert "Traceback" not in err and "Traceback" not in out, (argv, err[-2000:])
        lines = [ln for ln in err.splitlines() if ln.strip()]
        assert len(lines) <= 1, (argv, err[-2000:])
        if code == 2:
            assert lines and lines[0].startswith("error: "), (argv, err)
        assert "internal error" not in err, (argv, err)

    try:
        check()
    finally:
        signal.signal(signal.SIGALRM, old)
    print(dict(STATS))
    assert STATS["exit 2"] > 0 and sum(STATS.values()) >= 100


@pytest.mark.parametrize("argv", [
    ["explore", "hopper", "--out", "x.sqlite", "--energy-max", "nan"],
    ["atlas", "summary", "truncated.sqlite"],
    ["atlas", "points", "small.sqlite", "-b", "99999999999999999999999"],
    ["report", "junk.sqlite", "-o", "dir"],
    ["find", "biped", "--guess", "xd=1e400"],
    ["nosuchcommand"],
    ["study", "hopper", "--param", "k_leg", "--values", "nan", "--out", "dir"],
    ["study", "hopper", "--param", "k_leg", "--values", "1:2:3", "--out", "small.sqlite"],
])
def test_the_entry_point_gives_one_line_and_no_traceback(hostile_dir, argv):
    p = subprocess.run([sys.executable, "-m", "gaitatlas.cli", *argv], cwd=hostile_dir,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 2, (argv, p.returncode, p.stderr)
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: "), (argv, p.stderr)
