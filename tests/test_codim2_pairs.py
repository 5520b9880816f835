"""The leg-pairs model's J study (issue: trunk inertia): bifurcations of
pronking in place followed in (E, 1/J) by the two-parameter continuation,
checked against one-parameter continuations at fixed J, against the J = inf
values (docs/models.md S6) and against each other (a codimension-two point
found on both curves through it)."""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.continuation import ContinuationOptions, Palc, continuation
from gaitatlas.continuation.codim2 import follow_special_point
from gaitatlas.continuation.gaits import GaitFamily, GaitParameterFamily
from gaitatlas.gaits import PoincareMap

pytestmark = pytest.mark.slow


def _family(J):
    return GaitFamily(PoincareMap("quadruped_pairs", "pronking", {"J": J}, rtol=1e-12, atol=1e-12), 1e-6)


def _specials(fam, z0, e_lo, e_hi, kind):
    """The special points of ``kind`` of the branch through z0 with energies in (e_lo, e_hi)."""
    sig = fam.signature(z0)
    out = []
    for ds in (0.01, -0.01):
        br = continuation(fam.problem(z0, reference_signature=sig), Palc(), ContinuationOptions(
            ds=ds, ds_max=0.03, newton_tol=5e-10, newton_max_iter=15, detect_folds=False,
            detect_branch_points=kind == "branch_point", detect_events=kind == "period_doubling",
            limits={"energy": (e_lo, e_hi)}))
        out += [sp for sp in br.special(kind) if e_lo < sp.monitors["energy"] < e_hi]
    return out


def _opts(q_lo, q_hi):
    return ContinuationOptions(ds=0.02, ds_max=0.2, newton_tol=1e-9, newton_max_iter=12, detect_folds=("1/J",),
                               detect_branch_points=False, limits={"1/J": (q_lo, q_hi)})


def _curve(J0, kind, energy, q_lo, q_hi, beta_tol=1e-5):
    fam = _family(J0)
    z0 = fam.pmap.vector({"y": energy})
    (sp,) = [s for s in _specials(fam, z0, energy - 0.05, energy + 0.05, kind)
             if abs(s.monitors["energy"] - energy) < 1e-3]
    gp = GaitParameterFamily(fam.pmap, "J", to_model=lambda q: 1.0 / q, name="1/J",
                             reference_signature=fam.signature(z0))
    return sp, follow_special_point(gp.family, sp, 1.0 / J0, options=_opts(q_lo, q_hi), beta_tol=beta_tol)


def test_pronking_forward_branch_point_does_not_depend_on_J():
    """Pronking in place does not pitch (its torques cancel, S6): its branch
    point to forward pronking stays at the J = inf value y0 = 1.614433 (the
    scan of S6) for J from 1000 to 1, and the pitch block's period doubling
    crosses it once on the way (J = 3.2497, a pinned number); a
    one-parameter continuation at J = 2 finds it at the curve's energy."""
    sp, curve = _curve(1000.0, "branch_point", 1.614433, 1e-3, 1.0)
    assert curve.params.min() == pytest.approx(1e-3, rel=1e-9) and curve.params.max() == pytest.approx(1.0, abs=1e-9)
    assert np.max(np.abs(curve.energy - 1.614433)) < 1e-5
    assert np.ptp(curve.energy) < 1e-7
    assert np.max(np.abs(curve.beta)) < 1e-8
    (meet,) = [r for r in curve.records if r["kind"] == "branch_point_period_doubling"]
    assert meet["params"]["J"] == pytest.approx(3.2497, abs=1e-3)   # regression pin (measured)
    fam2 = _family(2.0)
    (sp2,) = _specials(fam2, fam2.pmap.vector({"y": 1.6}), 1.55, 1.65, "branch_point")
    i = int(np.argmin(np.abs(curve.params - 0.5)))
    assert abs(sp2.monitors["energy"] - curve.energy[i]) < 1e-6


def test_pitch_period_doubling_curve_against_one_parameter_runs_and_the_branch_point_curve():
    """The pitch block's multiplier -1 on pronking in place (E 1.50635 at
    J = 3) followed in 1/J: at two J along the curve a one-parameter run finds
    the period doubling at the curve's energy, and where the curve crosses
    E = 1.614433 (the forward branch point) it does so at the J that the
    branch-point curve found (1e-6)."""
    sp, curve = _curve(3.0, "period_doubling", 1.5064, 1 / 3.6, 1 / 2.6)
    assert sp.monitors["energy"] == pytest.approx(1.506351, abs=1e-5)
    J = 1.0 / curve.params
    assert J.min() == pytest.approx(2.6, abs=1e-8) and J.max() == pytest.approx(3.6, abs=1e-8)
    for i in (len(J) // 4, (3 * len(J)) // 4):
        fam = _family(float(J[i]))
        pds = _specials(fam, fam.pmap.vector({"y": curve.energy[i]}), curve.energy[i] - 0.05,
                        curve.energy[i] + 0.05, "period_doubling")
        assert min(abs(p.monitors["energy"] - curve.energy[i]) for p in pds) < 1e-6
    meets = [r for r in curve.records if r["kind"] == "branch_point_period_doubling"
             and abs(r["energy"] - 1.614433) < 1e-5]
    assert len(meets) == 1
    _, bp_curve = _curve(1000.0, "branch_point", 1.614433, 1e-3, 1.0)
    (other,) = [r for r in bp_curve.records if r["kind"] == "branch_point_period_doubling"]
    assert abs(meets[0]["params"]["J"] - other["params"]["J"]) < 1e-6
