"""Where the exact monodromy's variational replay spends its time: one DOP853 stage of the
augmented system, taken apart (the profile behind ``benchmarks/monodromy.py``'s 3× target).

For the biped (single stance, m = 5 tangent columns, the model's compiled functions as the
variational module inlines them) prints the median CPU time per call of

- ``rhs`` (the vector field) and ``rhs_jacobian`` (∂f/∂w, N_STATE × N_W),
- ``_aug_rhs`` (both, plus the products A·T of the tangent: what every stage costs),
- the same with the tangent's width m a compile-time constant (the products' loops unrolled;
  the result is checked to be bitwise the same),
- one ``_rk_step`` (12 stages and the FSAL derivative) and the error norm on the state and
  tangent (``err_all``) or on the state alone.

Measured (session 14, load ≈ 10): rhs 40 ns, rhs_jacobian 50 ns, _aug_rhs 238 ns (the
products ≈ 150 ns of it), 137 ns with m a constant at the call (bitwise the same result);
_rk_step 3.4 µs, 2.2 µs with m constant; error norm 470 ns (102 ns on the state alone). So
the replay's cost is the Jacobian products with the tangent inside every stage (their short
loops over the m columns, whose length the kernels know only at run time), not the step
control: 17 steps × 3.4 µs ≈ 58 µs of the exact monodromy's 104 µs against 21 µs for one
map (forward running, ``exact_jacobian`` timed beside ``PoincareMap.__call__``). Kernels specialised
on m would save ≈ 1/3 of the replay (exact/map ≈ 4.0 instead of 4.9, ≈ 3.7 with the error
on the state alone); 3× needs, beyond that, the products generated per model (straight-line
code over the structural non-zeros, 23 of the 80 entries here) or the map's own run shared
with the replay.

Run: ``.venv/bin/python benchmarks/variational_stage.py``
"""

from __future__ import annotations

import statistics
import time

import numpy as np
from numba import njit

from gaitatlas.gaits import PoincareMap
from gaitatlas.hybrid.compile import load_variational

N_CALLS = 100_000


def main() -> None:
    pm = PoincareMap("biped", "symmetric-single-stance", rtol=1e-10, atol=1e-10)
    V = load_variational(pm.spec.module)
    n, n_zc, m = V.N_STATE, V.N_ZC, 5
    rhs, jac, aug, rk, err = V._rhs_inl, V._jac_inl, V._aug_rhs, V._rk_step, V._error_norm
    y, d = pm.full_state(pm.vector({"xd": 0.94, "yd": -0.33, "alpha_r": 0.33, "alpha_l": -0.37,
                                    "alphad_l": 0.68}))
    p = pm.p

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
                aug(0.0, U, z, p, C, mm, 0, A, B, out)           # m at run time, as in the kernels
            elif which == 3:
                aug(0.0, U, z, p, C, 5, 0, A, B, out)            # m a constant at the call
            elif which == 4:
                rk(0.0, U, 1e-3, z, p, C, mm, 0, A, B, K, Unew, Utmp, U.size)
            elif which == 5:
                rk(0.0, U, 1e-3, z, p, C, 5, 0, A, B, K, Unew, Utmp, U.size)
            elif which == 6:
                s += err(U, Unew, 1e-3, K, 1e-10, 1e-10, U.size)
            else:
                s += err(U, Unew, 1e-3, K, 1e-10, 1e-10, n)
            s += out[n + 1]
        return s

    rng = np.random.default_rng(1)
    U = rng.random(n * (1 + m))
    U[:n] = y
    C = rng.random((n_zc, m))
    A = np.zeros((n, V.N_W))
    B = np.zeros((n, max(V.N_PARAM, 1)))
    out = np.zeros(U.size)
    K = rng.random((13, U.size))
    Unew, Utmp = np.zeros(U.size), np.zeros(U.size)
    names = ["rhs", "rhs_jacobian", "_aug_rhs", "_aug_rhs, m constant", "_rk_step", "_rk_step, m constant",
             "error norm (all)", "error norm (state)"]
    for which, name in enumerate(names):
        loop(which, 10, m, U, d, p, C, A, B, out, K, Unew, Utmp)
        k = N_CALLS // (20 if which in (4, 5) else 1)
        ts = []
        for _ in range(5):
            t0 = time.process_time()
            loop(which, k, m, U, d, p, C, A, B, out, K, Unew, Utmp)
            ts.append((time.process_time() - t0) / k)
        print(f"{name:22s} {statistics.median(ts) * 1e9:8.0f} ns")
    o1, o2 = np.zeros(U.size), np.zeros(U.size)
    U1, U2 = U.copy(), U.copy()
    loop(2, 1, m, U1, d, p, C, A, B, o1, K, Unew, Utmp)
    loop(3, 1, m, U2, d, p, C, A, B, o2, K, Unew, Utmp)
    nnz = int(np.count_nonzero(A))
    print(f"bitwise_same={bool(np.array_equal(o1, o2))} jacobian_nonzeros={nnz} of {A.size}")


if __name__ == "__main__":
    main()
