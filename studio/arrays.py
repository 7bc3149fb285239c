"""Read-only arrays for immutable result objects."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, DTypeLike, NDArray


def readonly(a: ArrayLike, dtype: DTypeLike = None) -> NDArray[Any]:
    """A C-contiguous read-only copy of ``a`` (its dtype kept unless ``dtype`` is given)."""
    out = np.array(a, dtype=dtype, order="C")
    out.setflags(write=False)
    return out
