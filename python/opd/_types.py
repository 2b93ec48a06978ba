"""Small result types of the opd package."""
from typing import NamedTuple

import numpy as np


class Neighbors(NamedTuple):
    """Cell adjacency in CSR form: the neighbours of cell i are
    indices[offsets[i]:offsets[i + 1]] (sorted)."""

    offsets: np.ndarray  # (n + 1,) int64
    indices: np.ndarray  # (offsets[-1],) int64

    def of(self, i):
        """The neighbours of cell i, an int64 array."""
        return self.indices[self.offsets[i]:self.offsets[i + 1]]
