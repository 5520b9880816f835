"""A non-finite start ends a run with a reason; it never hangs the engine.

The engine's step control rejected a step with a non-finite error estimate
and shrank it, returning NON_FINITE once the step was below its floor; but
from a NaN or infinite state the first step size is NaN, every comparison
with NaN is false, rejected steps are not counted, and the loop never ended
(``simulate`` with a NaN in its initial state hung for ever). The kernel is
run in a subprocess with a time limit: compiled code cannot be interrupted.
"""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np
import pytest

from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid import simulate
from gaitatlas.hybrid.model import ParameterError

_SCRIPT = r"""
import numpy as np
from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid.status import NON_FINITE
pm = PoincareMap("biped", "asymmetric-double-stance")
y0, d0 = pm.full_state(pm.vector({"yd": -1.0}))
cap = 64
for bad in (float("nan"), float("inf"), -float("inf")):
    for i in (0, 1, y0.size - 1):
        y = y0.copy()
        y[i] = bad
        ev_t, ev_k = np.empty(cap), np.empty(cap, np.int64)
        ev_y, ev_z = np.empty((cap, y.size)), np.empty((cap, d0.size))
        out_t, out_y, out_z = np.empty(2), np.empty((2, y.size)), np.empty((2, d0.size))
        status = pm.kernel.integrate(0.0, y, d0.copy(), pm.p, 5.0, 1e-10, 1e-10, np.inf, -1, 1, ev_t,
                                     ev_k, ev_y, ev_z, np.inf, out_t, out_y, out_z)[0]
        assert status == NON_FINITE, (bad, i, status)
print("ok")
"""


def test_a_non_finite_initial_state_ends_the_engine_run_as_non_finite():
    out = subprocess.run([sys.executable, "-c", _SCRIPT], capture_output=True, text=True, timeout=600,
                         env=dict(os.environ))
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr[-2000:]


@pytest.mark.parametrize("bad", [float("nan"), float("inf")])
def test_simulate_refuses_a_non_finite_initial_state_naming_it(bad):
    pm = PoincareMap("biped", "asymmetric-double-stance")
    y, d = pm.full_state(pm.vector({"yd": -1.0}))
    y = y.copy()
    y[1] = bad
    name = pm.spec.state_names[1]
    with pytest.raises(ParameterError, match=rf"y0 must be finite: {name} is {bad}"):
        simulate("biped", y, d, t_max=1.0)
    d = d.copy()
    d[0] = bad
    with pytest.raises(ParameterError, match=r"z0 must be finite: entry 0"):
        simulate("biped", pm.full_state(pm.vector({"yd": -1.0}))[0], d, t_max=1.0)
    assert np.isfinite(simulate("biped", *pm.full_state(pm.vector({"yd": -1.0})), t_max=0.5).t[-1])
