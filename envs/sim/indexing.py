"""Index arrays as slices where they can be: contiguous joint blocks read as views, not copies.

The controller touches the same few ``qpos`` / ``qvel`` / ``ctrl`` entries at every physics
step; a slice index is a view and costs less than fancy indexing, with the same values.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray


def as_index(indices: ArrayLike) -> slice | NDArray[np.intp]:
    """A slice when the indices are contiguous and increasing, else an index array."""
    idx = np.asarray(indices, dtype=np.intp).ravel()
    if len(idx) > 0 and np.all(np.diff(idx) == 1):
        return slice(int(idx[0]), int(idx[-1]) + 1)
    return idx
