"""Figures of gaits: footfall diagrams with ground reaction forces, key-frame
strips, leg-angle trajectories and animations (docs/figures.md).

Drawing uses matplotlib on the Agg canvas only (no pyplot state). Models
supply their drawing geometry through their declaration's ``skeleton`` hook
(:mod:`gaitatlas.viz.skeleton`: the pose and a toolkit for writing one).
"""

from .data import GaitData, gait_data, leg_angles, sample_states, vertical_grf
from .draw import leg_colors, save_figure
from .skeleton import spring_path
from .gait import (
    animate_gait, animation_times, ffmpeg_available, footfall_figure, gait_animation,
    keyframe_times, keyframes_figure, leg_angle_figure, save_animation, stance_bars,
)
from .skeleton import Pose, register_skeleton, skeleton_for

__all__ = [
    "GaitData", "Pose", "animate_gait", "animation_times",
    "ffmpeg_available", "footfall_figure", "gait_animation", "gait_data", "keyframe_times",
    "keyframes_figure", "leg_angle_figure", "leg_angles", "leg_colors", "register_skeleton",
    "sample_states", "save_animation", "save_figure", "skeleton_for", "spring_path",
    "stance_bars", "vertical_grf",
]
