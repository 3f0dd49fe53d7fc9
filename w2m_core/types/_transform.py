"""Rigid maps of the plane between frames: a walk frame to a grid, room or another walk's frame."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True, slots=True)
class RigidTransform:
    """A rigid map of the plane from a source frame to a target frame (metres).

    ``p_to = R(rotation_rad) @ (p_from - pivot_from_m) + pivot_to_m``.

    It maps a walk's frame to the grid frame of its plan (:func:`w2m_core.grid.align_walk`), a walk's
    frame to its room's frame, or one walk's frame to another's (:func:`w2m_core.fusion.fuse_walks`).

    Attributes
    ----------
    rotation_rad : rotation applied to source-frame vectors, radians, counter-clockwise.
    pivot_from_m : (x, y) metres in the source frame that maps to ``pivot_to_m``.
    pivot_to_m : (x, y) metres in the target frame.
    """

    rotation_rad: float = 0.0
    pivot_from_m: tuple[float, float] = (0.0, 0.0)
    pivot_to_m: tuple[float, float] = (0.0, 0.0)

    @property
    def matrix(self) -> NDArray[np.float64]:
        """(3, 3) homogeneous matrix, source frame to target frame."""
        c, s = np.cos(self.rotation_rad), np.sin(self.rotation_rad)
        r = np.array([[c, -s], [s, c]])
        t = np.asarray(self.pivot_to_m) - r @ np.asarray(self.pivot_from_m)
        m = np.eye(3)
        m[:2, :2] = r
        m[:2, 2] = t
        return m

    @property
    def is_identity(self) -> bool:
        """Whether the map is exactly the identity (no rotation, the pivots equal).

        >>> RigidTransform().is_identity, RigidTransform(0.0, (1.0, 2.0), (1.0, 2.0)).is_identity
        (True, True)
        """
        return self.rotation_rad == 0.0 and self.pivot_from_m == self.pivot_to_m

    def apply(self, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (n, 2) source-frame points to the target frame."""
        m = self.matrix
        return np.asarray(xy_m, dtype=np.float64) @ m[:2, :2].T + m[:2, 2]

    def apply_inverse(self, xy_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Map (n, 2) target-frame points back to the source frame."""
        m = self.matrix
        return (np.asarray(xy_m, dtype=np.float64) - m[:2, 2]) @ m[:2, :2]

    def shapely_coefficients(self) -> tuple[float, float, float, float, float, float]:
        """Coefficients for ``shapely.affinity.affine_transform``, source frame to target frame."""
        m = self.matrix
        return (m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])

    def shapely_inverse_coefficients(self) -> tuple[float, float, float, float, float, float]:
        """Coefficients for ``shapely.affinity.affine_transform``, target frame to source frame."""
        m = np.linalg.inv(self.matrix)
        return (m[0, 0], m[0, 1], m[1, 0], m[1, 1], m[0, 2], m[1, 2])

    def inverse(self) -> RigidTransform:
        """The map from the target frame back to the source frame.

        >>> t = RigidTransform(0.5, (1.0, 2.0), (3.0, 4.0))
        >>> bool(np.allclose(t.inverse().apply(t.apply(np.array([[5.0, 6.0]]))), [[5.0, 6.0]]))
        True
        """
        return RigidTransform(-self.rotation_rad, self.pivot_to_m, self.pivot_from_m)

    def compose(self, other: RigidTransform) -> RigidTransform:
        """The transform ``other`` followed by ``self`` (``self.apply(other.apply(p))``)."""
        rot = self.rotation_rad + other.rotation_rad
        pivot_from = other.pivot_from_m
        pivot_to = tuple(self.apply(np.asarray([other.pivot_to_m]))[0])
        return RigidTransform(float(rot), pivot_from, (float(pivot_to[0]), float(pivot_to[1])))
