"""Models: one small file each (MODELS.md). ``MODELS`` maps names to modules."""

MODELS = {
    "biped": "gaitatlas.models.biped",
    "bouncing_ball": "gaitatlas.models.bouncing_ball",
}
