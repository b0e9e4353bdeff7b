"""Which cells a set of rectangles covers, counted plainly: the check of the stage pictures'
merged rectangles."""
from __future__ import annotations

import numpy as np


def covered(rectangles: np.ndarray, shape) -> np.ndarray:
    """How many of the rectangles (row_begin, row_end, col_begin, col_end) cover each cell."""
    count = np.zeros(shape, dtype=int)
    for r0, r1, c0, c1 in rectangles:
        count[r0:r1, c0:c1] += 1
    return count
