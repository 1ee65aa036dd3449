"""Post-processing: a raw planner path becomes waypoints a vehicle can fly (paper section 4.5).

``postprocess(world, raw_path, options)`` runs triangle-inequality pruning, clamped cubic
B-spline smoothing kept collision-free, resampling into waypoints whose straight legs are
collision-free, a final certification and a yaw / pitch constraint report (section 2.2).
"""

from uavplan.postprocess.constraints import (
    ConstraintReport,
    ConstraintViolation,
    check_path,
)
from uavplan.postprocess.pipeline import PostprocessOptions, PostprocessResult, postprocess
from uavplan.postprocess.prune import min_clearance_along, path_length, prune_path
from uavplan.postprocess.resample import ResampleResult, resample_curve
from uavplan.postprocess.smooth import SmoothResult, smooth_path

__all__ = [
    "ConstraintReport",
    "ConstraintViolation",
    "PostprocessOptions",
    "PostprocessResult",
    "ResampleResult",
    "SmoothResult",
    "check_path",
    "min_clearance_along",
    "path_length",
    "postprocess",
    "prune_path",
    "resample_curve",
    "smooth_path",
]
