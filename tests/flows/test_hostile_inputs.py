"""Hostile inputs in the inbox: each is quarantined with its reason, and nothing else is hurt (#18).

One inbox holds every case, each in a room of its own beside a good walk sorted after it; ``w2m
nightly`` runs on it once per database (SQLite and PostgreSQL) and must exit 0, print every reason,
store the good walks, and leave no orphan blob. The limits themselves and the bounded JSON side-cars
are tested on small inputs below (hypothesis for arbitrary bytes), and so is the retry rule.
"""

from __future__ import annotations

import gzip
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from flows.cli import app
from flows.common import is_transient
from storage.blobs import sha256_hex
from storage.inbox import InboxFile, clean_text, read_contributor, read_room_meta
from storage.repository import Repository
from storage.settings import StorageSettings
from tests.flows.helpers import room_walks
from w2m_core.errors import RecordingError
from w2m_core.recordings import (
    DEFAULT_READ_LIMITS,
    ReadLimits,
    RecordingTooLargeError,
    check_recording_limits,
    write_walk_csv,
)
from w2m_core.types import Walk

runner = CliRunner()
LONG_KEY = "k" * 250


@dataclass(frozen=True)
class Case:
    """A hostile file: its room, its name (bytes: it may not be UTF-8) and what its reason says."""

    room: bytes
    name: bytes
    reason: str


