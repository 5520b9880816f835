"""Where walking's loading-limit end stops being walking's end, located by a well-conditioned quantity
(docs/results/omega-swing/README.md, "Walking's margin end").

Along walking's loading-limit curve in (E, omega_swing) (``timed_ends.py``'s ``walking-end``: the
lift-off's rate held at 1e-7, with the exact shooting Jacobians), the section leg lands with its
length at rest and (to 1e-7) not changing; what decides whether the landing loads the leg is the
sign of ``a``, the second time derivative of that leg's lift-off function right after the landing
(a < 0: the leg compresses; a > 0: it lengthens at once, the landing is refused). By the half
stride's time reversal, ``a`` is also the second derivative of the lift-off's function at the
lift-off, which is the derivative of the held rate in the lift-off time: at a = 0 the augmented
system is singular, so its points near there are ill-conditioned (the finite-difference and
exact Jacobians land on different points: in session 13 a point located at ω 4.79 gave
a = -1.18e-3 with one and -0.68e-3 with the other, for the same E to 1e-9). So ``a`` is computed on curve points away
from the singular point, on both sides (ω in [4.60, 4.79] and [4.83, 5.00]), from the
lift-off function in the fixed contact configuration (``gaitatlas.gaits.timed_pairs.GuardProbe``,
one shooting pass per time), by a second difference Richardson-extrapolated from steps 1e-3 and
5e-4 (√(l0/g)); a straight line through each side gives its root, and the two roots are compared.

Writes DIR/margin-end.json (default: this folder)::

    python docs/results/omega-swing/margin_end.py [DIR] [--jacobian fd]

``--jacobian fd`` follows the curve with the replayed-difference Jacobians instead (as
``timed_ends.py`` did until session 13), for comparison, and writes nothing: above ω ≈ 4.82 that curve is
another one, on which the landing's margin is no longer the held rate.
"""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).parent))

import timed_ends as te  # noqa: E402

from gaitatlas.gaits.timed_critical import TimedCondition, event_margin, follow_timed_condition  # noqa: E402
from gaitatlas.jsonsafe import json_safe  # noqa: E402

BELOW, ABOVE = te.BELOW, te.ABOVE


landing_acceleration = te.landing_acceleration


def main(out: Path) -> dict:
    t0 = time.time()
    rate = TimedCondition("rate", (0,), te.OFFSET)
    cur = follow_timed_condition(te.walking(3.5, te.WALK_END), "omega_swing", rate, np.array(te.WALK_END),
                                 param_range=(3.5, 5.05), energy_range=te.ENERGY, ds=0.02, ds_max=0.05,
                                 max_points=150)
    rows = []
    for U in cur.points:
        w, u = float(U[-1]), U[:-1]
        side = "below" if BELOW[0] <= w <= BELOW[1] else "above" if ABOVE[0] <= w <= ABOVE[1] else None
        st = te.walking(w, u)
        if side is None or st.speed(u) <= 0:
            continue
        a, est = landing_acceleration(st, u)
        rows.append({"omega_swing": w, "side": side, "energy": st.energy(u), "speed": st.speed(u), "a": a,
                     "a_h1e-3": est[1e-3], "a_h5e-4": est[5e-4], "landing_margin": event_margin(st, u, 1),
                     "residual": float(np.max(np.abs(st.residual(u)))), "verdict": st.check(u).reason})
    roots = {}
    if len(rows) >= 4:
        w, a = np.array([(r["omega_swing"], r["a"]) for r in rows]).T
        for deg in (2, 3):
            p = np.polyfit(w, a, deg)
            rts = [float(x.real) for x in np.roots(p) if abs(x.imag) < 1e-12 and BELOW[1] < x.real < ABOVE[0]]
            roots[f"both sides, degree {deg}"] = {"root": rts[0] if len(rts) == 1 else None, "points": len(rows),
                                                  "max_deviation": float(np.max(np.abs(np.polyval(p, w) - a))),
                                                  "slope": float(np.polyval(np.polyder(p), rts[0])) if len(rts) == 1
                                                  else None}
    for side in ("below", "above"):
        pts = [(r["omega_swing"], r["a"]) for r in rows if r["side"] == side]
        if len(pts) >= 2:
            w, a = np.array(pts).T
            slope, icept = np.polyfit(w, a, 1)
            roots[side] = {"root": float(-icept / slope), "slope": float(slope), "points": len(pts),
                           "max_deviation": float(np.max(np.abs(a - (slope * w + icept))))}
    result = {"rows": rows, "roots": roots, "seconds": time.time() - t0}
    out.mkdir(parents=True, exist_ok=True)
    (out / "margin-end.json").write_text(json.dumps(json_safe(result), indent=1, sort_keys=True) + "\n")
    return result


if __name__ == "__main__":
    args = [a for a in sys.argv[1:] if a not in ("--jacobian", "fd")]
    fd = "--jacobian" in sys.argv[1:]
    if fd:
        from gaitatlas.gaits import shooting

        shooting.DEFAULT_JACOBIAN = "fd"
        import tempfile

        args = [tempfile.mkdtemp()]
    res = main(Path(args[0]) if args else Path(__file__).parent)
    for r in res["rows"]:
        print(f"{r['side']:5s} omega {r['omega_swing']:.5f} E {r['energy']:.9f} v {r['speed']:.5f} "
              f"a {r['a']:+.4e} margin {r['landing_margin']:+.1e} residual {r['residual']:.0e} | {r['verdict'][:60]}")
    for side, r in res["roots"].items():
        if r["root"] is None:
            print(f"a = 0 from {side}: no single root between the sides")
            continue
        print(f"a = 0 from {side if side.startswith('both') else 'the ' + side + ' side'}: omega {r['root']:.5f} (slope {r['slope']:.4f}, {r['points']} points, "
              f"largest deviation from the line {r['max_deviation']:.1e})")
    print(f"{res['seconds']:.0f} s")
