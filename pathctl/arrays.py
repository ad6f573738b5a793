"""The array types pathctl's signatures name (one definition for every layer)."""

import numpy as np
from numpy.typing import NDArray

#: A float64 array of any shape (SI units, as each signature's docstring says).
FloatArray = NDArray[np.float64]

__all__ = ["FloatArray"]
