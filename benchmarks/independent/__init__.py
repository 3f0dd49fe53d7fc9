"""Independent test-data generator for walk2map: Manhattan rooms, doors, furniture and walks.

Written from the paper (Sec. 3, 6, 7.1) and ``docs/contracts.md`` only, without looking at the
project's own generator, so that models can be tested on rooms they were not trained on.

Run ``python -m benchmarks.independent --n N --seed S --out DIR [--off-door-prob P] [--odometry]``
from the repository root; ``python -m benchmarks.independent.check`` checks the generator.
"""

from __future__ import annotations

from .generate import RoomSample, generate_room

__all__ = ["RoomSample", "generate_room"]
