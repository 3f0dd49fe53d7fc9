"""A timed planar trajectory."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from w2m_core.errors import InvalidInputError
from w2m_core.types._arrays import readonly_array


@dataclass(frozen=True, slots=True, eq=False)
class Walk:
    """A timed planar trajectory.

    Attributes
    ----------
    t_s : (n,) float64, seconds, strictly increasing.
    xy_m : (n, 2) float64, metres in the walk's own frame.
    """

    t_s: NDArray[np.float64]
    xy_m: NDArray[np.float64]

    def __post_init__(self) -> None:
        t = np.asarray(self.t_s, dtype=np.float64)
        xy = np.asarray(self.xy_m, dtype=np.float64)
        if t.ndim != 1:
            raise InvalidInputError(f"t_s has shape {t.shape}, expected (n,)")
        if xy.shape != (t.shape[0], 2):
            raise InvalidInputError(f"xy_m has shape {xy.shape}, expected ({t.shape[0]}, 2)")
        if t.shape[0] < 2:
            raise InvalidInputError(f"a walk needs at least two samples, got {t.shape[0]}")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(xy))):
            raise InvalidInputError("walk contains NaN or inf; drop or interpolate those samples")
        dt = np.diff(t)
        if np.any(dt <= 0):
            k = int(np.argmax(dt <= 0))
            raise InvalidInputError(
                f"t_s is not strictly increasing at sample {k + 1} ({t[k + 1]:.3f} after {t[k]:.3f}); "
                "sort the samples or merge duplicates"
            )
        object.__setattr__(self, "t_s", readonly_array(t))
        object.__setattr__(self, "xy_m", readonly_array(xy))

    @property
    def n_samples(self) -> int:
        """Number of samples."""
        return int(self.t_s.shape[0])

    @property
    def length_m(self) -> float:
        """Path length in metres."""
        with np.errstate(over="ignore"):  # a far outlying sample: inf, not a warning
            return float(np.sum(np.linalg.norm(np.diff(self.xy_m, axis=0), axis=1)))

    @property
    def duration_s(self) -> float:
        """Duration in seconds."""
        return float(self.t_s[-1] - self.t_s[0])