def _write_gzip_zeros(path: Path, n_bytes: int) -> None:
    """A gzip file of ``n_bytes`` zeros, written a chunk at a time (small on disk, nothing in memory)."""
    chunk = bytes(1 << 20)
    with gzip.open(path, "wb", compresslevel=1) as fz:
        for _ in range(n_bytes // len(chunk)):
            fz.write(chunk)


def _write_many_rows(path: Path, n_rows: int) -> None:
    """A gzipped walk CSV of ``n_rows`` valid-looking rows (time going forward, a slow straight walk)."""
    t = np.arange(n_rows, dtype=np.int64)
    with gzip.open(path, "wb", compresslevel=1) as fz:
        fz.write(b"t_s,x_m,y_m\n")
        for k in range(0, n_rows, 500_000):
            part = t[k : k + 500_000]
            fz.write("".join(f"{i / 100},{i / 1000},0\n" for i in part.tolist()).encode())


def _long_walk(duration_s: float) -> Walk:
    t = np.arange(0.0, duration_s, 1.0)
    a = t / 60.0
    return Walk(t, np.stack([5 + 3 * np.cos(a), 5 + 3 * np.sin(a)], axis=1))


def _mkdir(root: Path, room: bytes) -> Path:
    d = Path(os.fsdecode(os.path.join(os.fsencode(root), room)))
    d.mkdir(parents=True, exist_ok=True)
    return d


def _file(room_dir: Path, name: bytes) -> Path:
    return Path(os.fsdecode(os.path.join(os.fsencode(room_dir), name)))


def _write_walk_as(walk: Walk, room_dir: Path, name: bytes) -> None:
    """A walk CSV under a name that may not be UTF-8 (Arrow cannot open such a path: renamed after)."""
    tmp = write_walk_csv(walk, room_dir.parent / ".tmp-walk.csv")
    os.rename(os.fsencode(tmp), os.path.join(os.fsencode(room_dir), name))


@pytest.fixture(scope="module")
def hostile_inbox(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, list[Case], dict[str, str]]:
    """The inbox (never modified by a run, so both databases read the same one), its cases, and
    each good walk's sha256 -> room key."""
    root = tmp_path_factory.mktemp("hostile") / "inbox"
    cases: list[Case] = []
    good: dict[str, str] = {}
    walks = iter(w for k in range(13) for w in room_walks(k))

    def room(key: bytes, bad: bytes, reason: str, with_good: bool = True) -> Path:
        d = _mkdir(root, key)
        cases.append(Case(key, bad, reason))
        if with_good:
            _write_walk_as(next(walks), d, b"z-good.csv")
            good[sha256_hex(_file(d, b"z-good.csv").read_bytes())] = os.fsdecode(key)
        return d

    d = room(b"bomb", b"a-bomb.txt.gz", "decompresses to more than 256 MiB")
    _write_gzip_zeros(d / "a-bomb.txt.gz", 300 << 20)
    d = room(b"rows", b"a-rows.csv.gz", "more than 2000000 rows")
    _write_many_rows(d / "a-rows.csv.gz", DEFAULT_READ_LIMITS.max_rows + 10)
    d = room(b"long", b"a-long.csv", "lasts 241.0 min, more than 240 min")
    write_walk_csv(_long_walk(DEFAULT_READ_LIMITS.max_duration_s + 60), d / "a-long.csv")
    d = room(b"nested-meta", b"a-nested.csv", "nested deeper than 32")
    write_walk_csv(_long_walk(60.0), d / "a-nested.csv")
    (d / "a-nested.csv.meta.json").write_text("[" * 60_000)  # under 64 KiB: its depth is refused
    d = room(b"big-meta", b"a-big.csv", "larger than 64 KiB")
    write_walk_csv(_long_walk(70.0), d / "a-big.csv")
    (d / "a-big.csv.meta.json").write_text(json.dumps({"contributor": "x", "pad": "p" * 70_000}))
    d = room(b"nul-header", b"a-nul.csv", r"found: t_s,x\x00_m,y_m")
    (d / "a-nul.csv").write_bytes(b"t_s,x\x00_m,y_m\n0,0,0\n1,1,1\n")
    d = room(b"bad-name", b"a-\xff.csv", "not valid UTF-8")
    _write_walk_as(_long_walk(80.0), d, b"a-\xff.csv")
    d = room(LONG_KEY.encode(), b"a.csv", "room key (the folder name) has 250 characters", with_good=False)
    write_walk_csv(_long_walk(90.0), d / "a.csv")
    d = room(b"room-\xfe", b"a.csv", "folder name is not valid UTF-8", with_good=False)
    _write_walk_as(_long_walk(100.0), d, b"a.csv")
    # a bad room.json is ignored with a warning: the room's recordings still land (reason: None)
    for key, text in [
        ("nested-room", "[" * 100_000),
        ("deep-room", "[" * 60_000),
        ("big-room", json.dumps({"site": "S", "building": "B", "pad": "p" * 70_000})),
        ("nul-room", json.dumps({"site": "S\u0000", "building": "B"})),
        ("long-site", json.dumps({"site": "s" * 250, "building": "B"})),
    ]:
        d = _mkdir(root, key.encode())
        (d / "room.json").write_text(text)
        p = write_walk_csv(next(walks), d / "z-good.csv")
        good[sha256_hex(p.read_bytes())] = key
    return root, cases, good


@pytest.mark.usefixtures("prefect_api")
def test_nightly_quarantines_every_hostile_file_and_lands_the_good_ones(
    hostile_inbox: tuple[Path, list[Case], dict[str, str]], run_settings: StorageSettings
) -> None:
    inbox, cases, good = hostile_inbox
    r = runner.invoke(app, ["nightly", str(inbox)])
    assert r.exit_code == 0, r.output
    quarantined_lines = [line for line in r.output.splitlines() if line.startswith("quarantined ")]
    assert len(quarantined_lines) == len(cases), r.output
    with Repository.open(run_settings) as repo:
        held = {q.sha256: q for q in repo.quarantined_recordings()}
        assert len(held) == len(cases)
        for case in cases:
            sha = sha256_hex(_file(_mkdir(inbox, case.room), case.name).read_bytes())
            q = held[sha]
            assert q.error is not None and case.reason in q.error, (case, q.error)
            assert "\n" not in q.error and "\x00" not in q.error and len(q.error) <= 1000
            assert any(case.reason in line for line in quarantined_lines), (case, r.output)
        for sha, key in good.items():
            (rec,) = [x for x in repo.recordings_of_room(key) if x.sha256 == sha]
            assert rec.status == "accepted", (key, rec.error)
            assert repo.walks_of_room(key), key
            assert repo.current_plan(key) is not None, key
        for key in ("nested-room", "deep-room", "big-room", "nul-room", "long-site"):
            assert repo.get_room(key).site is None  # its room.json was ignored, with a warning
            assert f"warning, room {key}: " in r.output and "room.json" in r.output, (key, r.output)
        assert repo.sweep_blobs(dry_run=True).orphans == ()
        assert repo.sweep_blobs(dry_run=True).missing == ()
        assert repo.counts()["recordings"] == len(cases) + len(good)
    # a second run finds nothing new and fails nothing
    r = runner.invoke(app, ["nightly", str(inbox)])
    assert r.exit_code == 0, r.output
    assert not [line for line in r.output.splitlines() if line.startswith(("quarantined ", "failed "))]


@pytest.mark.usefixtures("prefect_api")
def test_the_flow_takes_its_limits_as_a_parameter(tmp_path: Path, w2m_env: Path) -> None:
    from flows.ingest import ingest

    d = tmp_path / "inbox" / "room-a"
    d.mkdir(parents=True)
    write_walk_csv(_long_walk(50.0), d / "a.csv")
    url = f"sqlite:///{tmp_path / 'plans.db'}"
    s = ingest(str(tmp_path / "inbox"), url, str(tmp_path / "blobs"), limits=ReadLimits(max_rows=20))
    assert (s.n_quarantined, s.n_failed) == (1, 0)
    assert "more than 20 rows (ReadLimits.max_rows" in s.quarantined[str(d / "a.csv")]


@pytest.mark.usefixtures("prefect_api")
def test_a_file_over_the_size_limit_is_quarantined_without_loading_it(tmp_path: Path, w2m_env: Path) -> None:
    import flows.ingest as ingest_module
    from storage.blobs import LocalBlobStore, sha256_hex

    d = tmp_path / "inbox" / "room-a"
    d.mkdir(parents=True)
    write_walk_csv(_long_walk(50.0), d / "a.csv")  # about 2 KiB
    big = d / "b.csv"
    big.write_bytes(b"t_s,x_m,y_m\n" + b"".join(b"%d,0,0\n" % i for i in range(20_000)))
    url, blobs = f"sqlite:///{tmp_path / 'plans.db'}", tmp_path / "blobs"
    limits = ReadLimits(max_decompressed_bytes=64 << 10)
    s = ingest_module.ingest(str(tmp_path / "inbox"), url, str(blobs), limits=limits)
    assert (s.n_ingested, s.n_quarantined, s.n_failed) == (1, 1, 0)
    why = s.quarantined[str(big)]
    assert why.startswith("RecordingTooLargeError: ") and "more than 64 KiB" in why
    assert f"{big.stat().st_size} bytes" in why
    assert LocalBlobStore(blobs).get(sha256_hex(big.read_bytes())) == big.read_bytes()
    again = ingest_module.ingest(str(tmp_path / "inbox"), url, str(blobs), limits=limits)
    assert (again.n_skipped, again.n_ingested, again.n_quarantined) == (2, 0, 0)
    assert sum(1 for p in blobs.rglob("*") if p.is_file()) == 2


def test_the_gzip_bomb_is_stopped_while_decompressing(tmp_path: Path) -> None:
    p = tmp_path / "bomb.txt.gz"
    _write_gzip_zeros(p, 64 << 20)
    limits = ReadLimits(max_decompressed_bytes=1 << 20)
    with pytest.raises(RecordingTooLargeError, match=r"decompresses to more than 1 MiB.*split the recording"):
        check_recording_limits(p, limits)
    check_recording_limits(p, ReadLimits(max_decompressed_bytes=65 << 20, max_rows=10))


def test_the_readers_gunzip_within_the_limit(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    import w2m_core.recordings._file_io as file_io
    from w2m_core.recordings import read_android_log

    p = tmp_path / "bomb.txt.gz"
    _write_gzip_zeros(p, 8 << 20)
    monkeypatch.setattr(file_io, "DEFAULT_READ_LIMITS", ReadLimits(max_decompressed_bytes=1 << 20))
    with pytest.raises(RecordingTooLargeError, match="decompresses to more than 1 MiB"):
        read_android_log(p)


@pytest.mark.parametrize("gz", [False, True])
def test_rows_and_bytes_of_a_table_are_limited(tmp_path: Path, gz: bool) -> None:
    p = tmp_path / ("walk.csv.gz" if gz else "walk.csv")
    body = b"t_s,x_m,y_m\n" + b"".join(b"%d,0,0\n" % i for i in range(1000))
    p.write_bytes(gzip.compress(body) if gz else body)
    check_recording_limits(p, ReadLimits(max_rows=1001))
    with pytest.raises(RecordingTooLargeError, match=r"more than 1000 rows.*split the recording"):
        check_recording_limits(p, ReadLimits(max_rows=1000))
    with pytest.raises(RecordingTooLargeError, match="more than 1 KiB"):
        check_recording_limits(p, ReadLimits(max_decompressed_bytes=1024))


def test_rows_of_a_parquet_file_are_limited(tmp_path: Path) -> None:
    from w2m_core.recordings import write_walk_parquet

    p = write_walk_parquet(_long_walk(100.0), tmp_path / "walk.parquet")
    check_recording_limits(p, ReadLimits(max_rows=100))
    with pytest.raises(RecordingTooLargeError, match="more than 99 rows"):
        check_recording_limits(p, ReadLimits(max_rows=99))


def _inbox_file(tmp_path: Path, name: str = "walk.csv") -> InboxFile:
    d = tmp_path / "room"
    d.mkdir(exist_ok=True)
    (d / name).write_bytes(b"t_s,x_m,y_m\n")
    return InboxFile(str(d / name), "room", name, 12)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.binary(max_size=300) | st.text(max_size=200).map(str.encode))
def test_any_bytes_as_room_json_give_a_room_meta_or_a_recording_error(tmp_path: Path, data: bytes) -> None:
    f = _inbox_file(tmp_path)
    (tmp_path / "room" / "room.json").write_bytes(data)
    try:
        meta, why = read_room_meta(f), ""
    except RecordingError as exc:
        meta, why = None, str(exc)
    if meta is None:
        assert "room.json" in why
        return
    for s in (meta.site, meta.building):
        assert s is None or (0 < len(s) <= 200 and s.isprintable())


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    data=st.binary(max_size=300)
    | st.dictionaries(st.just("contributor"), st.text(max_size=50) | st.integers()).map(
        lambda d: json.dumps(d).encode()
    )
)
def test_any_bytes_as_meta_json_give_a_contributor_or_a_recording_error(tmp_path: Path, data: bytes) -> None:
    f = _inbox_file(tmp_path)
    (tmp_path / "room" / "walk.csv.meta.json").write_bytes(data)
    try:
        who, why = read_contributor(f), ""
    except RecordingError as exc:
        who, why = "", str(exc)
    if not who:
        assert "meta.json" in why
        return
    assert who and who.encode("utf-8")  # storable: no lone surrogates


