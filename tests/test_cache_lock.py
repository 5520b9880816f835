"""numba's disk cache under two processes compiling one function at once
(gaitatlas.hybrid._cache_lock).

Two processes compile two signatures of one cached function (a contiguous
and a strided array) and save them while their saves are forced into the
interleaving that breaks numba's unlocked save: both read the empty index,
A writes its index entry, B overwrites it with its own under the same data
number, B writes its data file, A writes its data file last. Without the
lock a third process then runs the contiguous code on the strided array;
with it, both signatures come back right. The interleaving is forced with
flag files (each wait gives up after a timeout, which is what lets the
locked run go on: there B cannot enter its save until A has left).
"""

from __future__ import annotations

import subprocess
import sys
import textwrap

import numpy as np
import pytest

TOY = textwrap.dedent("""
    from numba import njit

    @njit(cache=True)
    def total(a):
        s = 0.0
        for i in range(a.shape[0]):
            s += a[i] * (i + 1)
        return s
""")

# argv: role (A: contiguous, B: strided, read: both), lock (0/1), flag dir, timeout
WORKER = textwrap.dedent("""
    import os, sys, time
    import numpy as np
    role, lock, flags, timeout = sys.argv[1], sys.argv[2] == "1", sys.argv[3], float(sys.argv[4])
    if lock:
        import gaitatlas.hybrid  # installs the lock
    import numba.core.caching as caching

    def touch(name):
        open(os.path.join(flags, name), "w").close()

    def wait(name):
        end = time.monotonic() + timeout
        while not os.path.exists(os.path.join(flags, name)) and time.monotonic() < end:
            time.sleep(0.02)

    C = caching.IndexDataCacheFile
    save_index, save_data = C._save_index, C._save_data
    if role == "A":
        def _save_index(self, ov):
            wait("B_read"); save_index(self, ov); touch("A_index")
        def _save_data(self, name, data):
            wait("B_data"); save_data(self, name, data)
    elif role == "B":
        def _save_index(self, ov):
            touch("B_read"); wait("A_index"); save_index(self, ov)
        def _save_data(self, name, data):
            save_data(self, name, data); touch("B_data")
    if role in "AB":
        C._save_index, C._save_data = _save_index, _save_data
    sys.path.insert(0, os.environ["TOY_DIR"])
    import toy
    x = np.arange(1.0, 21.0)
    arrays = {"A": [x], "B": [x[::2]], "read": [x, x[::2]]}[role]
    print(" ".join(repr(toy.total(a)) for a in arrays))
""")


def _run_race(tmp_path, lock: bool, timeout: float):
    (tmp_path / "toy.py").write_text(TOY)
    (tmp_path / "worker.py").write_text(WORKER)
    flags = tmp_path / "flags"
    flags.mkdir()
    env = {"NUMBA_CACHE_DIR": str(tmp_path / "cache"), "TOY_DIR": str(tmp_path),
           "PATH": "/usr/bin:/bin", "OMP_NUM_THREADS": "1"}
    args = [str(lock and 1 or 0), str(flags), str(timeout)]
    procs = [subprocess.Popen([sys.executable, str(tmp_path / "worker.py"), role, *args], env=env,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for role in "AB"]
    for p in procs:
        out, err = p.communicate(timeout=600)
        assert p.returncode == 0, err
    read = subprocess.run([sys.executable, str(tmp_path / "worker.py"), "read", *args], env=env,
                          capture_output=True, text=True, timeout=600)
    assert read.returncode == 0, read.stderr
    return [float(v) for v in read.stdout.split()]


def _expected():
    x = np.arange(1.0, 21.0)
    return [float(np.sum(a * np.arange(1, a.size + 1))) for a in (x, x[::2])]


@pytest.mark.slow
def test_two_processes_saving_two_signatures_at_once_keep_each_its_own_code(tmp_path):
    assert _run_race(tmp_path, lock=True, timeout=3.0) == _expected()


@pytest.mark.slow
def test_without_the_lock_the_forced_interleaving_swaps_the_code(tmp_path):
    """The control: the same forced interleaving breaks numba's own save
    (so the test above can fail)."""
    got = _run_race(tmp_path, lock=False, timeout=60.0)
    assert got[0] == _expected()[0] and got[1] != _expected()[1]
