"""The declaration of the ``biped`` (docs/models.md §2): patterns, starting
families, gait classes and naming, drawing, fitting."""

from __future__ import annotations

from types import MappingProxyType

from gaitatlas.models.base import DemoExtra, DemoGait, Model, StartingFamily

PATTERN_NAMES = ("symmetric-single-stance", "asymmetric-double-stance", "symmetric-double-stance",
                 "symmetric-single-double-stance")


def _in_place_energy(yd: float) -> float:
    """Energy (M g l0) of bouncing in place that touches down at y = 1 with ẏ = yd."""
    return 1.0 + 0.5 * yd * yd


def _in_place_touchdown_speed(energy: float) -> float:
    """The touch-down speed ẏ < 0 of bouncing in place with that energy (its
    inverse; ẏ = −1e-3 for energies at or below the standing one, 1)."""
    import numpy as np

    return -np.sqrt(max(2 * (energy - 1.0), 1e-6))


#: the apex height (l0) the apex section's in-place families start from (B10)
APEX_IN_PLACE_START = 1.0002


def _apex_energy(y: float) -> float:
    """Energy (M g l0) of an in-place apex at height y, legs vertical at rest (its own inverse)."""
    return float(y)


class Biped(Model):
    name = "biped"
    dynamics = "gaitatlas.models.biped.dynamics"
    summary = "passive swing-leg biped: point-mass trunk, two spring legs with hip springs"
    doc_section = "§2"
    legs = ("l", "r")
    leg_colors = {"l": "#1f77b4", "r": "#d62728"}
    contralateral = {"l": "r", "r": "l"}
    fit_single_leg = "r"
    gait_classes = {
        "running in place": "#ff9896",
        "running": "#d62728",
        "grounded running": "#8c1a1b",
        "hopping in place": "#9edae5",
        "hopping": "#1f77b4",
        "galloping in place": "#c5b0d5",
        "bipedal galloping (leaping)": "#9467bd",
        "bipedal galloping (two flight phases)": "#5b3a8a",
        "skipping in place": "#98df8a",
        "skipping": "#2ca02c",
        "4-beat hopping": "#ff7f0e",
        "level walking": "#e377c2",
        "double-humped walking": "#8c564b",
        "triple-humped walking": "#bcbd22",
    }
    key_labels = {"alpha_l": r"$\alpha_l$", "alpha_r": r"$\alpha_r$",
                  "alphad_l": r"$\dot\alpha_l$", "alphad_r": r"$\dot\alpha_r$"}
    default_view_3d = ("yd", "xd", "alpha_r")
    demo_gaits = (
        DemoGait("running", "running", "symmetric-single-stance"),
        DemoGait("hopping", "hopping", "asymmetric-double-stance"),
        DemoGait("skipping", "skipping", "symmetric-double-stance"),
        DemoGait("galloping", "bipedal galloping (leaping)", "asymmetric-double-stance"),
        DemoGait("walking", "double-humped walking", "symmetric-double-stance"),
        DemoGait("walking-triple", "triple-humped walking", "symmetric-double-stance"),
    )
    # the classic SLIP walk, for comparison with the swing-leg biped's walks
    demo_extras = (DemoExtra("walking-slip", "biped_slip", "walk", fix="xd"),)
    explore_patterns = PATTERN_NAMES
    explore_jacobian = "auto"   # docs/models.md M17
    # §2 Decision 15 (M20): every starting family to full compression and every
    # branch to its physical end — caps no biped branch reaches (the fastest and most
    # energetic, timed forward hopping: |v| 14.9, E 112 at its point budget) and a
    # branch budget the atlas does not spend (208 branches); §2 Decision 23 (M35): 7 swing
    # oscillations, the most a branch leaving an in-place +1 crossing needs (running in
    # place, E 8.23 … 9.82)
    explore_limits = MappingProxyType({"energy_max": 1000.0, "speed_max": 100.0, "max_branches": 1000,
                                       "max_points": 200000, "max_swing_oscillations": 7})

    def gait_layer(self):
        from .patterns import LAYER

        return LAYER

    def classify(self, pattern, metrics, state=None):
        from .classes import classify

        return classify(pattern, metrics, state)

    def starting_families(self):
        touchdown = tuple(StartingFamily(p, "yd", -0.02, _in_place_energy,
                                         "bouncing in place: all legs vertical, touch-down at y = 1",
                                         at_energy=_in_place_touchdown_speed)
                          for p in PATTERN_NAMES)
        # the apex section (B10): the same in-place orbits seen at their apex,
        # both legs vertical at rest; E = y there
        apex = tuple(StartingFamily(p, "y", APEX_IN_PLACE_START, _apex_energy, doc,
                                    at_energy=_apex_energy, direction=1)
                     for p, doc in (("apex", "hopping in place: both legs vertical at rest at the "
                                             "apex height y"),
                                    ("apex-alternating", "running in place: both legs vertical at "
                                                         "rest at the apex height y")))
        return touchdown + apex

    def in_place_side(self, state):
        return float(state.get("alpha_l", 0.0) - state.get("alpha_r", 0.0))

    def in_place_side_names(self):
        return ("left leg in front", "right leg in front")

    def plain_classes(self):
        return ("hopping in place", "running in place")

    def section_symmetries(self, pattern, keys, params):
        """The mirror image x → −x of every pattern's map (docs/models.md M16,
        M17): ẋ and every leg's α, α̇ change sign, ẏ and y stay, no leg is
        relabelled (the swing spring pulls towards the vertical, B3: the
        model has no preferred direction at any parameters). A backward
        branch is the image of its forward twin, a "right leg in front" in-place
        branch that of its "left leg in front" twin."""
        import numpy as np

        from gaitatlas.models.base import SectionSymmetry

        keys = list(keys)
        S = np.diag([1.0 if k in ("y", "yd") else -1.0 for k in keys])
        return (SectionSymmetry(S, {}),)

    def relabel_seed(self, pmap, z, outcome):
        from .relabel import relabelled_state
        from .section import LEFT_NOT_IN_STANCE, RIGHT_NOT_IN_STANCE

        leg = {LEFT_NOT_IN_STANCE: "l", RIGHT_NOT_IN_STANCE: "r"}.get(getattr(outcome, "section_code", None))
        if leg is None:
            return None
        return relabelled_state(pmap, z, leg)

    def point_gait(self, pattern, state, params):
        from .scheduled import SCHEDULED_PATTERN, ScheduledGait

        return ScheduledGait(params, state) if pattern == SCHEDULED_PATTERN else None

    def timed_discrete_state(self, z):
        """§2 Decision 12: between the scheduled events of a timed stride every
        swing leg is locked (phase 3), and a leg that lifts off is locked
        too: its foot passes through the ground (the leg has no knee, B6)
        and lands only where the schedule says."""
        from .dynamics import LOCK, LOCKED, PHASE, STANCE

        for i in range(2):
            z[LOCK + i] = 1.0
            if z[PHASE + i] != STANCE:
                z[PHASE + i] = LOCKED
        return z

    def timed_patterns(self, pattern, candidates):
        """§2 Decision 12: where the other leg's lift-off crosses the section
        touch-down (a flight phase vanishes) a half-stride gait goes on in
        the walking pattern (double stance at the touch-down), not the
        hopping one."""
        order = ("symmetric-single-stance", "symmetric-single-double-stance", "symmetric-double-stance")
        return sorted(candidates, key=lambda c: order.index(c) if c in order else len(order))

    def timed_starts(self, params):
        """§2 Decision 12: one running gait whose landing foot comes back up to
        the ground (the event-driven map never finds these: B4 fires only
        downward), forward and its mirror image, at the default parameters
        (v 0.61, E 1.165; for others Newton starts from it). Its branch
        runs into grounded running where the flight vanishes."""
        from .timed import TIMED_RUNNING

        back = {k: (-v if k in ("xd", "alpha_r", "alpha_l", "alphad_l") else v) for k, v in TIMED_RUNNING.items()}
        return (("symmetric-single-stance", dict(TIMED_RUNNING)), ("symmetric-single-stance", back))

    def timed_event_check(self, k, y, z, p, against):
        """§2 Decision 12: a touch-down must load its leg (the leg shortens
        from the first instant, Decision 3: B4's handler enters stance only
        then), from above or — the foot rising back up through the ground
        level after passing below it — from below; a lift-off reached with
        the leg shortening through rest length had a pulling leg before it;
        arming is bookkeeping."""
        import numpy as np

        from .dynamics import AL, ARM_L, ARM_R, LIFTOFF_L, LIFTOFF_R, PHASE, STANCE, TOUCHDOWN_L, TOUCHDOWN_R, XD, Y, YD

        if k in (TOUCHDOWN_L, TOUCHDOWN_R):
            i = k - TOUCHDOWN_L
            if z[PHASE + i] != STANCE:
                # the handler refused the landing (a graze): ẋ sin α − y ẏ ≤ 0
                dx = float(np.sin(y[AL + i]))
                margin = dx * float(y[XD]) - float(y[Y]) * float(y[YD])
                return (f"the landing leg is not loaded (it would lengthen at once: loading margin "
                        f"{margin:.2e})")
            return None
        if k in (LIFTOFF_L, LIFTOFF_R):
            return "the leg was longer than its rest length before it (a pulling leg)" if against else None
        if k in (ARM_L, ARM_R):
            return None
        return super().timed_event_check(k, y, z, p, against)

    def timed_event_partner(self, k):
        """§2 Decision 14: a leg's lift-off and its touch-down undo each
        other (a stance leg that reaches rest length in mid-stance lifts off
        and lands again: a flight phase appears; a swing leg's touch-down
        between scheduled events would be undone by its lift-off)."""
        from .dynamics import LIFTOFF_L, LIFTOFF_R, TOUCHDOWN_L, TOUCHDOWN_R

        return {LIFTOFF_L: TOUCHDOWN_L, LIFTOFF_R: TOUCHDOWN_R,
                TOUCHDOWN_L: LIFTOFF_L, TOUCHDOWN_R: LIFTOFF_R}.get(int(k))

    def timed_relabelled_event(self, k):
        """§2 Decision 14: the half-stride patterns swap the legs at the
        section (B8), so a leg's event of one half stride is the other leg's
        in the next one."""
        from .dynamics import LEG_NAMES, SPEC

        name = SPEC.event_names[int(k)]
        stem, _, leg = name.rpartition("_")
        if leg not in LEG_NAMES:
            return int(k)
        other = LEG_NAMES[1 - LEG_NAMES.index(leg)]
        return SPEC.event_names.index(f"{stem}_{other}")

    def timed_event_margin(self, k, y, z, p):
        """§2 Decision 12: a touch-down's loading margin ẋ sin α − y ẏ (the
        rate at which the landing leg shortens, √(g l0); B4's handler enters
        stance only where it is ≥ 0): 0 at the loading limit, where timed
        branches (grounded running) end. None for the other events."""
        import numpy as np

        from .dynamics import AL, TOUCHDOWN_L, TOUCHDOWN_R, XD, Y, YD

        if k not in (TOUCHDOWN_L, TOUCHDOWN_R):
            return None
        i = k - TOUCHDOWN_L
        return float(np.sin(y[AL + i]) * y[XD] - y[Y] * y[YD])

    def skeleton(self, y, z, p):
        from .skeleton import biped_skeleton

        return biped_skeleton(y, z, self.spec, p)

    def fit_starts(self):
        from .fitting import FIT_STARTS

        return FIT_STARTS


MODEL = Biped()
