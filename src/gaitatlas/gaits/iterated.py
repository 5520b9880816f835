"""The n-fold iterate of a Poincaré map: periodic gaits of period n (docs/models.md
M12).

A gait of period n repeats after n applications of its pattern's section map
P: its section state z₁ is a fixed point of Pⁿ, and z₁ → z₂ = P(z₁) → … → zₙ →
z₁ are n different section states. :class:`IteratedMap` is Pⁿ with the
interface of :class:`~gaitatlas.gaits.poincare.PoincareMap` that the
continuation (:class:`~gaitatlas.continuation.gaits.GaitFamily`), the gait
metrics and the atlas records use: a call returns Pⁿ(z) with the time and
length of the n maps summed and their events concatenated (times shifted by
the time already elapsed); the Jacobian is the product rule

    ∂Pⁿ/∂z (z₁) = J(zₙ) ⋯ J(z₂) J(z₁)

of the n one-map Jacobians (central differences or the exact variational
ones of :meth:`PoincareMap.jacobian`, or multiple shooting), or central
differences of Pⁿ itself (``method="fd-composed"``, the independent check).
Its eigenvalues are the products of the orbit's multipliers: at a period
doubling of P (a multiplier −1) Pⁿ has a second multiplier +1.

``period`` is the number of map applications. For a full-stride pattern it is
the number of strides; for a half-stride pattern (P maps a touch-down of one
leg to the next of the other, relabelled) n half-strides, and the gait's full
period covers lcm(n, 2) maps (:func:`maps_per_period`).
"""

from __future__ import annotations

from math import gcd
import numpy as np

from gaitatlas.hybrid.model import ParameterError

from .poincare import MapFailure, MapResult, PoincareMap

#: attributes an IteratedMap reads from its one-map base (the same at any period)
_SHARED = frozenset({
    "spec", "layer", "pattern", "model_module", "p", "params", "keys", "dim", "vector", "as_dict",
    "full_state", "energy", "section_options", "kernel", "cfg", "rtol", "atol", "t_max", "max_events",
})


