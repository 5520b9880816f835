"""Branch names: the gait classes along a branch, its direction and its swing
oscillations, with the words the model gives for its mirror images, and the
period of gaits that repeat only after n > 1 maps ("… (period 2)")."""

from __future__ import annotations

import numpy as np

from gaitatlas.atlas import PointRecord


def branch_name(model, recs: list[PointRecord]) -> str:
    """The gait classes along the branch in the order they appear (a branch
    may pass several: 4-beat hopping → skipping → walking), its direction and
    the swing oscillations of its main class. The mirror images of an
    in-place branch are told apart by the sign of ``model.in_place_side``
    (named by ``model.in_place_side_names()``); the classes of
    ``model.plain_classes()`` carry no swing-oscillation count. ``model``: a
    :class:`~gaitatlas.models.base.Model`."""
    classes: dict[str, int] = {}
    order: list[str] = []
    for r in recs:
        if r.gait_class not in classes:
            order.append(r.gait_class)
        classes[r.gait_class] = classes.get(r.gait_class, 0) + 1
    main = max(classes, key=classes.get)
    osc = sorted({r.swing_oscillations for r in recs if r.gait_class == main})
    if main.endswith("in place"):
        # mirror images of an in-place branch differ in which leg leads
        med = float(np.median([model.in_place_side(r.state) for r in recs]))
        ahead, behind = model.in_place_side_names()
        direction = (ahead if med > 0 else behind) if abs(med) > 1e-9 else ""
    else:
        direction = "forward" if np.median([r.speed for r in recs]) >= 0 else "backward"
    label = ", ".join(x for x in (" → ".join(order), direction) if x)
    if osc and main not in model.plain_classes():
        label += f", {osc[len(osc) // 2]} swing osc."
    period = getattr(recs[0], "period", 1) if recs else 1
    if period > 1:
        label += f" (period {period})"
    return label
