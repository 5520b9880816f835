"""Models: one small file each (MODELS.md). ``MODELS`` maps names to modules."""

MODELS = {
    "biped": "gaitatlas.models.biped",
    "biped_slip": "gaitatlas.models.biped_slip",
    "bouncing_ball": "gaitatlas.models.bouncing_ball",
    "quadruped_aoa": "gaitatlas.models.quadruped_aoa",
    "quadruped_headed": "gaitatlas.models.quadruped_headed",
}