class IteratedMap:
    """Pⁿ: ``n`` applications of the map ``pmap`` (a :class:`PoincareMap`).

    ``IteratedMap(pmap, 1)`` is P itself with this interface. Reads the
    section coordinates, parameters, energy and tolerances of ``pmap``
    (``base``). After a call, ``stride_images`` holds z₁ … zₙ₊₁ (zₙ₊₁ =
    Pⁿ(z₁)), ``stride_times`` and ``stride_lengths`` the n maps' times and
    lengths, and ``_ev_t``, ``_ev_k``, ``_ev_z`` the concatenated event log
    (times from the start of the first map), ``stride_events`` the number of
    events of each map.
    """

    def __init__(self, pmap: PoincareMap, n: int):
        if isinstance(pmap, IteratedMap):
            pmap, n = pmap.base, pmap.period * n
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
            raise ParameterError(f"period n={n!r} must be an integer >= 1")
        self.base = pmap
        self.period = int(n)
        self.stride_images: np.ndarray | None = None
        self.stride_times: np.ndarray | None = None
        self.stride_lengths: np.ndarray | None = None
        self.stride_events: tuple[int, ...] = ()
        self._ev_t = np.zeros(0)
        self._ev_k = np.zeros(0, np.int64)
        self._ev_z = np.zeros((0, len(pmap.spec.discrete_names)))

    def __getattr__(self, name):
        if name in _SHARED:
            return getattr(self.base, name)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

    def __repr__(self) -> str:
        return f"IteratedMap({self.base.spec.name}, {self.base.pattern.name}, n={self.period})"

    def with_params(self, p) -> "IteratedMap":
        """This iterate at parameters ``p`` (:meth:`PoincareMap.with_params`)."""
        return IteratedMap(self.base.with_params(p), self.period)

    # -- evaluation ---------------------------------------------------------
    def __call__(self, z) -> MapResult:
        """Pⁿ(z): time, length, events and steps summed over the n maps; the
        outcome of the first map that fails (then ``z`` is that map's result
        and the sums stop there)."""
        z = np.ascontiguousarray(z, dtype=float)
        base = self.base
        images = [z.copy()]
        times, lengths, n_ev = [], [], []
        ev_t, ev_k, ev_z = [], [], []
        t0 = 0.0
        n_steps = 0
        r = None
        for _ in range(self.period):
            r = base(images[-1])
            k = r.n_events
            ev_t.append(base._ev_t[:k] + t0)
            ev_k.append(base._ev_k[:k].copy())
            ev_z.append(base._ev_z[:k].copy())
            n_ev.append(k)
            n_steps += r.n_steps
            if not r.outcome.ok:
                break
            times.append(r.time)
            lengths.append(r.length)
            t0 += r.time
            images.append(r.z.copy())
        self.stride_images = np.array(images)
        self.stride_times = np.array(times)
        self.stride_lengths = np.array(lengths)
        self.stride_events = tuple(n_ev)
        self._ev_t = np.concatenate(ev_t)
        self._ev_k = np.concatenate(ev_k)
        self._ev_z = np.concatenate(ev_z)
        return MapResult(r.z.copy(), float(sum(times)) if r.outcome.ok else r.time,
                         float(sum(lengths)) if r.outcome.ok else r.length, r.outcome,
                         int(sum(n_ev)), int(n_steps))

    def image(self, z) -> np.ndarray:
        """Pⁿ(z), raising :class:`MapFailure` if one of the maps fails."""
        r = self(z)
        if not r.outcome.ok:
            raise MapFailure(r.outcome)
        return r.z

    def orbit(self, z) -> np.ndarray:
        """The n section states z₁ = z, z₂ = P(z₁), …, zₙ (rows); raises
        :class:`MapFailure` if a map fails."""
        self.image(z)
        return self.stride_images[:-1].copy()

    def jacobian(self, z, step: float = 1e-6, method: str = "fd") -> tuple[np.ndarray, np.ndarray]:
        """∂Pⁿ/∂z and Pⁿ(z).

        ``method`` ``"fd"`` (central differences of each map at its own
        point, relative step ``step``), ``"exact"`` (the variational
        equations, :meth:`PoincareMap.jacobian`), ``"shooting"`` (the
        multiple-shooting monodromy of each map,
        :func:`gaitatlas.gaits.shooting.shooting_monodromy`): the product
        J(zₙ) ⋯ J(z₁). ``"fd-composed"``: central differences of Pⁿ itself
        (2 m n maps, errors of one map amplified by the others: the check).
        Raises :class:`MapFailure` when a map fails.
        """
        z = np.ascontiguousarray(z, dtype=float)
        base = self.base
        if method == "fd-composed":
            if not (1e-12 < step < 1e-1):
                raise ParameterError(f"step={step:g} is outside its allowed range (1e-12, 0.1)")
            m = z.size
            J = np.zeros((m, m))
            for j in range(m):
                h = step * max(1.0, abs(z[j]))
                e = np.zeros(m)
                e[j] = h
                J[:, j] = (self.image(z + e) - self.image(z - e)) / (2 * h)
            return J, self.image(z)
        if method not in ("fd", "exact", "shooting"):
            raise ParameterError(f"method={method!r} is not one of: fd, exact, shooting, fd-composed")
        J = np.eye(z.size)
        zk = z
        for _ in range(self.period):
            if method == "shooting":
                from .shooting import shooting_monodromy

                Jk = shooting_monodromy(base, zk, rtol=base.rtol, atol=base.atol, fd_step=step)
                zk = base.image(zk)
            else:
                Jk, zk = base.jacobian(zk, step, method=method)
            J = Jk @ J
        image = self.image(z)   # leaves this call's events and stride states behind
        return J, image

    # -- states, energy, trajectories ----------------------------------------
    def trajectory(self, z, dt_out: float = 0.005):
        """The recorded trajectory of the n maps from z (no relabelling: a
        half-stride pattern's later maps are those of the relabelled state;
        :func:`gaitatlas.gaits.stride.stride_trajectory` gives the physical
        one)."""
        from .stride import concatenate, relabel

        parts = []
        t0 = x0 = 0.0
        zk = np.asarray(z, float)
        for _ in range(self.period):
            tr = self.base.trajectory(zk, dt_out)
            r = self.base(zk)
            parts.append(relabel(tr, t0, x0, self.base.spec.event_names))
            if not r.outcome.ok:
                break
            t0 += r.time
            x0 += r.length
            zk = r.z
        return concatenate(parts)


def period_of(pmap) -> int:
    """The number of map applications per period of ``pmap`` (1 for a PoincareMap)."""
    return int(getattr(pmap, "period", 1))


def base_of(pmap) -> PoincareMap:
    """The one-map :class:`PoincareMap` of ``pmap`` (itself for a PoincareMap)."""
    return getattr(pmap, "base", pmap)


def maps_per_period(pmap) -> int:
    """How many applications of the one-map base the gait of ``pmap`` takes
    to repeat physically: lcm(n, 2) for a half-stride pattern (whose map
    relabels the legs), n otherwise."""
    n = period_of(pmap)
    per_stride = 2 if base_of(pmap).pattern.half_stride else 1
    return n * per_stride // gcd(n, per_stride)


def iterate(pmap: PoincareMap | IteratedMap, n: int) -> PoincareMap | IteratedMap:
    """``pmap`` itself for n = 1, else its n-fold iterate."""
    return pmap if n == 1 else IteratedMap(pmap, n)


def shift_distance(pmap, z, shift: int = 1) -> float:
    """|P^shift(z) − z|: zero where z is a fixed point of P^shift (a gait of
    period ``shift`` traversed period/shift times); nan where a map fails."""
    try:
        zs = IteratedMap(base_of(pmap), shift).image(z)
    except MapFailure:
        return float("nan")
    return float(np.linalg.norm(zs - np.asarray(z, float)))


__all__ = ["IteratedMap", "base_of", "iterate", "maps_per_period", "period_of", "shift_distance"]
