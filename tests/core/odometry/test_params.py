"""PdrParams: out-of-range fields are rejected with a message naming them."""

from __future__ import annotations

from typing import Any

import pytest

from w2m_core.errors import InvalidInputError
from w2m_core.odometry import PdrParams


@pytest.mark.parametrize(
    ("field", "value", "match"),
    [
        ("weinberg_k", 0.0, None),
        ("manhattan_strength", 2.0, None),
        ("min_step_interval_s", 0.0, None),
        ("max_step_interval_s", 0.3, "max_step_interval_s"),
        ("step_floor_prominence_mps2", 1.5, "floor"),  # above its ceiling step_min_prominence_mps2
        ("step_floor_peak_mps2", -0.1, "floor"),
        ("step_relative_prominence", -1.0, None),
        ("step_energy_window_s", 0.0, None),
        ("step_min_periodicity", 1.5, None),
        ("min_bout_steps", 0, "min_bout_steps"),
    ],
)
def test_bad_params(field: str, value: Any, match: str | None) -> None:
    with pytest.raises(InvalidInputError, match=match):
        PdrParams(**{field: value})
