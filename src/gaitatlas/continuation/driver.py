"""`continuation(problem, algorithm, options)`: the branch-tracing loop.

The algorithm (e.g. `Palc`) decides how a step is predicted, corrected and
sized; this module decides what happens with accepted points: point checks,
limits, closed loops, detection and location of special points, termination.
"""

from __future__ import annotations

import math
from typing import Optional, Union

import numpy as np

from .branch import Branch, Seed, SpecialPoint, StopReason
from .corrector import NewtonFailure, newton_correct, null_space, unit_tangent
from .detection import PointState, build_tests, evaluate_tests, locate_zero, sign_changed
from .options import ContinuationOptions
from .palc import Palc
from .problem import ContinuationError, ContinuationProblem, ContinuationStop, EvaluationFailure, component_name

StartSpec = Union[Seed, tuple, None]


def continuation(
    problem: ContinuationProblem,
    algorithm: Optional[Palc] = None,
    options: Optional[ContinuationOptions] = None,
    *,
    start: StartSpec = None,
) -> Branch:
    """Trace the solution curve of ``problem`` and return a `Branch`.

    Parameters
    ----------
    problem:
        A `ContinuationProblem` (or `RedundantSystem`).
    algorithm:
        Default ``Palc()``.
    options:
        Default ``ContinuationOptions()``.
    start:
        ``None`` to start from ``problem.u0``; the start tangent is then
        oriented so that its last component is positive (the last component is
        conventionally the natural parameter; if it is ~0 the largest component
        is made positive).  Or a `Seed` / pair ``(u0, t0)``, e.g. from
        `switch_branch`: start at ``u0`` in the direction of ``t0``.  In both
        cases a negative ``options.ds`` reverses the direction.

    Raises
    ------
    ContinuationError
        If the start point cannot be corrected onto the curve.
    ValueError
        For inconsistent problem/options (unknown limit or fold monitor names,
        wrong residual or Jacobian shape).

    The branch always ends with a `StopReason`; `ContinuationStop` raised by the
    problem and ``point_check`` failures end it cleanly.
    """
    algorithm = Palc() if algorithm is None else algorithm
    options = ContinuationOptions() if options is None else options
    return _Run(problem, algorithm, options).run(start)


#: a branch whose last STALL_STEPS steps were all below STALL_FRACTION * ds_max,
#: none larger than the one before, ends
STALL_STEPS = 10
STALL_FRACTION = 1e-3


class _Finish(Exception):
    def __init__(self, reason: StopReason, message: str, point: Optional[np.ndarray] = None):
        super().__init__(message)
        self.reason = reason
        self.message = message
        self.point = point


