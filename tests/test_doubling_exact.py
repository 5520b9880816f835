"""Period doublings checked with the exact monodromy (docs/models.md M43).

The finite-difference monodromy reads a multiplier −1 that the map does not
have near full compression (J's entries 10³–10⁴) and at the kinks of gaits
with legs in step (two events at one instant). Each case is judged by the
map itself, no monodromy in it: the difference quotient
|P(u + a v) − u + a v| / a along the differences' −1 eigenvector v, which
vanishes with a where v is one (a genuine doubling) and stays where it is not.
The states are the default biped atlas's (session 17, main 8b6751f:
bifurcations F21, F23, F26 on running in place, F113 on B9, F204 on B51, F161
on B39, F309 on B79).
"""

from __future__ import annotations

import numpy as np
import pytest

from gaitatlas.explorer import ExploreOptions
from gaitatlas.explorer.doubling import check_doubling, distance_to_minus_one, exact_family
from gaitatlas.explorer.driver import BranchComputer
from gaitatlas.explorer.inplace import check_crossing, exact_monodromy
from gaitatlas.explorer.options import ACCURATE_FD_STEP, PERIOD_DOUBLING_TOL
from gaitatlas.gaits.scan import in_place_state

RUNNING, HOPPING, IN_STEP = "symmetric-single-stance", "asymmetric-double-stance", "symmetric-double-stance"
SPACING = 4.24 / 300   # the in-place scan's grid spacing (as in test_inplace_crossings)
#: ẏ0 of the in-place −1 crossings the scan locates on running in place
GENUINE, OFF, NEAR_COMPRESSION = -3.7005851931073277, -3.958691406838531, -4.21816702006021
#: located doublings of continued branches (xd, yd, alpha_l, alpha_r)
STATES = {
    # F113 (B9, E 14.4093): a genuine one
    "kept": (RUNNING, {"xd": 5.183545182918674, "yd": -1.0637361553360603, "alpha_r": 1.1494977581311658,
                       "alpha_l": 0.4619017833803116, "alphad_l": -2.6192203530254305}),
    # F204 (B51, E 7.98797): the exact monodromy's −1 is 0.0038 along the branch
    "off": (HOPPING, {"xd": 1.2409383367492653e-13, "yd": -3.757198518672663, "alpha_l": -0.3771867168942727,
                      "alpha_r": 0.37718671689287475}),
    # F161 (B39, E 20.0782): J's entries 1.9e3, the exact multipliers −646, −1.080, 0.0017, 1
    "compressed": (HOPPING, {"xd": 5.917616410289018, "yd": -2.1074444211129557, "alpha_l": 1.2149290558045525,
                             "alpha_r": 1.214929055807316}),
    # F309 (B79, E 17.7308): legs in step (both lift off, both touch down at one instant)
    "kink": (IN_STEP, {"xd": -7.0533589011582365e-12, "yd": -5.784890426243632, "alpha_l": -0.05849097447281423,
                       "alpha_r": 0.058490974472635134}),
}


@pytest.fixture(scope="module")
def computer():
    return BranchComputer("biped", None, ExploreOptions())


def _energy(pmap):
    return lambda v: pmap.energy(pmap.vector({"yd": v}))


def _minus_one_vector(J):
    """The real unit eigenvector of J's multiplier nearest −1."""
    mu, W = np.linalg.eig(J)
    k = int(np.argmin(np.abs(mu + 1.0)))
    w = np.real(W[:, k])
    return w / np.linalg.norm(w), mu[k]


def _quotients(pmap, u, v, steps=(1e-3, 1e-4, 1e-5, 1e-6)):
    """|P(u + a v) − u + a v| / a for each step a: the map's own −1 test along v."""
    return [float(np.linalg.norm(pmap.image(u + a * v) - u + a * v)) / a for a in steps]


def _branch(computer, name):
    pattern, state = STATES[name]
    efam = exact_family(computer, pattern)
    u = efam.pmap.vector(state)
    # the branch's tangent: the null vector of the periodicity system's Jacobian
    t = np.linalg.svd(efam.problem(u).full_jacobian(u))[2][-1]
    return efam, u, t


def test_in_place_minus_one_near_compression_is_the_differences(computer):
    pmap = computer.accurate_map(RUNNING)
    u = in_place_state(pmap, NEAR_COMPRESSION)
    J_fd = pmap.jacobian(u, ACCURATE_FD_STEP)[0]
    v, mu_fd = _minus_one_vector(J_fd)
    assert abs(mu_fd + 1.0) < 1e-6                 # what the scan reads
    q = _quotients(pmap, u, v)
    assert min(q) > 0.9 and max(q) < 1.0           # 0.96 at every step: v is no −1 eigenvector
    J_ex = exact_monodromy(pmap, u)
    assert np.linalg.norm(J_ex @ v + v) == pytest.approx(q[2], rel=1e-3)
    assert distance_to_minus_one(J_ex) > 0.9       # its multipliers 0, 6e-5, 0.954, 1, 1.3e4
    cc = check_crossing(pmap, "yd", NEAR_COMPRESSION, SPACING, _energy(pmap), multiplier=-1)
    assert cc.kind == "nonsmooth" and "9.89647" in cc.detail["not_a_branch_point"]
    assert "−1 crossing" in cc.detail["not_a_branch_point"]


