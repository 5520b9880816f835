"""Periodic gaits as a continuation problem (docs/models.md M5).

The periodicity equations G(z) = P(z) − z of a conservative model have one
redundant row: E(P(z)) = E(z) for every z, so the energy gradient ∇E is a left
null vector of G'(z) = J − I at every periodic orbit. :class:`GaitFamily`
hands G, G' (the finite-difference monodromy from the compiled engine) and ∇E
to :class:`RedundantSystem`, which projects the redundant direction out, and
adds what a gait branch needs: monitors (energy, speed, each state key), a
period-doubling test function det(J + I), and a point check that ends the
branch when the footfall sequence changes (a missed or extra event) or the
map fails (full leg compression, a fall), and for every pair of footfall
events the difference of their times, whose sign change marks a footfall
change (kind ``footfall_change``). The order of the events may change
along a branch (that is how 4-beat hopping turns into walking, or running into
grounded running), and a leg may gain or lose a whole lift-off/touch-down pair
(a flight phase that appears with zero length: walking turning into skipping);
any other change in the events ends the branch.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np

from gaitatlas.gaits.iterated import period_of
from gaitatlas.gaits.periodicity import ENERGY_STEP, energy_gradient
from gaitatlas.gaits.poincare import MapFailure, PoincareMap
from gaitatlas.hybrid.model import ParameterError
from gaitatlas.gaits.shooting import shooting_monodromy

from .problem import EvaluationFailure, TestFunction, period_doubling_test
from .redundant import RedundantSystem

# events that are bookkeeping, not footfalls
_IGNORED_EVENTS = ("arm_", "graze_")


@dataclass
class MapEvaluation:
    z: np.ndarray
    image: np.ndarray
    jac: np.ndarray | None
    time: float
    length: float
    events: tuple[tuple[float, str], ...]
    #: the number of events of each map (one entry; n for a gait of period n)
    events_per_map: tuple[int, ...] = ()


def footfall_signature(events, tol: float = 1e-7) -> tuple[str, ...]:
    """The map's touch-down/lift-off sequence; events within ``tol`` in time
    form one simultaneous group, written sorted and joined by '+'."""
    evs = [(t, n) for t, n in events if not n.startswith(_IGNORED_EVENTS)]
    out: list[str] = []
    i = 0
    while i < len(evs):
        j = i
        while j + 1 < len(evs) and evs[j + 1][0] - evs[i][0] <= tol:
            j += 1
        out.append("+".join(sorted(n for _, n in evs[i:j + 1])))
        i = j + 1
    return tuple(out)


def event_counts(signature) -> tuple[tuple[str, int], ...]:
    """How often each footfall event occurs in a signature. A branch keeps
    its events while their order may change (a flight phase that vanishes, two
    legs that stop landing together); a missed or an extra event ends it."""
    counts: dict[str, int] = {}
    for group in signature:
        for name in group.split("+"):
            counts[name] = counts.get(name, 0) + 1
    return tuple(sorted(counts.items()))


def same_events_up_to_phases(a, b) -> bool:
    """True if two event counts differ at most by whole lift-off/touch-down pairs of
    a leg: a flight or stance phase of that leg born or vanished with zero length
    (walking turning into skipping, a flight phase that vanishes), which leaves the
    map continuous. Any other difference is a missed or an extra event."""
    da, db = dict(a), dict(b)
    diff = {k: da.get(k, 0) - db.get(k, 0) for k in set(da) | set(db)}
    legs = {k.split("_", 1)[1] for k in diff if "_" in k}
    for leg in legs:
        if diff.get(f"liftoff_{leg}", 0) != diff.get(f"touchdown_{leg}", 0):
            return False
    return all(v == 0 for k, v in diff.items() if not k.startswith(("liftoff_", "touchdown_")))


#: how many evaluations with a monodromy a GaitFamily keeps (more than a
#: branch's points: ExploreOptions.max_points_per_branch)
JACOBIAN_CACHE = 1024

#: how a GaitFamily computes the monodromy
JACOBIANS = ("auto", "fd", "shooting", "exact")


class GaitFamily:
    """Evaluations of one pattern's map with a one-point cache.

    ``fd_step`` is the relative central-difference step of the monodromy;
    ``jacobian`` how it is computed: ``"fd"`` central differences of the
    event-driven map, ``"shooting"`` from the multiple-shooting equations of
    the events the map fires (:func:`gaitatlas.gaits.shooting.shooting_monodromy`:
    the derivative of one smooth piece of the map where events coincide or
    trade places, where central differences of the map mix two pieces),
    ``"exact"`` from the variational equations and saltation matrices
    (:func:`gaitatlas.gaits.monodromy.exact_jacobian`; the model must supply
    its Jacobians), ``"auto"`` central differences, and the exact monodromy
    where one of the differences' perturbed maps fails (the step straddles a
    footfall change past which the pattern's map fails: a fall, a broken
    footfall sequence; docs/models.md M17) and the model supplies its
    Jacobians. Exact everywhere is not better: where a branch lies on a kink
    of the map (hopping: both legs' lift-offs at one instant), the one-sided
    exact monodromy jumps between the kink's pieces from point to point and
    the continuation stalls, where the central differences' mean of the
    pieces follows the branch.
    """

    def __init__(self, pmap: PoincareMap, fd_step: float = 1e-6, jacobian: str = "fd"):
        if jacobian not in JACOBIANS:
            raise ValueError(f"jacobian={jacobian!r} must be one of {', '.join(JACOBIANS)}")
        self.pmap = pmap
        self.fd_step = fd_step
        self.jacobian = jacobian
        self._last: MapEvaluation | None = None
        # the evaluations with a monodromy, most recent last: the points of a
        # branch get theirs in the continuation and again in their records
        self._with_jac: OrderedDict[bytes, MapEvaluation] = OrderedDict()
        self.last_failure: str | None = None
        self.last_outcome = None  # the engine Outcome of the last failed map
        self.n_maps = 0
        self.n_exact = 0  # monodromies "auto" computed exactly

    def evaluate(self, z, need_jacobian: bool = False) -> MapEvaluation:
        z = np.asarray(z, float)
        last = self._last
        if last is not None and np.array_equal(last.z, z) and (last.jac is not None or not need_jacobian):
            return last
        key = z.tobytes()
        hit = self._with_jac.get(key)
        if hit is not None:
            self._with_jac.move_to_end(key)
            self._last = hit
            return hit
        jac = None
        # the map at z itself, evaluated last without its monodromy (Newton's
        # residual before its Jacobian): only the monodromy is new
        same = last if last is not None and last.jac is None and np.array_equal(last.z, z) else None
        try:
            if need_jacobian and period_of(self.pmap) > 1 and self.jacobian == "auto":
                jac = self._fd_or_exact(z)
                self.n_maps += (period_of(self.pmap) - 1) * (2 * z.size + 2)
            elif need_jacobian and period_of(self.pmap) > 1:
                # the product rule over the n maps (IteratedMap.jacobian)
                jac, _ = self.pmap.jacobian(z, self.fd_step, method=self.jacobian)
                self.n_maps += period_of(self.pmap) * (2 * z.size + 2)
            elif need_jacobian and self.jacobian == "shooting":
                jac = shooting_monodromy(self.pmap, z, rtol=self.pmap.rtol, atol=self.pmap.atol,
                                         fd_step=self.fd_step)
                self.n_maps += 2 * z.size + 2
            elif need_jacobian and self.jacobian == "exact":
                jac, _ = self.pmap.jacobian(z, method="exact")
                self.n_maps += 5
            elif need_jacobian and self.jacobian == "auto":
                jac = self._fd_or_exact(z)
            elif need_jacobian:
                jac, _ = self.pmap.jacobian(z, self.fd_step)
                self.n_maps += 2 * z.size + 2
            if same is not None:
                self._last = ev = MapEvaluation(same.z, same.image, jac, same.time, same.length, same.events,
                                                same.events_per_map)
                self._remember(key, ev)
                return ev
            r = self.pmap(z)
            self.n_maps += 1
        except MapFailure as exc:
            self.last_failure, self.last_outcome = exc.outcome.reason, exc.outcome
            raise EvaluationFailure(exc.outcome.reason) from None
        if not r.outcome.ok:
            self.last_failure, self.last_outcome = r.outcome.reason, r.outcome
            raise EvaluationFailure(r.outcome.reason)
        names = self.pmap.spec.event_names
        dnames = self.pmap.spec.discrete_names
        evs = []
        for i in range(r.n_events):
            name = names[int(self.pmap._ev_k[i])]
            leg = name[len("touchdown_"):]
            if name.startswith("touchdown_") and f"phase_{leg}" in dnames:
                if self.pmap._ev_z[i, dnames.index(f"phase_{leg}")] != 2.0:
                    name = f"graze_{leg}"  # touched without loading the leg
            evs.append((float(self.pmap._ev_t[i]), name))
        evs = tuple(evs)
        per_map = tuple(getattr(self.pmap, "stride_events", ())) or (len(evs),)
        self._last = MapEvaluation(z.copy(), r.z.copy(), jac, r.time, r.length, evs, per_map)
        self._remember(key, self._last)
        return self._last

    def _fd_or_exact(self, z) -> np.ndarray:
        """``"auto"``: the central-difference monodromy, or the exact one
        where a perturbed map fails (MapFailure if that fails too, or the
        model has no exact Jacobians: the differences' failure; an n-fold
        map's product of the n maps' differences falls back on any failure).
        Counted in ``n_exact``."""
        self.n_maps += 2 * z.size + 2
        try:
            return self.pmap.jacobian(z, self.fd_step)[0]
        except MapFailure as exc:
            if period_of(self.pmap) == 1 and "(at the perturbed " not in exc.outcome.reason:
                raise
            first = exc
        try:
            jac = self.pmap.jacobian(z, method="exact")[0]
        except (MapFailure, ParameterError, ImportError):   # (ImportError: no models/<name>/jacobians.py)
            raise first from None
        self.n_maps += 5
        self.n_exact += 1
        return jac

    def _remember(self, key: bytes, ev: MapEvaluation) -> None:
        if ev.jac is not None:
            self._with_jac[key] = ev
            if len(self._with_jac) > JACOBIAN_CACHE:
                self._with_jac.popitem(last=False)

    # -- the square system and its parts -------------------------------------
    def G(self, z):
        e = self.evaluate(z)
        return e.image - e.z

    def G_jacobian(self, z):
        e = self.evaluate(z, need_jacobian=True)
        return e.jac - np.eye(z.size)

    def energy(self, z) -> float:
        return self.pmap.energy(z)

    def energy_gradient(self, z, h: float = ENERGY_STEP):
        """∇E at z (:func:`gaitatlas.gaits.periodicity.energy_gradient`, step ``h``)."""
        return energy_gradient(self.pmap, z, step=h)

    def speed(self, z) -> float:
        """Mean forward speed over the (half) stride; nan where the map fails
        (monitors are also evaluated at points off the branch)."""
        try:
            e = self.evaluate(z)
        except EvaluationFailure:
            return float("nan")
        return e.length / e.time

    def monodromy(self, z) -> np.ndarray:
        return self.evaluate(z, need_jacobian=True).jac

    # -- where the map has a kink ---------------------------------------------
    def difference_step(self, zj: float) -> float:
        """The central-difference step of a coordinate with value zj (the
        engine's rule, PoincareMap.jacobian)."""
        return self.fd_step * max(1.0, abs(zj))

    def neighbours(self, z):
        """(j, sign, point) for the 2 n points a central difference of the
        map at z evaluates: z ± h_j e_j."""
        z = np.asarray(z, float)
        for j in range(z.size):
            for sign in (1.0, -1.0):
                x = z.copy()
                x[j] += sign * self.difference_step(z[j])
                yield j, sign, x

    def _image_and_order(self, z) -> tuple[np.ndarray, tuple[str, ...]]:
        e = self.evaluate(z)
        return e.image, tuple(n for _, n in e.events if not n.startswith("arm_"))

    def kink_orders(self, z) -> set[tuple[str, ...]]:
        """The event orders of the maps one difference step away from z in
        each coordinate. More than one: z lies where two events trade
        places (e.g. both legs' lift-offs on a split in-place orbit), the
        map is only piecewise smooth there and a central difference mixes
        its pieces."""
        return {self._image_and_order(x)[1] for _, _, x in self.neighbours(z)}

    def side_monodromy(self, z, order: tuple[str, ...]) -> np.ndarray:
        """The monodromy of the piece of the map whose events come in
        ``order``: a column whose central difference straddles two orders
        is replaced by the second-order one-sided difference
        (−3 P(z) + 4 P(z + h) − P(z + 2h)) / 2h towards ``order``."""
        z = np.asarray(z, float)
        m = z.size
        f0 = self._image_and_order(z)[0]
        J = np.zeros((m, m))
        for j in range(m):
            h = self.difference_step(z[j])
            e = np.zeros(m)
            e[j] = h
            fp, op = self._image_and_order(z + e)
            fm, om = self._image_and_order(z - e)
            if op == om:
                J[:, j] = (fp - fm) / (2 * h)
                continue
            sign = -1.0 if op != order and om == order else 1.0
            f1 = fp if sign > 0 else fm
            f2 = self._image_and_order(z + 2 * sign * e)[0]
            J[:, j] = sign * (-3.0 * f0 + 4.0 * f1 - f2) / (2 * h)
        return J

    def signature(self, z) -> tuple[str, ...]:
        """Footfall sequence of the map at z. For double-stance sections the
        other leg may still be in the air, about to land, at the terminal
        touch-down (the section places it, docs/models.md B7; the pattern's
        ``lands_at_section``): it is counted as landing with the terminal group."""
        e = self.evaluate(z)
        pat = self.pmap.pattern
        evs = []
        start = 0
        for count in e.events_per_map or (len(e.events),):   # each map of a gait of period n
            part = list(e.events[start:start + count])
            start += count
            other = pat.lands_at_section
            if other is not None and part:
                last_other = [n for _, n in part if n.endswith("_" + other) and not n.startswith("arm_")]
                if last_other and last_other[-1] == f"liftoff_{other}":
                    part.append((part[-1][0], f"touchdown_{other}"))
            evs += part
        return footfall_signature(evs)

    def event_times(self, z) -> dict[str, float]:
        """The time of each footfall event of the map at z, keyed
        ``name#k`` for the k-th occurrence of event ``name`` (bookkeeping
        events — arming, grazes — left out)."""
        counts: dict[str, int] = {}
        out: dict[str, float] = {}
        for t, n in self.evaluate(z).events:
            if n.startswith(_IGNORED_EVENTS):
                continue
            counts[n] = counts.get(n, 0) + 1
            out[f"{n}#{counts[n]}"] = t
        return out

    def footfall_change_tests(self, z0, tie_tol: float = 1e-6) -> dict[str, TestFunction]:
        """Test functions of footfall changes, one per pair of footfall events
        (a, b) of the map at ``z0`` with a firing no later than b: the gap
        t_b − t_a, whose sign change is a footfall change (kind
        ``footfall_change``, named ``footfall_change a b``).

        The gap is nan while |t_b − t_a| ≤ ``tie_tol`` (events that coincide,
        such as both legs landing together on hopping, have no sign until
        they part) and where only one of the two occurs; where a lift-off and
        the next touch-down of the same leg both no longer occur, the phase
        between them has vanished (a flight or a swing of zero length) and
        the value is −0.0 … −1e-300, so the vanishing is a sign change too.
        """
        try:
            t0 = self.event_times(z0)
        except EvaluationFailure:
            return {}
        order = sorted(t0, key=t0.get)
        tests = {}
        for i, a in enumerate(order):
            for b in order[i + 1:]:
                leg_a, leg_b = a.split("#")[0].split("_", 1)[-1], b.split("#")[0].split("_", 1)[-1]
                phase = leg_a == leg_b and a.split("_", 1)[0] != b.split("_", 1)[0]

                def gap(z, a=a, b=b, phase=phase):
                    try:
                        t = self.event_times(z)
                    except EvaluationFailure:
                        return float("nan")
                    if a in t and b in t:
                        d = t[b] - t[a]
                        return d if abs(d) > tie_tol else float("nan")
                    if phase and a not in t and b not in t:
                        return -1e-300
                    return float("nan")

                tests[f"footfall_change {a} {b}"] = TestFunction(gap, kind="footfall_change")
        return tests

    def problem(self, z0, *, reference_signature=None, extra_monitors=None) -> RedundantSystem:
        """The :class:`RedundantSystem` of this family starting near ``z0``.

        With ``reference_signature`` the branch ends where the footfall
        sequence differs from it.
        """
        keys = self.pmap.keys
        monitors = {"energy": self.energy, "speed": self.speed}
        monitors.update({k: i for i, k in enumerate(keys)})
        monitors.update(extra_monitors or {})

        ref_counts = None if reference_signature is None else event_counts(reference_signature)

        def check(z):
            if reference_signature is None:
                return None
            try:
                sig = self.signature(z)
            except EvaluationFailure as exc:
                return str(exc)
            if not same_events_up_to_phases(event_counts(sig), ref_counts):
                return ("footfall sequence broken (a missed or extra event): "
                        + " ".join(reference_signature) + " -> " + " ".join(sig))
            return None

        tests = {"period_doubling": period_doubling_test(self.monodromy)}
        if reference_signature is not None:
            tests.update(self.footfall_change_tests(z0))
        return RedundantSystem(
            self.G, z0, jacobian=self.G_jacobian, left_null=self.energy_gradient,
            monitors=monitors, test_functions=tests, point_check=check,
        )


class GaitParameterFamily:
    """The gait families of one pattern's map at every value of one model
    parameter, as a :class:`~gaitatlas.continuation.codim2.ParameterFamily`
    (``.family``) for the two-parameter continuation of folds, branch points
    and period doublings in (energy, parameter) (docs/models.md M11).

    ``param`` names a model parameter (or a parameter group of the gait
    layer, all members set to the value); the continuation variable is
    ``q`` with the model's value ``to_model(q)`` (default the identity; e.g.
    ``lambda q: 1 / q`` to continue in 1/J), and records give the model's
    value under ``param``. ``u = z`` are the section coordinates; the
    equations are ``Q^T (P(z; q) - z)`` with ``Q`` an orthonormal basis of the
    complement of the energy gradient (the redundant periodicity equation,
    :class:`RedundantSystem`), re-chosen at an accepted point when the
    gradient has turned (``|grad E . n0| < rechoose_below``) with the
    orientation kept. The monodromy is that of :class:`GaitFamily`
    (``jacobian`` "fd" with relative step ``fd_step``, "shooting" or
    "exact"); ∂P/∂q by central differences of relative step ``fd_step``.
    With ``reference_signature`` a curve ends where the footfall events
    differ from it (as a one-parameter gait branch does).
    """

    def __init__(self, pmap: PoincareMap, param: str, *, to_model=None, name: str | None = None,
                 fd_step: float = 1e-6, jacobian: str = "fd", g_step: float = 1e-4,
                 reference_signature=None, rechoose_below: float = 0.7):
        from gaitatlas.gaits.periodicity import free_unknowns

        from .codim2 import ParameterFamily
        from .redundant import _complement

        self.pmap = pmap
        self.param = param
        unk = free_unknowns(pmap, None, (param,))
        self.group = unk.param_groups[0] if unk.params else np.array([pmap.spec.parameter_names.index(param)])
        self.to_model = to_model if to_model is not None else (lambda q: q)
        self.fd_step = fd_step
        self.jacobian = jacobian
        self.rechoose_below = rechoose_below
        self._fams: dict[float, GaitFamily] = {}
        self._complement = _complement
        self.Q = None
        self._normal = None
        ref_counts = None if reference_signature is None else event_counts(reference_signature)
        self.reference_signature = reference_signature
        self._ref_counts = ref_counts
        self.family = ParameterFamily(
            self._F, energy=self._energy, jacobian=self._jacobians, state_jacobian=self._state_jacobian,
            energy_gradient=self._energy_gradient,
            map_jacobian=self._monodromy, state=lambda z, q: self.pmap.as_dict(z),
            params_of=lambda q: {param: float(self.to_model(q))}, point_check=self._check,
            update=self._update, param=name or param, fd_step=fd_step, g_step=g_step,
        )

    # -- the map at q ----------------------------------------------------------
    def at(self, q) -> GaitFamily:
        """The :class:`GaitFamily` of the map at parameter value q (cached)."""
        q = float(q)
        fam = self._fams.get(q)
        if fam is None:
            p = self.pmap.p.copy()
            try:
                p[self.group] = float(self.to_model(q))
                pm = self.pmap.with_params(self.pmap.spec.params_dict(p))
            except (ValueError, ZeroDivisionError) as exc:
                raise EvaluationFailure(f"{self.param} = {self.to_model(q)!r}: {exc}") from None
            fam = GaitFamily(pm, self.fd_step, self.jacobian)
            if len(self._fams) > 64:
                self._fams.clear()
            self._fams[q] = fam
        return fam

    def _projection(self, z, q):
        if self.Q is None:
            g = self.at(q).energy_gradient(z)
            n = g / np.linalg.norm(g)
            self.Q, self._normal = self._complement(n), n
        return self.Q

    def _F(self, z, q):
        return self._projection(z, q).T @ self.at(q).G(z)

    def _jacobians(self, z, q):
        Q = self._projection(z, q)
        Fu = Q.T @ self.at(q).G_jacobian(z)
        h = self.fd_step * max(1.0, abs(float(q)))
        Fp = Q.T @ (self.at(q + h).evaluate(z).image - self.at(q - h).evaluate(z).image) / (2 * h)
        return Fu, Fp

    def _state_jacobian(self, z, q):
        return self._projection(z, q).T @ self.at(q).G_jacobian(z)

    def _energy(self, z, q):
        return self.at(q).energy(z)

    def _energy_gradient(self, z, q):
        return self.at(q).energy_gradient(z)

    def _monodromy(self, z, q):
        return self.at(q).monodromy(z)

    def _check(self, z, q):
        if self._ref_counts is None:
            return None
        try:
            sig = self.at(q).signature(z)
        except EvaluationFailure as exc:
            return str(exc)
        if not same_events_up_to_phases(event_counts(sig), self._ref_counts):
            return ("footfall sequence broken (a missed or extra event): "
                    + " ".join(self.reference_signature) + " -> " + " ".join(sig))
        return None

    def _update(self, z, q) -> bool:
        from .redundant import _polar

        g = self.at(q).energy_gradient(z)
        n = g / np.linalg.norm(g)
        if self.Q is None or abs(float(n @ self._normal)) >= self.rechoose_below:
            return False
        B = self._complement(n)
        P = B @ _polar(B.T @ self.Q)
        if np.sign(np.linalg.det(P.T @ B)) != np.sign(np.linalg.det(self.Q.T @ B)):
            P[:, 0] = -P[:, 0]
        self.Q, self._normal = P, n
        return True


def gait_critical_points(pmap: PoincareMap, param: str, z0, *, q0: float | None = None, to_model=None,
                         name: str | None = None, param_range: tuple[float, float],
                         energy_range: tuple[float, float], kinds=("fold", "branch_point", "period_doubling"),
                         skip=None, one_parameter_options=None,
                         options=None, fd_step: float = 1e-6, jacobian: str = "fd", beta_tol: float = 1e-5,
                         both_directions: bool = True):
    """The codimension-two points of the gait branch through ``z0``: the
    branch is followed at the map's parameters (a :class:`GaitFamily`
    one-parameter continuation, energies in ``energy_range``) and each of its
    folds in energy, branch points and period doublings (``kinds``) is
    followed in (energy, q) within ``param_range`` of q
    (:class:`GaitParameterFamily`,
    :func:`gaitatlas.continuation.codim2.follow_special_point`) unless
    ``skip(kind, energy)`` is true (e.g. a point on a curve already followed).

    ``q0`` is the start value of q (default: the map's value of ``param``,
    for ``to_model`` None). Returns ``(records, curves)``: the merged
    records (:func:`~gaitatlas.continuation.codim2.merge_records`, ready for
    :func:`~gaitatlas.continuation.codim2.write_critical`) and one
    :class:`~gaitatlas.continuation.codim2.Codim2Curve` per followed point
    (its ``start`` attribute: kind and energy of the one-parameter point).
    A curve whose start cannot be corrected is left out (``curves`` then
    lacks it; its reason is in the ``failed`` list of the third value).
    """
    from .codim2 import follow_special_point, merge_records
    from .driver import continuation
    from .options import ContinuationOptions
    from .palc import Palc
    from .problem import ContinuationError

    if q0 is None:
        if to_model is not None:
            raise ValueError("q0 is needed with to_model")
        q0 = float(pmap.params[param])
    fam = GaitFamily(pmap, fd_step, jacobian)
    z0 = np.asarray(z0, float)
    sig = fam.signature(z0)
    one = one_parameter_options or ContinuationOptions(
        ds=0.02, ds_max=0.05, newton_tol=5e-10, newton_max_iter=15, detect_folds=("energy",),
        limits={"energy": tuple(energy_range)})
    branch = continuation(fam.problem(z0, reference_signature=sig), Palc(), one)
    label = name or param
    opts = options or ContinuationOptions(
        ds=0.02, ds_max=0.2, newton_tol=1e-9, newton_max_iter=12, detect_folds=(label,),
        detect_branch_points=False, limits={label: tuple(param_range), "energy": tuple(energy_range)},
        max_points=300)
    records, curves, failed = [], [], []
    for sp in branch.special_points:
        if sp.kind not in kinds or (sp.kind == "fold" and sp.name != "energy"):
            continue
        e = sp.monitors["energy"]
        if skip is not None and skip(sp.kind, e):
            continue
        gp = GaitParameterFamily(pmap, param, to_model=to_model, name=name, fd_step=fd_step, jacobian=jacobian,
                                 reference_signature=sig)
        try:
            curve = follow_special_point(gp.family, sp, q0, options=opts, both_directions=both_directions,
                                         beta_tol=beta_tol)
        except ContinuationError as exc:
            failed.append((sp.kind, e, str(exc)))
            continue
        curve.start = (sp.kind, e)
        curves.append(curve)
        records += curve.records
    return merge_records(records), curves, failed
