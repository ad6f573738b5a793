"""Moved to :mod:`pathctl.control.time_scaling` (the time scale α) and
:mod:`pathctl.control.constraints` (the limits it keeps); read from here until the next release."""

import warnings

from pathctl.control.constraints import ROW_TOL, Rows
from pathctl.control.time_scaling import (
    MAX_EVALUATIONS,
    SHORTFALL_TOL,
    TOL,
    Limiter,
    Recovery,
    Scaled,
    limiter_for,
)

warnings.warn(
    "pathctl.control.limiting moved to pathctl.control.time_scaling (Limiter, Recovery) and"
    " pathctl.control.constraints (Rows)",
    DeprecationWarning,
    stacklevel=2,
)

__all__ = [
    "MAX_EVALUATIONS",
    "ROW_TOL",
    "SHORTFALL_TOL",
    "TOL",
    "Limiter",
    "Recovery",
    "Rows",
    "Scaled",
    "limiter_for",
]
