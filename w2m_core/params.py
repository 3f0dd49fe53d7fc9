"""Frozen parameter sets with defaults, units in every name.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sections 3.1 and 6.
"""

from __future__ import annotations

from dataclasses import dataclass

from w2m_core.errors import InvalidInputError


@dataclass(frozen=True, slots=True)
class GridParams:
    """The discrete floor-plan grid (paper Sec. 3.1 and 6).

    Attributes
    ----------
    n_cells : cells per side of the square grid (64 in the paper).
    cell_size_m : side of one cell in metres (0.25 m in the paper).
    idm_cutoff_m : distance at which the inverse-distance map reaches 0 (0.5 m in the paper).
    margin_cells : cells kept free between the walk's bounding box and the grid border, so that
        walls just beyond the walk still fit.
    """

    n_cells: int = 64
    cell_size_m: float = 0.25
    idm_cutoff_m: float = 0.5
    margin_cells: int = 2

    def __post_init__(self) -> None:
        if self.n_cells < 4:
            raise InvalidInputError(f"n_cells={self.n_cells}; the grid needs at least 4 cells per side")
        if not self.cell_size_m > 0:
            raise InvalidInputError(f"cell_size_m={self.cell_size_m}; it must be positive")
        if not self.idm_cutoff_m > 0:
            raise InvalidInputError(f"idm_cutoff_m={self.idm_cutoff_m}; it must be positive")
        if not 0 <= self.margin_cells < self.n_cells // 2:
            raise InvalidInputError(f"margin_cells={self.margin_cells}; use 0 <= margin < n_cells / 2")

    @property
    def size_m(self) -> float:
        """Side of the grid in metres."""
        return self.n_cells * self.cell_size_m

    @property
    def usable_m(self) -> float:
        """The longest extent a walk (or several fused walks) may have: the side less both margins, metres."""
        return self.size_m - 2 * self.margin_cells * self.cell_size_m
