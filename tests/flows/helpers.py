"""Inboxes of simulated rooms for the flow tests (deterministic)."""

from __future__ import annotations

import contextlib
import gzip
import os
import signal
import socket
import sqlite3
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from w2m_core.recordings import write_walk_csv
from w2m_core.synth.dataset import SampleSpec, make_sample_with_long_walks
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
    spec = SampleSpec(family="complex", seed=seed, walks_per_room=n_walks)
    s = make_sample_with_long_walks(k, spec, 10.0)  # a few simulated visits are too short to ingest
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


class TcpProxy:
    """A loopback TCP proxy to a real server that can be taken down and brought back (a database outage).

    ``down()`` closes the listening socket and every open connection, so new connections are refused
    and open ones break, as when a database server restarts; ``up()`` listens again on the same port.
    """

    def __init__(self, target_host: str, target_port: int) -> None:
        self.target = (target_host, target_port)
        with socket.socket() as probe:
            probe.bind(("127.0.0.1", 0))
            self.port = int(probe.getsockname()[1])
        self._lock = threading.Lock()
        self._conns: list[socket.socket] = []
        self._listener: socket.socket | None = None
        self.up()

    def up(self) -> None:
        s = socket.socket()
        s.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        s.bind(("127.0.0.1", self.port))
        s.listen(64)
        self._listener = s
        threading.Thread(target=self._accept, args=(s,), daemon=True).start()

    def down(self) -> None:
        with self._lock:
            socks = ([self._listener] if self._listener is not None else []) + self._conns
            self._listener = None
            self._conns = []
        for s in socks:
            _hang_up(s)

    def _accept(self, listener: socket.socket) -> None:
        while True:
            try:
                client, _ = listener.accept()
            except OSError:
                return
            try:
                server = socket.create_connection(self.target)
            except OSError:
                _hang_up(client)
                continue
            with self._lock:
                current = self._listener is listener
                if current:
                    self._conns += [client, server]
            if not current:  # taken down while this connection was being set up: it breaks too
                _hang_up(client)
                _hang_up(server)
                return
            for a, b in ((client, server), (server, client)):
                threading.Thread(target=self._pipe, args=(a, b), daemon=True).start()

    @staticmethod
    def _pipe(a: socket.socket, b: socket.socket) -> None:
        try:
            while data := a.recv(65536):
                b.sendall(data)
        except OSError:
            pass
        finally:
            # shut down before closing: a bare close() neither wakes the other pipe's recv() nor
            # tells the far end, which would then wait for an answer forever
            _hang_up(a)
            _hang_up(b)


def _hang_up(s: socket.socket) -> None:
    """Shut a socket down both ways (waking any thread blocked on it, telling its peer) and close it."""
    with contextlib.suppress(OSError):
        s.shutdown(socket.SHUT_RDWR)
    with contextlib.suppress(OSError):
        s.close()


W2M = str(Path(sys.executable).with_name("w2m"))
"""The venv's ``w2m`` command."""


def count_rows(db: Path, table: str) -> int:
    """Rows of ``table`` in the SQLite file ``db``, read-only (0 before the table exists)."""
    try:
        with sqlite3.connect(f"file:{db}?mode=ro", uri=True, timeout=5) as c:
            return int(c.execute(f"SELECT count(*) FROM {table}").fetchone()[0])
    except sqlite3.OperationalError:  # not created yet
        return 0


def run_w2m_and_kill(args: list[str], db: Path, table: str, at_least: int) -> int:
    """Run ``w2m ARGS`` on the session's Prefect server and SIGKILL it (and its children) once ``table`` has ``at_least`` rows; its pid."""
    from prefect.settings import PREFECT_API_URL

    env = {**os.environ, "PREFECT_API_URL": str(PREFECT_API_URL.value())}  # the session's test server
    proc = subprocess.Popen(
        [W2M, *args], env=env, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    )
    try:
        deadline = time.monotonic() + 300
        while count_rows(db, table) < at_least:
            assert proc.poll() is None, "the run ended before it could be killed"
            assert time.monotonic() < deadline
            time.sleep(0.005)
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
        return proc.pid
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
