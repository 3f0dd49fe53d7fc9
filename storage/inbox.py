"""The inbox: where uploaded recordings land before the ingest flow takes them.

Layout (a local folder or any fsspec URL, for example ``s3://bucket/inbox``)::

    INBOX/
      <room_key>/                 one folder per room
        room.json                 optional: {"site": ..., "building": ...,
                                             "anchor_lon_deg": ..., "anchor_lat_deg": ..., "heading_deg": ...}
        <recording>               a walk CSV / Parquet, an Android log (.txt, .txt.gz), an IMU table
        <recording>.meta.json     optional: {"contributor": "<device id or name>"}
      <room_key>.csv              a room with one walk file straight in the inbox

Files and folders whose name starts with ``.`` or ``_`` are ignored, and so are the ``*.json``
side-cars. A recording is identified by the sha256 of its bytes, so a renamed or re-uploaded file is
the same recording; the inbox itself is never modified.
"""

from __future__ import annotations

import json
import os
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any

import fsspec

from w2m_core.errors import InvalidInputError, RecordingError, StorageError
from w2m_core.geo import Georeference

__all__ = [
    "ANONYMOUS",
    "InboxFile",
    "RoomMeta",
    "local_copy",
    "read_bytes",
    "read_contributor",
    "read_room_meta",
    "scan_inbox",
]

ANONYMOUS = "anonymous"
"""The contributor of a recording without a ``.meta.json`` side-car."""

_ROOM_META = "room.json"


@dataclass(frozen=True, slots=True)
class InboxFile:
    """One recording in the inbox.

    Attributes
    ----------
    url : where it is (a local path or a URL of the inbox's file system).
    room_key : the room it belongs to (its folder's name, or the file's stem for a top-level file).
    name : the file name.
    size_bytes : its size when scanned.
    """

    url: str
    room_key: str
    name: str
    size_bytes: int


@dataclass(frozen=True, slots=True)
class RoomMeta:
    """What ``room.json`` says about a room (all optional)."""

    site: str | None = None
    building: str | None = None
    georef: Georeference | None = None


def _fs(inbox: str) -> tuple[fsspec.AbstractFileSystem, str]:
    try:
        fs, root = fsspec.core.url_to_fs(inbox)
    except (ValueError, ImportError) as exc:
        raise InvalidInputError(
            f"inbox {inbox!r}: cannot open it ({exc}); give a folder or fsspec URL"
        ) from exc
    return fs, str(root).rstrip("/")


def _ignored(name: str) -> bool:
    return name.startswith((".", "_")) or name.endswith(".json")


def scan_inbox(inbox: str | os.PathLike[str]) -> list[InboxFile]:
    """The recordings in ``inbox``, sorted by room key and name.

    Raises
    ------
    InvalidInputError
        The inbox does not exist or is not a folder.
    """
    url = os.fspath(inbox)
    fs, root = _fs(url)
    if not fs.isdir(root):
        raise InvalidInputError(f"inbox {url!r} is not a folder; create it or check W2M_INBOX")
    out: list[InboxFile] = []
    for info in fs.ls(root, detail=True):
        path = str(info["name"]).rstrip("/")
        name = PurePosixPath(path).name
        if _ignored(name):
            continue
        if info["type"] == "directory":
            for sub in fs.ls(path, detail=True):
                sub_path = str(sub["name"]).rstrip("/")
                sub_name = PurePosixPath(sub_path).name
                if sub["type"] == "file" and not _ignored(sub_name):
                    out.append(InboxFile(_url(fs, sub_path), name, sub_name, int(sub.get("size") or 0)))
        elif info["type"] == "file":
            stem = name.split(".", 1)[0]
            out.append(InboxFile(_url(fs, path), stem, name, int(info.get("size") or 0)))
    return sorted(out, key=lambda f: (f.room_key, f.name))


def _url(fs: fsspec.AbstractFileSystem, path: str) -> str:
    protocol = fs.protocol if isinstance(fs.protocol, str) else fs.protocol[0]
    return path if protocol in ("file", "local") else f"{protocol}://{path}"


def read_bytes(file: InboxFile) -> bytes:
    """The bytes of an inbox file.

    Raises
    ------
    StorageError
        It cannot be read (gone, permissions, the file system failed); worth a retry.
    """
    fs, path = _fs(file.url)
    try:
        data: bytes = fs.cat_file(path)
    except OSError as exc:
        raise StorageError(f"{file.url}: cannot read it ({exc})") from exc
    return data


@contextmanager
def local_copy(file: InboxFile, data: bytes) -> Iterator[Path]:
    """A local path with the file's name and these bytes (the file itself when it is local)."""
    fs, path = _fs(file.url)
    protocol = fs.protocol if isinstance(fs.protocol, str) else fs.protocol[0]
    if protocol in ("file", "local"):
        yield Path(path)
        return
    with tempfile.TemporaryDirectory(prefix="w2m-inbox-") as tmp:
        p = Path(tmp) / file.name
        p.write_bytes(data)
        yield p


def _read_json(fs: fsspec.AbstractFileSystem, path: str) -> dict[str, Any] | None:
    if not fs.exists(path):
        return None
    try:
        obj = json.loads(fs.cat_file(path).decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RecordingError(f"{path}: not valid JSON ({exc}); fix or remove the side-car") from exc
    if not isinstance(obj, dict):
        raise RecordingError(f"{path}: expected a JSON object")
    return obj


def read_contributor(file: InboxFile) -> str:
    """The contributor named by the file's ``.meta.json`` side-car, or :data:`ANONYMOUS`."""
    fs, path = _fs(file.url)
    meta = _read_json(fs, path + ".meta.json")
    if meta is None:
        return ANONYMOUS
    who = meta.get("contributor")
    if not isinstance(who, str) or not who:
        raise RecordingError(f"{path}.meta.json: 'contributor' must be a non-empty string")
    return who


def read_room_meta(file: InboxFile) -> RoomMeta:
    """What the ``room.json`` beside the file says about its room (empty for a top-level file)."""
    fs, path = _fs(file.url)
    parent = str(PurePosixPath(path).parent)
    if PurePosixPath(parent).name != file.room_key:
        return RoomMeta()
    meta = _read_json(fs, f"{parent}/{_ROOM_META}")
    if meta is None:
        return RoomMeta()
    site, building = meta.get("site"), meta.get("building")
    georef = None
    if meta.get("anchor_lon_deg") is not None or meta.get("anchor_lat_deg") is not None:
        try:
            georef = Georeference(
                float(meta["anchor_lon_deg"]),
                float(meta["anchor_lat_deg"]),
                float(meta.get("heading_deg", 0.0)),
            )
        except (KeyError, TypeError, ValueError) as exc:
            raise RecordingError(
                f"{parent}/{_ROOM_META}: anchor_lon_deg, anchor_lat_deg (and heading_deg) must be numbers"
            ) from exc
    return RoomMeta(
        site=str(site) if site is not None else None,
        building=str(building) if building is not None else None,
        georef=georef,
    )