@pytest.mark.parametrize(
    "text",
    ["[" * 100_000, "{" * 40 + "}" * 40, json.dumps({"contributor": "x" * 70_000}), '"\\ud800"'],
)
def test_nested_oversized_or_unstorable_json_is_a_recording_error(tmp_path: Path, text: str) -> None:
    f = _inbox_file(tmp_path)
    (tmp_path / "room" / "walk.csv.meta.json").write_text(text)
    (tmp_path / "room" / "room.json").write_text(text)
    with pytest.raises(RecordingError, match=r"meta\.json"):
        read_contributor(f)
    with pytest.raises(RecordingError, match=r"room\.json"):
        read_room_meta(f)


@given(st.text(max_size=3000))
def test_clean_text_is_one_storable_line(text: str) -> None:
    out = clean_text(text)
    assert len(out) <= 1000 and out.isprintable()
    out.encode("utf-8")  # no lone surrogates


def test_database_data_and_integrity_errors_are_not_transient() -> None:
    from sqlalchemy.exc import DataError, IntegrityError, OperationalError

    assert not is_transient(DataError("INSERT", {}, Exception("NUL")))
    assert not is_transient(IntegrityError("INSERT", {}, Exception("dup")))
    assert is_transient(OperationalError("SELECT", {}, Exception("connection refused")))
    assert not is_transient(RecordingTooLargeError("x"))
    from w2m_core.errors import StorageError, StorageSettingsError

    assert is_transient(StorageError("blob store full")) and not is_transient(
        StorageSettingsError("no folder")
    )


