"""What ``quadruped_pairs`` and ``quadruped_swing`` share (docs/models.md §6,
S1–S5, S7): a pitching trunk carrying n passive spring legs, the first half
at the hip (−l_b), the second half at the shoulder (+l_b).

Not a model (no ``MODEL``): the two models' packages build on it.

- :mod:`.dynamics` (compiled): the state layout of n legs, the trunk and
  joint kinematics (S1), the stance and swing equations (S2, S3), the events
  and what touch-down, lift-off and the plain events do (S4), energy and
  ground reaction forces. A model's own dynamics declares its discrete state
  and its holds (which legs are held, and when they are released).
- :mod:`.section` (compiled): the flight-apex section's reduced coordinates
  (S5) and its codes.
- :mod:`.declare`: the parameters and failures both declare, the apex
  section's options and reasons, the drawing, the flights of a stride and
  the in-place families' energy.
"""
