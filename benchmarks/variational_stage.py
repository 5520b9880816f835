"""Where the exact monodromy's variational replay spends its time: one DOP853 stage of the
augmented system, taken apart (the profile behind ``benchmarks/monodromy.py``'s 3× target).

For the biped (single stance, m = 5 tangent columns, the model's compiled functions as the
variational module inlines them) prints the median CPU time per call of

- ``rhs`` (the vector field), ``rhs_jacobian`` (∂f/∂w, N_STATE × N_W) and
  ``rhs_jacobian_tangent`` (A·T, generated over A's structural non-zeros, docs/models.md M22),
- a stage as session 14 computed it (the dense A, then its products with the tangent in
  loops over A's entries and the m columns: the baseline, in the same run),
- ``_aug_rhs`` (the vector field and the generated products: what every stage costs), and
  the same with the tangent's width m a compile-time constant at the call,
- one ``_rk_step`` (12 stages and the FSAL derivative), also with m constant, and the error
  norm on the state and tangent (``err_all``) or on the state alone;

then ``stage_dense_over_generated`` and whether the three stages' results are bitwise the same.

Measured (session 14, load ≈ 10, the dense products): _aug_rhs 238 ns (the products ≈ 150 ns
of it), 137 ns with m constant; _rk_step 3.4 µs; error norm 470 ns (102 on the state alone).
Session 15 (M22, load ≈ 20): rhs 40 ns, rhs_jacobian 51, rhs_jacobian_tangent 74, the dense
stage 242 against _aug_rhs 112 (stage_dense_over_generated=2.17, bitwise the same), 102
with m constant; _rk_step 1.8 µs (1.75 with m constant); error norm 384 ns (130 on the
state alone). So a replay step is ≈ 2.2 µs, forward running's 17 ≈ 37 µs against ≈ 21 µs
for one map: m a compile-time constant is now worth ≈ 10 % of a stage, not pursued.

Run: ``.venv/bin/python benchmarks/variational_stage.py``
"""

from __future__ import annotations

import importlib
import statistics
import time

import numpy as np
from numba import njit

from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid.compile import jacobians_module, load_variational

N_CALLS = 100_000


def main() -> None:
    pm = PoincareMap("biped", "symmetric-single-stance", rtol=1e-10, atol=1e-10)
    V = load_variational(pm.spec.module)
    J = importlib.import_module(jacobians_module(pm.spec.module))
    n, n_zc, m = V.N_STATE, V.N_ZC, 5
    rhs, tan, aug, rk, err = V._rhs_inl, V._tan_inl, V._aug_rhs, V._rk_step, V._error_norm
    jac = njit(inline="always", error_model="numpy", _nrt=False)(J.rhs_jacobian.py_func)
    nw = V.N_W

    @njit(error_model="numpy", _nrt=False)
    def dense(t, U, z, p, C, m, A, out):
        # session 14's _aug_rhs: the dense Jacobian, then its products with the
        # tangent in loops over the m columns (the baseline of the generated ones)
        y = U[:n]
        rhs(t, y, z, p, out[:n])
        jac(t, y, z, p, A)
        for i in range(n):
            base = n + i * m
            for c in range(m):
                out[base + c] = 0.0
            for j in range(n):
                a = A[i, j]
                if a != 0.0:
                    rj = n + j * m
                    for c in range(m):
                        out[base + c] += a * U[rj + c]
            for jj in range(nw - n):
                a = A[i, n + jj]
                if a != 0.0:
                    for c in range(m):
                        out[base + c] += a * C[jj * m + c]

    @njit
    def loop(which, k, mm, U, z, p, C, A, B, out, K, Unew, Utmp):
        s = 0.0
        for _ in range(k):
            U[0] += 1e-13
            if which == 0:
                rhs(0.0, U[:n], z, p, out[:n])
            elif which == 1:
                jac(0.0, U[:n], z, p, A)
            elif which == 2:
                tan(0.0, U[:n], z, p, U[n:], C, mm, out[n:])
            elif which == 3:
                dense(0.0, U, z, p, C, mm, A, out)               # session 14's stage
            elif which == 4:
                aug(0.0, U, z, p, C, mm, 0, B, out)              # m at run time, as in the kernels
            elif which == 5:
                aug(0.0, U, z, p, C, 5, 0, B, out)               # m a constant at the call
            elif which == 6:
                rk(0.0, U, 1e-3, z, p, C, mm, 0, B, K, Unew, Utmp, U.size)
            elif which == 7:
                rk(0.0, U, 1e-3, z, p, C, 5, 0, B, K, Unew, Utmp, U.size)
            elif which == 8:
                s += err(U, Unew, 1e-3, K, 1e-10, 1e-10, U.size, Utmp)
            else:
                s += err(U, Unew, 1e-3, K, 1e-10, 1e-10, n, Utmp)
            s += out[n + 1]
        return s

    rng = np.random.default_rng(1)
    U = rng.random(n * (1 + m))
    y, d = pm.full_state(pm.vector({"xd": 0.94, "yd": -0.33, "alpha_r": 0.33, "alpha_l": -0.37,
                                    "alphad_l": 0.68}))
    U[:n] = y
    p = pm.p
    C = rng.random(n_zc * m)
    A = np.zeros((n, nw))
    B = np.zeros((n, max(V.N_PARAM, 1)))
    out = np.zeros(U.size)
    K = rng.random((13, U.size))
    Unew, Utmp = np.zeros(U.size), np.zeros(U.size)
    names = ["rhs", "rhs_jacobian", "rhs_jacobian_tangent", "stage, dense (session 14)",
             "_aug_rhs", "_aug_rhs, m constant", "_rk_step", "_rk_step, m constant",
             "error norm (all)", "error norm (state)"]
    med = []
    for which, name in enumerate(names):
        loop(which, 10, m, U, d, p, C, A, B, out, K, Unew, Utmp)
        k = N_CALLS // (20 if which in (6, 7) else 1)
        ts = []
        for _ in range(5):
            t0 = time.process_time()
            loop(which, k, m, U, d, p, C, A, B, out, K, Unew, Utmp)
            ts.append((time.process_time() - t0) / k)
        med.append(statistics.median(ts))
        print(f"{name:26s} {med[-1] * 1e9:8.0f} ns")
    print(f"stage_dense_over_generated={med[3] / med[4]:.2f}")
    outs = []
    for which in (3, 4, 5):
        o, U1 = np.zeros(U.size), U.copy()
        loop(which, 1, m, U1, d, p, C, A, B, o, K, Unew, Utmp)
        outs.append(o)
    print(f"bitwise_same={bool(np.array_equal(outs[0], outs[1]) and np.array_equal(outs[1], outs[2]))}"
          f" jacobian_nonzeros={int(np.count_nonzero(A))} of {A.size}")


if __name__ == "__main__":
    main()
