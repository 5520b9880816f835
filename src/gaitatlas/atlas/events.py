"""Event times of a stored gait: when each leg lands and lifts off within
the stride from the section, and the stride time (the next section).

The names come from the model (:meth:`~gaitatlas.models.base.Model.event_time_keys`
and ``section_time_key``); the map is the pattern's at the atlas's
parameters, integrated at rtol = atol = 1e-12. Times in √(l0/g) from the
section; the first occurrence of each event in the stride (an event that
does not occur in it is left out).
"""

from __future__ import annotations

from typing import Mapping


class EventTimes:
    """Event times of states of one model at one parameter set (maps are
    made once per pattern)."""

    def __init__(self, model: str, params: Mapping[str, float]):
        from gaitatlas.models import get_model

        self.model = get_model(model)
        self.params = dict(params)
        self._maps: dict = {}

    def _map(self, pattern: str):
        from gaitatlas.gaits.poincare import PoincareMap

        if pattern not in self._maps:
            self._maps[pattern] = PoincareMap(self.model.name, pattern, self.params, rtol=1e-12, atol=1e-12)
        return self._maps[pattern]

    def _timed(self, pattern: str, state: Mapping[str, float], names) -> dict[str, float] | None:
        """The stored event times of a gait with event times as unknowns
        (docs/models.md M14: a pattern the model names for them, state keys
        ``t_<event>``, the last the stride's), or None for other patterns."""
        from gaitatlas.gaits.timed import TIME_KEY, timed_base

        if timed_base(self.model, pattern) is None:
            return None
        out: dict[str, float] = {}
        last = None
        for key, t in state.items():
            if not key.startswith(TIME_KEY):
                continue
            ev = key[len(TIME_KEY):].split("#")[0]
            k = names.get(ev)
            if k is not None and k not in out:
                out[k] = float(t)
            last = float(t)
        if last is not None:
            out[self.model.section_time_key] = last
        return out

    def __call__(self, pattern: str, state: Mapping[str, float]) -> dict[str, float]:
        """{key: time} for the gait with section state ``state`` of ``pattern``
        ({} if its map fails, or if the pattern has no Poincaré map of its
        own, such as a model stage's stored pattern)."""
        from gaitatlas.hybrid.model import ParameterError

        names = self.model.event_time_keys()
        timed = self._timed(pattern, state, names)
        if timed is not None:
            return timed
        try:
            pm = self._map(pattern)
        except ParameterError:
            return {}
        try:
            tr = pm.trajectory(pm.vector(state), dt_out=0)
        except Exception:  # noqa: BLE001 - a state the map cannot start from
            return {}
        if not tr.outcome.ok:
            return {}
        out: dict[str, float] = {}
        for e in tr.events:
            k = names.get(e.name)
            if k is not None and k not in out:
                out[k] = float(e.t)
        out[self.model.section_time_key] = float(pm(pm.vector(state)).time)
        return out
