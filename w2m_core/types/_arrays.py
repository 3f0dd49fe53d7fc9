"""Read-only array copies for the arrays of frozen containers."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray


def readonly_array(a: NDArray[Any]) -> NDArray[Any]:
    """A read-only copy of an array (for the arrays of frozen containers)."""
    a = np.array(a, copy=True)
    a.setflags(write=False)
    return a
