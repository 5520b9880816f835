"""The engine's written-out DOP853 tableau against scipy's coefficients.

``_rk_step`` and ``_dense_coefficients`` in the engine template spell out the
non-zero coefficients of ``scipy.integrate._ivp.dop853_coefficients`` as
literals (so the compiler sees straight-line code). Here one step of the biped
in single stance (a nonlinear right-hand side with the swing leg's trigonometry)
is checked sum by sum against scipy's arrays, given the engine's own stages:
stages, solution, error norm and continuous extension must agree to rounding.
A mistyped coefficient changes them by about h times its error, far above it.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate._ivp import dop853_coefficients as dc

from gaitatlas.gaits import PoincareMap


@pytest.fixture(scope="module")
def setup():
    pm = PoincareMap("biped", "symmetric-single-stance")
    y, d = pm.full_state(pm.vector({"xd": 0.9, "yd": -0.3, "alpha_r": 0.33,
                                    "alpha_l": -0.37, "alphad_l": 0.68}))
    return pm.kernel, pm.model_module, y, d, pm.p


@pytest.mark.parametrize("h", [0.02, 0.15])
def test_written_out_tableau_matches_scipys_coefficients(setup, h):
    # each sum of the engine's step is recomputed from scipy's arrays and the
    # engine's own stages K, so only rounding separates the two
    k, model, y, z, p = setup
    t = 0.3
    n = y.size
    eps = np.finfo(float).eps
    K = np.zeros((16, n))
    F = np.zeros((7, n))
    f = np.zeros(n)
    model.rhs(t, y, z, p, f)
    y_new, f_new, ytmp, kbuf = (np.zeros(n) for _ in range(4))
    k._rk_step(t, y, f, h, z, p, K, y_new, f_new, ytmp, kbuf)
    k._dense_coefficients(t, y, y_new, f, f_new, h, z, p, K, F, ytmp, kbuf)
    scale = np.max(np.abs(K))
    assert np.array_equal(K[0], f) and np.array_equal(K[12], f_new)
    out = np.zeros(n)
    for s in list(range(1, 12)) + [13, 14, 15]:
        model.rhs(t + dc.C[s] * h, y + h * (dc.A[s, :s] @ K[:s]), z, p, out)
        assert np.max(np.abs(K[s] - out)) < 1e-13 * scale, s
    assert np.max(np.abs(y_new - (y + h * (dc.B @ K[:12])))) < 1e-14 * max(1.0, np.max(np.abs(y)))
    model.rhs(t + h, y_new, z, p, out)
    assert np.max(np.abs(f_new - out)) < 1e-13 * scale
    dy = y_new - y
    assert np.array_equal(F[0], dy)
    assert np.max(np.abs(F[1] - (h * f - dy))) < 1e-15 * scale
    assert np.max(np.abs(F[2] - (2 * dy - h * (f_new + f)))) < 1e-15 * scale
    # rounding bound of the sums h·D·K (D's entries reach ~500)
    F_ref = h * (dc.D @ K)
    bound = 32 * eps * (h * np.abs(dc.D) @ np.abs(K) + np.abs(F_ref))
    assert np.all(np.abs(F[3:] - F_ref) <= bound)
    # the interpolant ends at the step's end
    k._dense_eval(F, y, 1.0, out)
    assert np.max(np.abs(out - y_new)) < 1e-14
    # error norm: Hairer's combined 5th/3rd-order estimate as in scipy's DOP853
    rtol = atol = 1e-10
    sc = atol + rtol * np.maximum(np.abs(y), np.abs(y_new))
    e5 = np.sum(((K[:13].T @ dc.E5) / sc) ** 2)
    e3 = np.sum(((K[:13].T @ dc.E3) / sc) ** 2)
    ref_err = abs(h) * e5 / np.sqrt((e5 + 0.01 * e3) * n)
    err = k._error_norm(y, y_new, h, K, rtol, atol)
    assert ref_err > 0.0 and err == pytest.approx(ref_err, rel=1e-6)
