"""Working memory of the Android-log reader, kept per thread between calls."""

from __future__ import annotations

import threading
from typing import Any

import numpy as np
from numpy.typing import NDArray


class _Scratch(threading.local):
    """Working memory of the reader, kept per thread between calls.

    Writing to freshly allocated memory costs a page fault per 4 KiB page, which for the few
    file-sized arrays of a read costs more than the work done in them; reusing them avoids that.
    Nothing returned by the reader points into this memory (the sensor arrays are copies).
    """

    def __init__(self) -> None:
        self.raw = bytearray()
        self.arrays: dict[str, NDArray[Any]] = {}

    def bytes_buffer(self, n: int) -> bytearray:
        """A buffer of at least ``n`` bytes."""
        if len(self.raw) < n:
            self.raw = bytearray(n + n // 8)
        return self.raw

    def array(self, key: str, n: int, dtype: type[Any]) -> NDArray[Any]:
        """A reused, uninitialised array of ``n`` elements (its first elements kept when it grows)."""
        a = self.arrays.get(key)
        if a is None or a.shape[0] < n or a.dtype != dtype:
            a = np.empty(max(n, 1024), dtype=dtype)
            if a.nbytes <= _SCRATCH_MAX_BYTES:
                self.arrays[key] = a
        return a[:n]


_SCRATCH = _Scratch()
_SCRATCH_MAX_BYTES = 16 << 20  # larger arrays are allocated afresh, not kept
