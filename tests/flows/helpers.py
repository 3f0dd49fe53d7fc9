"""Inboxes of simulated rooms for the flow tests (deterministic)."""

from __future__ import annotations

import gzip
from pathlib import Path

import numpy as np

from w2m_core.recordings import write_walk_csv
from w2m_core.synth.dataset import SampleSpec, make_sample
from w2m_core.types import Walk

BROKEN: dict[str, bytes] = {
    "not-a-number.csv": b"t_s,x_m,y_m\n0.0,1.0,1.0\n1.0,oops,1.2\n2.0,1.0,1.4\n",
    "empty.csv": b"",
    "one-sample.csv": b"t_s,x_m,y_m\n0.0,1.0,1.0\n",
    "garbage.txt": bytes(range(256)) * 4,
    "truncated.txt.gz": gzip.compress(b"#\tstartTime:1\n1000\tTYPE_ACCELEROMETER\t0.1\t0.2\t9.8\n" * 50)[
        :-20
    ],
    "wrong-header.csv": b"time,x,y\n0,1,1\n1,2,2\n",
}


def room_walks(k: int, n_walks: int = 1, seed: int = 7) -> list[Walk]:
    """``n_walks`` simulated walks of room ``k`` of the complex family.

    The first is in the room frame; every other one in a frame of its own (rotated and shifted), as
    walks of different phones are.
    """
    s = make_sample(k, SampleSpec(family="complex", seed=seed, walks_per_room=n_walks))
    out = [s.walks[0]]
    for j, w in enumerate(s.walks[1:], start=1):
        a = 0.7 * j + 0.1 * k
        rot = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        out.append(Walk(w.t_s, w.xy_m @ rot.T + np.array([3.0 * j, -2.0 * j])))
    return out


def make_inbox(
    root: Path, rooms: dict[str, int], seed: int = 7, broken: dict[str, str] | None = None
) -> Path:
    """An inbox with ``rooms[name]`` walk CSVs per room, and broken files (name -> room) when asked."""
    for k, (name, n_walks) in enumerate(sorted(rooms.items())):
        d = root / name
        d.mkdir(parents=True, exist_ok=True)
        for j, w in enumerate(room_walks(k, n_walks, seed)):
            write_walk_csv(w, d / f"walk-{j + 1}.csv")
    for fname, room in (broken or {}).items():
        d = root / room
        d.mkdir(parents=True, exist_ok=True)
        (d / fname).write_bytes(BROKEN[fname])
    return root