class _Run:
    def __init__(self, problem: ContinuationProblem, algorithm: Palc, options: ContinuationOptions):
        self.problem = problem
        self.alg = algorithm
        self.opts = options
        self.tests = build_tests(problem, options)
        self.limits = self._resolve_limits()
        self.points: list[PointState] = []
        self.special: list[SpecialPoint] = []
        self.stats = {"rejected_steps": 0, "newton_failures": 0}
        self._small_steps = 0
        self._last_h = math.inf
        self._n0 = (problem.n_residual, problem.n_jacobian)

    # -- set-up -----------------------------------------------------------
    def _resolve_limits(self):
        limits = []
        for key, (lo, hi) in self.opts.limits.items():
            if isinstance(key, int):
                if not -self.problem.dim <= key < self.problem.dim:
                    raise ValueError(f"limits component index must be in [0, {self.problem.dim - 1}], got {key}")
                i = key % self.problem.dim
                limits.append((component_name(i), (lambda u, i=i: float(u[i])), lo, hi))
            elif key in self.problem.monitors:
                limits.append((key, (lambda u, n=key: self.problem.monitor_value(n, u)), lo, hi))
            else:
                raise ValueError(
                    f"limits key {key!r} is neither a monitor of the problem (monitors: {sorted(self.problem.monitors)}) "
                    f"nor a component index"
                )
        return limits

    def _jacobian(self, u: np.ndarray) -> np.ndarray:
        try:
            return self.problem.jacobian(u)
        except EvaluationFailure as exc:
            raise NewtonFailure(f"Jacobian evaluation failed: {exc}") from exc

    def _state(self, u, t, J, s, h, iterations) -> PointState:
        return PointState(
            u=u, t=t, J=J, s=s, h=h, iterations=iterations,
            monitors=self.problem.monitor_values(u),
            tests=evaluate_tests(self.tests, u, t, J),
        )

    # -- main loop --------------------------------------------------------
    def run(self, start: StartSpec) -> Branch:
        try:
            self._start(start)
            self._trace()
        except _Finish as fin:
            return self._branch(fin.reason, fin.message, fin.point)
        except ContinuationStop as stop:
            return self._branch(StopReason.STOPPED, stop.reason, stop.u)
        except (NewtonFailure, EvaluationFailure) as exc:  # an evaluation (Jacobian, monitor, test
            # function) failed at an already converged point: the branch ends there with the reason
            if not self.points:
                raise ContinuationError(f"the start point could not be evaluated: {exc}") from exc
            return self._branch(StopReason.MIN_STEP, f"evaluation failed at a converged point: {exc}", None)
        raise AssertionError("unreachable")  # pragma: no cover

    def _start(self, start: StartSpec) -> None:
        p, opts = self.problem, self.opts
        if start is None:
            u_guess, hint = p.u0.copy(), None
        else:
            u_guess, hint = (np.array(x, dtype=float).reshape(-1) for x in start)
            for label, x in (("start point", u_guess), ("start tangent", hint)):
                if x.shape != (p.dim,):
                    raise ValueError(f"{label} must have shape ({p.dim},), got {x.shape}")
            if not np.linalg.norm(hint) > 0:
                raise ValueError("start tangent must be nonzero")
            hint = hint / np.linalg.norm(hint)
        try:
            border = unit_tangent(self._jacobian(u_guess), orient=hint)
            u, iterations = newton_correct(p, u_guess, border, u_guess, 0.0, opts.newton_tol, opts.newton_max_iter)
            J = self._jacobian(u)
        except NewtonFailure as exc:
            raise ContinuationError(f"the start point could not be corrected onto the curve: {exc}") from exc
        t = unit_tangent(J, orient=border)
        if hint is None:
            k = p.dim - 1 if abs(t[-1]) > 1e-8 else int(np.argmax(np.abs(t)))
            if t[k] < 0:
                t = -t
        t = math.copysign(1.0, opts.ds) * t

        reason = p.check(u)
        if reason is not None:
            raise _Finish(StopReason.POINT_CHECK, reason, u)
        if p.update(u, t):
            J = self._jacobian(u)
        self.points.append(self._state(u, t, J, 0.0, 0.0, iterations))

    def _trace(self) -> None:
        opts = self.opts
        h = abs(opts.ds)
        while True:
            if len(self.points) >= opts.max_points:
                raise _Finish(StopReason.MAX_POINTS, f"{opts.max_points} points")
            prev = self.points[-1]
            u, t, J, iterations, angle, h = self._step(prev, h)

            reason = self.problem.check(u)
            if reason is not None:
                raise _Finish(StopReason.POINT_CHECK, reason, u)

            final = None
            new = None
            crossing = self._limit_crossing(prev, u, t, J)
            if crossing is not None:
                located, message = crossing
                if located is None:
                    raise _Finish(StopReason.LIMIT, message)
                if not located.refined:
                    raise _Finish(StopReason.LIMIT, message + " (crossing not located; the branch ends at the last point inside)")
                if located.sigma <= 0.0:  # the last point already lies on the limit
                    raise _Finish(StopReason.LIMIT, message)
                new = self._state(located.u, located.t, located.J, prev.s + located.sigma, located.sigma, -1)
                final = (StopReason.LIMIT, message)
            elif opts.detect_loop and self._passes_start(prev, u, h):
                first = self.points[0]
                J0 = self._jacobian(first.u)
                sigma = float(prev.t @ (first.u - prev.u))
                new = self._state(first.u.copy(), first.t.copy(), J0, prev.s + sigma, sigma, -1)
                final = (StopReason.CLOSED_LOOP, f"returned to the start point after pseudo-arclength {prev.s + sigma:.6g}")
            if new is None:
                new = self._state(u, t, J, prev.s + float(prev.t @ (u - prev.u)), h, iterations)

            self._detect(prev, new)
            self.points.append(new)
            if self.problem.update(new.u, new.t):
                new.J = self._jacobian(new.u)
                new.tests = evaluate_tests(self.tests, new.u, new.t, new.J)
            if final is not None:
                raise _Finish(*final)
            h = self.alg.next_step(h, iterations, angle, opts)

    def _step(self, prev: PointState, h: float):
        """Predict-correct from ``prev``, shrinking ``h`` on failure or rejection."""
        while True:
            try:
                u, iterations = self.alg.correct(self.problem, prev.u, prev.t, h, self.opts, prev.J)
                J = self._jacobian(u)
            except NewtonFailure as exc:
                self.stats["newton_failures"] += 1
                h_new = self.alg.shrunk(h)
                if h_new < self.opts.ds_min:
                    raise _Finish(
                        StopReason.MIN_STEP,
                        f"Newton corrector failed at step {h:.3e} ({exc}); the next step {h_new:.3e} "
                        f"would be below ds_min = {self.opts.ds_min:g}",
                    ) from exc
                h = h_new
                continue
            t = unit_tangent(J, orient=prev.t)
            angle = math.acos(min(1.0, max(-1.0, float(t @ prev.t))))
            if self.alg.reject(angle) and self.alg.shrunk(h) >= self.opts.ds_min:
                self.stats["rejected_steps"] += 1
                h = self.alg.shrunk(h)
                continue
            # a branch that only creeps on (Newton converging slowly or the
            # tangent turning fast at every step, where the map is nearly
            # singular or not smooth) ends instead of spending its budget
            if h < STALL_FRACTION * self.opts.ds_max and h <= self._last_h:
                self._small_steps += 1
                if self._small_steps >= STALL_STEPS:
                    raise _Finish(
                        StopReason.MIN_STEP,
                        f"stalled: {STALL_STEPS} steps in a row below {STALL_FRACTION:g} ds_max (last step "
                        f"{h:.3e}, {iterations} Newton iterations, turn {angle:.3g} rad): the problem is nearly "
                        "singular or not smooth here",
                    )
            else:
                self._small_steps = 0
            self._last_h = h
            return u, t, J, iterations, angle, h

    def _limit_crossing(self, prev: PointState, u, t, J):
        """The first limit crossing between ``prev`` and ``u``, or None.

        Returns ``(located, message)`` for a located crossing from inside to
        outside, or ``(None, message)`` if ``prev`` was already outside (a
        start point slightly outside, e.g. after its correction) and ``u`` is
        farther out.
        """
        best = None
        right = None
        for label, fn, lo, hi in self.limits:
            value = fn(u)
            if lo <= value <= hi:
                continue
            bound, side = (lo, "lower") if value < lo else (hi, "upper")
            message = f"{label} reached its {side} limit {bound:g}"
            before = fn(prev.u)
            if not lo <= before <= hi:
                if abs(value - bound) > abs(before - bound):
                    return None, message + " (the start point was already outside)"
                continue
            if right is None:
                right = PointState(u=u, t=t, J=J)
            located = locate_zero(
                self.problem, self.opts, prev, right,
                lambda v, tv, Jv, fn=fn, bound=bound: fn(v) - bound,
                before - bound, value - bound, uses_jacobian=False,
            )
            if best is None or located.sigma < best[0].sigma:
                best = (located, message)
        return best

    def _passes_start(self, prev: PointState, u: np.ndarray, h: float) -> bool:
        """Whether the chord ``prev -> u`` passes the start point in the start direction."""
        if len(self.points) < 3:
            return False
        first = self.points[0]
        d = u - prev.u
        dd = float(d @ d)
        if dd == 0.0:
            return False
        tau = float((first.u - prev.u) @ d) / dd
        if not -1e-12 <= tau <= 1.0 + 1e-12:
            return False
        tol = self.opts.loop_tol if self.opts.loop_tol is not None else 0.25 * h
        distance = float(np.linalg.norm(prev.u + tau * d - first.u))
        return distance <= tol and float(d @ first.t) > 0.5 * math.sqrt(dd)

    def _detect(self, prev: PointState, new: PointState) -> None:
        found = []
        for spec in self.tests:
            a, b = prev.tests[spec.key], new.tests[spec.key]
            if not sign_changed(a, b):
                continue
            xtol = self.opts.branch_point_tol if spec.key == "branch_point" else None
            loc = locate_zero(self.problem, self.opts, prev, new, spec.g, a, b, uses_jacobian=spec.uses_jacobian,
                              xtol=xtol)
            null = None
            if spec.key == "branch_point":
                # At the branch point the null space is 2-D and the SVD null vector is an
                # arbitrary member of it; the branch tangent is the projection of the
                # (continuous) tangent interpolated between the bracketing points.
                null = null_space(loc.J, 2)
                frac = loc.sigma / max(new.s - prev.s, np.finfo(float).tiny)
                t = null @ (null.T @ ((1.0 - frac) * prev.t + frac * new.t))
                loc.t = t / np.linalg.norm(t)
            found.append(
                SpecialPoint(
                    kind=spec.kind,
                    name=spec.name,
                    index=len(self.points) - 1,
                    s=prev.s + loc.sigma,
                    u=loc.u.copy(),
                    tangent=loc.t.copy(),
                    value=loc.value,
                    refined=loc.refined,
                    monitors=self.problem.monitor_values(loc.u),
                    null_space=null,
                )
            )
        found.sort(key=lambda sp: sp.s)
        self.special.extend(found)

    # -- result -----------------------------------------------------------
    def _branch(self, reason: StopReason, message: str, point) -> Branch:
        m = self.problem.dim
        pts = self.points
        stats = dict(self.stats)
        stats["residual_evaluations"] = self.problem.n_residual - self._n0[0]
        stats["jacobian_evaluations"] = self.problem.n_jacobian - self._n0[1]
        return Branch(
            points=np.array([p.u for p in pts]).reshape(len(pts), m),
            tangents=np.array([p.t for p in pts]).reshape(len(pts), m),
            arclength=np.array([p.s for p in pts], dtype=float),
            steps=np.array([p.h for p in pts], dtype=float),
            newton_iterations=np.array([p.iterations for p in pts], dtype=int),
            monitors={n: np.array([p.monitors[n] for p in pts], dtype=float) for n in self.problem.monitors},
            test_values={s.key: np.array([p.tests[s.key] for p in pts], dtype=float) for s in self.tests},
            special_points=list(self.special),
            stop_reason=reason,
            stop_message=message,
            stop_point=None if point is None else np.array(point, dtype=float),
            options=self.opts,
            algorithm=self.alg,
            stats=stats,
        )
