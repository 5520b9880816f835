"""Gaits: Poincaré sections and footfall patterns, stride maps, periodic-orbit
solvers, Floquet analysis, gait metrics and in-place scans, for any model
with a gait layer (the biped's symmetric gaits with scheduled touch-downs
are :mod:`gaitatlas.models.biped.scheduled`)."""

from .floquet import Floquet, Multiplier, classify_multipliers
from .gait import Gait, find_gait
from .iterated import IteratedMap
from .metrics import Footfall, GaitMetrics, gait_metrics
from .monodromy import ExactJacobian, exact_jacobian
from .patterns import Pattern, get_pattern
from .periodic import PeriodicSolution, find_periodic
from .poincare import MapFailure, MapResult, PoincareMap
from .scan import Crossing, ScanResult, scan_in_place
from .stride import stride_trajectory

__all__ = [
    "Crossing", "ExactJacobian", "Floquet", "Footfall", "Gait", "GaitMetrics", "IteratedMap", "MapFailure", "MapResult",
    "Multiplier", "Pattern", "PeriodicSolution", "PoincareMap", "ScanResult",
    "classify_multipliers", "exact_jacobian", "find_gait", "find_periodic", "gait_metrics", "get_pattern",
    "scan_in_place", "stride_trajectory",
]
