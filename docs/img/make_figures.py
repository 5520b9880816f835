"""Regenerate the pictures of docs/figures.md:  python docs/img/make_figures.py"""

from pathlib import Path

from gaitatlas.gaits import find_gait
from gaitatlas.viz import (
    animate_gait, footfall_figure, keyframes_figure, leg_angle_figure, save_figure,
)

HERE = Path(__file__).parent
GAITS = {
    # forward running, continued from running in place (docs/models.md B8) to xd = 0.6
    "running": ("symmetric-single-stance",
                {"xd": 0.6, "yd": -1.016, "alpha_r": 0.208, "alpha_l": 0.201,
                 "alphad_l": -0.395}, "xd"),
    # forward hopping on the branch from yd0 = -pi/(2 sqrt 5), at xd = 0.4
    "hopping": ("asymmetric-double-stance",
                {"xd": 0.4, "yd": -0.70, "alpha_l": 0.105, "alpha_r": 0.105}, "xd"),
    # hopping in place
    "hopping-in-place": ("asymmetric-double-stance", {"yd": -1.0}, "energy"),
}


def trot():
    """The flying trot of quadruped_aoa (docs/models.md Q6), periodic as printed."""
    from gaitatlas.gaits import PoincareMap
    from gaitatlas.models.quadruped_aoa.named import NAMED_GAITS

    ng = NAMED_GAITS["trot"]
    keys = PoincareMap("quadruped_aoa", ng.pattern, ng.params).keys
    return find_gait("quadruped_aoa", ng.pattern, ng.guess(keys), params=ng.params)


def main():
    for name, (pattern, guess, fix) in GAITS.items():
        gait = find_gait("biped", pattern, guess, fix=fix)
        assert gait.solution.converged, (name, gait.solution.reason)
        save_figure(footfall_figure(gait), HERE / f"{name}-footfall.png", dpi=80)
        if name == "hopping-in-place":
            continue
        save_figure(keyframes_figure(gait, 8), HERE / f"{name}-frames.png", dpi=80)
        save_figure(leg_angle_figure(gait, strides=2), HERE / f"{name}-angles.png", dpi=80)
        animate_gait(gait, HERE / f"{name}.gif", n_frames=30, strides=2, fps=10, dpi=70)
    gait = trot()
    assert gait.solution.converged, gait.solution.reason
    save_figure(footfall_figure(gait), HERE / "trot-footfall.png", dpi=80)
    save_figure(keyframes_figure(gait, 6), HERE / "trot-frames.png", dpi=70)


if __name__ == "__main__":
    main()