def test_in_place_minus_one_kept_and_relocated(computer):
    pmap = computer.accurate_map(RUNNING)
    cc = check_crossing(pmap, "yd", GENUINE, SPACING, _energy(pmap), multiplier=-1)
    assert cc.kind == "branch_point" and cc.key_value == GENUINE and not cc.detail
    assert cc.sigma2 <= PERIOD_DOUBLING_TOL
    # the exact monodromy's multiplier −0.999856 at the scan's crossing (the map's quotient along
    # the differences' eigenvector 1.2e-5 at every step): relocated by 3.5e-6 in ẏ0
    cc = check_crossing(pmap, "yd", OFF, SPACING, _energy(pmap), multiplier=-1)
    assert cc.kind == "branch_point" and "relocated" in cc.detail and cc.sigma2 < 1e-9
    assert 1e-6 < abs(cc.key_value - OFF) < 1e-5
    u0 = in_place_state(pmap, OFF)
    q_old = _quotients(pmap, u0, _minus_one_vector(pmap.jacobian(u0, ACCURATE_FD_STEP)[0])[0], (1e-4, 1e-6))
    assert min(q_old) > 5e-6
    # where the map's own quotient along the new eigenvector vanishes (first order in a)
    u = in_place_state(pmap, cc.key_value)
    w = cc.eigenvector
    assert np.linalg.norm(cc.J @ w + w) < 1e-8
    q = _quotients(pmap, u, w, (1e-3, 1e-5))
    assert q[1] < 1e-3 and q[1] < q[0] / 10


def test_branch_doubling_near_compression_and_at_a_kink_is_nonsmooth(computer):
    for name, lo, hi in (("compressed", 0.2, 0.3), ("kink", 5.0, 12.0)):
        efam, u, t = _branch(computer, name)
        pmap = efam.pmap
        J_fd = pmap.jacobian(u, ACCURATE_FD_STEP)[0]
        v, mu_fd = _minus_one_vector(J_fd)
        assert abs(mu_fd + 1.0) < 1e-4, name                 # the differences' doubling
        q = _quotients(pmap, u, v, (1e-5, 1e-6, 1e-7))
        assert all(lo < x < hi for x in q), (name, q)        # the map has none there
        chk = check_doubling(efam, u, t)
        assert chk.kind == "nonsmooth" and "not_a_branch_point" in chk.detail, name
        assert distance_to_minus_one(chk.J) > 0.05, name


def test_branch_doubling_kept_and_relocated(computer):
    efam, u, t = _branch(computer, "kept")
    chk = check_doubling(efam, u, t)
    assert chk.kind == "period_doubling" and chk.J is None and not chk.detail
    efam, u, t = _branch(computer, "off")
    chk = check_doubling(efam, u, t)
    assert chk.kind == "period_doubling" and "relocated" in chk.detail
    assert chk.detail["relocated"]["from_energy"] == pytest.approx(7.98797, abs=1e-5)
    assert 1e-3 < np.linalg.norm(chk.u - u) < 1e-2
    assert distance_to_minus_one(chk.J) < 1e-8
    assert float(np.max(np.abs(efam.G(chk.u)))) < 1e-9
    # the map's quotient along the −1 eigenvector there vanishes like a (at the located point: 0.019)
    q_new = _quotients(efam.pmap, chk.u, chk.direction, (1e-4, 1e-6))
    v_old, _ = _minus_one_vector(efam.pmap.jacobian(u, ACCURATE_FD_STEP)[0])
    q_old = _quotients(efam.pmap, u, v_old, (1e-6,))
    assert q_new[1] < 1e-4 and q_new[1] < q_new[0] and q_old[0] > 0.01


def test_the_in_place_scan_stores_them_so(tmp_path):
    # running in place up to E 10 (its in-place branch only): the doubling at E 9.8965 is
    # stored as nonsmooth, the one at E 8.8356 relocated, the one at E 7.8472 as before
    from gaitatlas.atlas import Atlas
    from gaitatlas.explorer import explore

    path = tmp_path / "running.sqlite"
    explore(path, "biped", options=ExploreOptions(patterns=(RUNNING,), energy_max=10.0, max_branches=1,
                                                  scheduled=False)).close()
    with Atlas.open(path) as a:
        bifs = [b for b in a.bifurcations() if b["kind"] in ("period_doubling", "nonsmooth")]
    at = {round(b["energy"], 3): b for b in bifs}
    assert at[9.896]["kind"] == "nonsmooth" and "M43" in at[9.896]["detail"]["not_a_branch_point"]
    assert at[8.836]["kind"] == "period_doubling" and "relocated" in at[8.836]["detail"]
    assert at[7.847]["kind"] == "period_doubling" and not at[7.847]["detail"]
    assert sum(b["kind"] == "period_doubling" for b in bifs) == 12
