"""Frozen parameter sets with defaults, units in every name, and the checks they share.

:class:`GridParams` is the floor-plan grid. :func:`check_range` checks a ``(low, high)`` range
parameter; :func:`check_fields` checks scalar fields against a table of :class:`Interval`
(:data:`POSITIVE`, :data:`NON_NEGATIVE`, :data:`UNIT` ...); the parameter classes of every stage call
them in ``__post_init__``.

References
----------
Mura, Pajarola, Schindler, Mitra. "Walk2Map: Extracting Floor Plans from Indoor Walk Trajectories."
Computer Graphics Forum (Eurographics), 2021. Sections 3.1 and 6.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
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
        check_fields(self, dict.fromkeys(("cell_size_m", "idm_cutoff_m"), POSITIVE))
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


def check_range(
    name: str,
    r: tuple[float, float],
    *,
    lo: float = -math.inf,
    hi: float = math.inf,
    strict_lo: bool = False,
    allow_inf: bool = False,
) -> None:
    """Check a ``(low, high)`` range parameter: ``lo <= low <= high <= hi``.

    Parameters
    ----------
    name : the parameter's name, for the message.
    r : the range, ``(low, high)``.
    lo, hi : the bounds both ends must lie within (infinite: no bound).
    strict_lo : the low end must be strictly above ``lo``.
    allow_inf : accept infinite ends (for instance ``(0.0, inf)``: no upper limit); NaN is never accepted.

    Raises
    ------
    InvalidInputError
        If ``r`` is not a pair, has a NaN (or, unless ``allow_inf``, an infinite) end, has
        ``low > high``, or leaves the bounds; the message names the parameter and the allowed range.

    Examples
    --------
    >>> check_range("speed_range_mps", (0.7, 1.4), lo=0.0, strict_lo=True)
    >>> check_range("speed_range_mps", (0.0, 1.4), lo=0.0, strict_lo=True)
    Traceback (most recent call last):
    ...
    w2m_core.errors.InvalidInputError: speed_range_mps=(0.0, 1.4); use 0.0 < low <= high
    """
    if len(r) != 2:
        raise InvalidInputError(f"{name}={r}; expected a (low, high) pair")
    a, b = float(r[0]), float(r[1])
    finite = math.isfinite(a) and math.isfinite(b)
    if math.isnan(a) or math.isnan(b) or not (finite or allow_inf) or a > b:
        what = "a (low, high) pair" if allow_inf else "a finite (low, high) pair"
        raise InvalidInputError(f"{name}={r}; expected {what} with low <= high")
    if a < lo or (strict_lo and a <= lo) or b > hi:
        left = f"{lo} {'<' if strict_lo else '<='} " if lo > -math.inf else ""
        right = f" <= {hi}" if hi < math.inf else ""
        raise InvalidInputError(f"{name}={r}; use {left}low <= high{right}")


@dataclass(frozen=True, slots=True)
class Interval:
    """The allowed values of one scalar parameter: ``lo <= x <= hi``, or ``<`` at an open end.

    Attributes
    ----------
    lo, hi : the ends (infinite: no bound on that side).
    lo_open, hi_open : exclude that end (``lo < x``, ``x < hi``).

    Examples
    --------
    >>> Interval(0.0, 1.0, hi_open=True).contains(1.0)
    False
    >>> POSITIVE.describe("rate_hz")
    '0 < rate_hz'
    """

    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def contains(self, x: float) -> bool:
        """Whether ``x`` lies in the interval (never for NaN)."""
        above = self.lo < x if self.lo_open else self.lo <= x
        return above and (x < self.hi if self.hi_open else x <= self.hi)

    def describe(self, name: str) -> str:
        """The interval as a condition on ``name``, e.g. ``"0 <= name < 1"``."""
        left = f"{self.lo:g} {'<' if self.lo_open else '<='} " if self.lo > -math.inf else ""
        right = f" {'<' if self.hi_open else '<='} {self.hi:g}" if self.hi < math.inf else ""
        return f"{left}{name}{right}"


POSITIVE = Interval(0.0, lo_open=True)
"""``x > 0`` (infinity included unless the check asks for finite values)."""
NON_NEGATIVE = Interval(0.0)
"""``x >= 0``."""
UNIT = Interval(0.0, 1.0)
"""``0 <= x <= 1``: a probability or a fraction."""


def check_fields(obj: object, rules: Mapping[str, Interval], *, finite: bool = False) -> None:
    """Check scalar fields of a parameter object against a table of intervals, in the table's order.

    Parameters
    ----------
    obj : the parameter object (a frozen dataclass in ``__post_init__``).
    rules : field name -> the interval its value must lie in.
    finite : also reject infinite values (NaN is always rejected).

    Raises
    ------
    InvalidInputError
        At the first field outside its interval (or, with ``finite``, infinite); the message names
        the field, its value and the allowed range.

    Examples
    --------
    >>> from types import SimpleNamespace
    >>> check_fields(SimpleNamespace(rate_hz=50.0), {"rate_hz": Interval(20.0, 200.0)})
    >>> check_fields(SimpleNamespace(rate_hz=0.0), {"rate_hz": POSITIVE})
    Traceback (most recent call last):
    ...
    w2m_core.errors.InvalidInputError: rate_hz=0.0; use 0 < rate_hz
    """
    for name, interval in rules.items():
        value = getattr(obj, name)
        if not interval.contains(value):
            raise InvalidInputError(f"{name}={value}; use {interval.describe(name)}")
        if finite and not math.isfinite(float(value)):
            raise InvalidInputError(f"{name}={value}; it must be finite")
