"""pathctl: path following for robot manipulators described by URDF (Dyba & Mazur).

Data flows one way: curve -> frame -> projection -> controller -> simulation -> results ->
plots/viewer. The most used names are importable from here.
"""

from pathctl.exceptions import PathctlError
from pathctl.frames import FRAME_VARIANTS, Bishop, Frame, FrameSample, SerretFrenet, make_frame
from pathctl.paths import Circle, Curve, Helix, Line
from pathctl.paths.splines import WaypointSpline

__version__ = "0.1.0"

__all__ = [
    "FRAME_VARIANTS",
    "Bishop",
    "Circle",
    "Curve",
    "Frame",
    "FrameSample",
    "Helix",
    "Line",
    "PathctlError",
    "SerretFrenet",
    "WaypointSpline",
    "make_frame",
]