@pytest.mark.usefixtures("prefect_api")
def test_links_and_pipes_in_the_inbox_are_reported_and_never_followed(tmp_path: Path, w2m_env: Path) -> None:
    from flows.ingest import ingest

    inbox = tmp_path / "inbox"
    (inbox / "room-a").mkdir(parents=True)
    write_walk_csv(_long_walk(50.0), inbox / "room-a" / "good.csv")
    secret = tmp_path / "elsewhere.csv"  # a file outside the inbox, readable by the ingest process
    write_walk_csv(_long_walk(60.0), secret)
    (inbox / "room-a" / "link.csv").symlink_to(secret)
    (inbox / "room-a" / "dangling.csv").symlink_to(tmp_path / "missing.csv")
    os.mkfifo(inbox / "room-a" / "pipe.csv")
    (inbox / "room-b").symlink_to(inbox / "room-a", target_is_directory=True)
    url = f"sqlite:///{tmp_path / 'plans.db'}"
    s = ingest(str(inbox), url, str(tmp_path / "blobs"))
    assert (s.n_files, s.n_ingested, s.n_quarantined, s.n_failed) == (1, 1, 0, 0)
    links = [str(inbox / "room-a" / n) for n in ("link.csv", "dangling.csv")] + [str(inbox / "room-b")]
    assert sorted(s.not_read) == sorted([*links, str(inbox / "room-a" / "pipe.csv")])
    assert all("a symbolic link" in s.not_read[u] and "never follows links" in s.not_read[u] for u in links)
    assert "not a regular file" in s.not_read[str(inbox / "room-a" / "pipe.csv")]
    assert (
        sum(1 for p in (tmp_path / "blobs").rglob("*") if p.is_file()) == 1
    )  # the link's target is not kept
