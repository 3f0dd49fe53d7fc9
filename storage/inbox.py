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

Whatever the inbox holds is read within bounds (:class:`~w2m_core.recordings.ReadLimits`): a
side-car over ``max_json_bytes`` or nested deeper than ``max_json_depth`` is a
:class:`~w2m_core.errors.RecordingError`, and so are strings the database cannot store. Folder and
file names that cannot be stored (not UTF-8, control characters, a room key over 200 characters) are
named by :func:`room_key_problem` and :func:`name_problem`, and every text meant for a report or the
database goes through :func:`clean_text`.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
import unicodedata
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path, PurePosixPath
from typing import Any, BinaryIO

import fsspec

from w2m_core.errors import InvalidInputError, RecordingError, StorageError
from w2m_core.geo import Georeference
from w2m_core.recordings import DEFAULT_READ_LIMITS, ReadLimits, RecordingTooLargeError, size_text

__all__ = [
    "ANONYMOUS",
    "MAX_NAME_CHARS",
    "MAX_TEXT_CHARS",
    "InboxFile",
    "RoomMeta",
    "clean_text",
    "file_sha256",
    "file_size",
    "local_copy",
    "name_problem",
    "open_file",
    "read_contributor",
    "read_room_meta",
    "room_key_problem",
    "scan_inbox",
    "scan_inbox_entries",
    "stored_room_key",
]

ANONYMOUS = "anonymous"
"""The contributor of a recording without a ``.meta.json`` side-car."""

_ROOM_META = "room.json"
_CHUNK_BYTES = 4 << 20

MAX_NAME_CHARS = 200
"""The longest room key, site or building name (the database's ``VARCHAR(200)``)."""

MAX_TEXT_CHARS = 1000
"""The longest reason kept for a quarantined file or shown in a report (longer ones are cut)."""


def clean_text(text: str, max_chars: int = MAX_TEXT_CHARS) -> str:
    r"""``text`` as one printable line that every database and report can store, cut to ``max_chars``.

    Line breaks and other white space become a space; other control characters (NUL ...) and lone
    surrogates become escapes: ``\x00``, and ``\xff`` for a byte of a file name that is not UTF-8
    (Python's ``surrogateescape``). A text cut short ends with ``…``.

    >>> clean_text("bad\x00header\nline 2 \udcff.csv")
    'bad\\x00header line 2 \\xff.csv'
    """
    out: list[str] = []
    for c in text:
        if c.isprintable():
            out.append(c)
        elif c.isspace():
            out.append(" ")
        elif 0xDC80 <= ord(c) <= 0xDCFF:  # a byte that was not UTF-8, from os.fsdecode
            out.append(f"\\x{ord(c) - 0xDC00:02x}")
        else:
            out.append(c.encode("unicode_escape", "backslashreplace").decode("ascii"))
    line = "".join(out)
    return line if len(line) <= max_chars else line[: max_chars - 1] + "…"


def _unstorable(text: str) -> str | None:
    """What makes ``text`` unfit for a name in the database (not UTF-8, control characters), or None."""
    try:
        text.encode("utf-8")
    except UnicodeEncodeError:
        return "is not valid UTF-8"
    if any(unicodedata.category(c) == "Cc" for c in text):
        return "holds control characters (NUL, line breaks ...)"
    return None


def room_key_problem(room_key: str) -> str | None:
    """Why ``room_key`` (a folder name) cannot be a room key, in the user's words; None when it can."""
    why = _unstorable(room_key)
    if why is not None:
        return f"the folder name {why}; rename the folder"
    if len(room_key) > MAX_NAME_CHARS:
        return (
            f"the room key (the folder name) has {len(room_key)} characters, more than {MAX_NAME_CHARS}; "
            "rename the folder"
        )
    if not room_key:
        return "the room key (the folder name) is empty; rename the folder"
    return None


def stored_room_key(room_key: str) -> str:
    """The key under which the files of an unusable room key are kept quarantined.

    ``room_key`` itself when it is usable; otherwise ``_`` (no inbox folder starts with it), the
    key's first characters made printable, ``~`` and 16 hex digits of its sha256, so that two
    unusable folders never share a room.
    """
    if room_key_problem(room_key) is None:
        return room_key
    digest = hashlib.sha256(room_key.encode("utf-8", "surrogatepass")).hexdigest()[:16]
    return f"_{clean_text(room_key, 150)}~{digest}"


def name_problem(name: str) -> str | None:
    """Why a file name cannot be kept (not UTF-8, control characters), in the user's words; None if it can."""
    why = _unstorable(name)
    return None if why is None else f"the file name {why}; rename the file"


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
    """The recordings in ``inbox``, sorted by room key and name (:func:`scan_inbox_entries`, its files).

    Raises
    ------
    InvalidInputError
        The inbox does not exist or is not a folder.
    """
    return scan_inbox_entries(inbox)[0]


def _not_regular(info: dict[str, Any]) -> str:
    what = "a symbolic link" if info.get("islink") else "not a regular file (a pipe, socket or device)"
    return (
        f"not read: {what}; walk2map reads regular files only and never follows links: "
        "put the file itself in the inbox"
    )


def scan_inbox_entries(inbox: str | os.PathLike[str]) -> tuple[list[InboxFile], dict[str, str]]:
    """The recordings in ``inbox`` (sorted by room key and name), and the entries not read, in one listing.

    Only regular files and folders are read: a symbolic link is never followed (it could point
    anywhere the ingest process may read), and a FIFO, socket or device has no bytes of its own to
    keep. Those are returned by URL with why (printable). Ignored names (leading ``.`` or ``_``,
    side-cars) are in neither.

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
    skipped: dict[str, str] = {}
    for info in fs.ls(root, detail=True):
        path = str(info["name"]).rstrip("/")
        name = PurePosixPath(path).name
        if _ignored(name):
            continue
        if info["type"] == "directory":
            for sub in fs.ls(path, detail=True):
                sub_path = str(sub["name"]).rstrip("/")
                sub_name = PurePosixPath(sub_path).name
                if _ignored(sub_name) or sub["type"] == "directory":
                    continue
                if sub["type"] == "file":
                    out.append(InboxFile(_url(fs, sub_path), name, sub_name, int(sub.get("size") or 0)))
                else:
                    skipped[clean_text(_url(fs, sub_path))] = _not_regular(sub)
        elif info["type"] == "file":
            stem = name.split(".", 1)[0]
            out.append(InboxFile(_url(fs, path), stem, name, int(info.get("size") or 0)))
        else:
            skipped[clean_text(_url(fs, path))] = _not_regular(info)
    return sorted(out, key=lambda f: (f.room_key, f.name)), skipped


def _url(fs: fsspec.AbstractFileSystem, path: str) -> str:
    protocol = fs.protocol if isinstance(fs.protocol, str) else fs.protocol[0]
    return path if protocol in ("file", "local") else f"{protocol}://{path}"


def file_size(file: InboxFile) -> int:
    """The size of an inbox file in bytes, without reading it.

    Raises
    ------
    StorageError
        It cannot be reached (gone, permissions, the file system failed); worth a retry.
    """
    fs, path = _fs(file.url)
    try:
        return int(fs.size(path))
    except OSError as exc:
        raise StorageError(f"{file.url}: cannot read it ({exc})") from exc


@contextmanager
def open_file(file: InboxFile) -> Iterator[BinaryIO]:
    """An inbox file opened for reading bytes (read it a chunk at a time).

    Raises
    ------
    StorageError
        It cannot be opened or read; worth a retry.
    """
    fs, path = _fs(file.url)
    try:
        fh = fs.open(path, "rb")
    except OSError as exc:
        raise StorageError(f"{file.url}: cannot read it ({exc})") from exc
    with fh:
        yield fh


def file_sha256(file: InboxFile) -> str:
    """The sha256 of an inbox file (lowercase hex), read a chunk at a time.

    Raises
    ------
    StorageError
        It cannot be read; worth a retry.
    """
    digest = hashlib.sha256()
    with open_file(file) as fh:
        try:
            while chunk := fh.read(_CHUNK_BYTES):
                digest.update(chunk)
        except OSError as exc:
            raise StorageError(f"{file.url}: cannot read it ({exc})") from exc
    return digest.hexdigest()


@contextmanager
def local_copy(file: InboxFile) -> Iterator[Path]:
    """A local path of the file: the file itself when it is local, else a temporary copy (streamed).

    Raises
    ------
    StorageError
        It cannot be read, or the copy cannot be written; worth a retry.
    """
    fs, path = _fs(file.url)
    protocol = fs.protocol if isinstance(fs.protocol, str) else fs.protocol[0]
    if protocol in ("file", "local"):
        yield Path(path)
        return
    with tempfile.TemporaryDirectory(prefix="w2m-inbox-") as tmp:
        p = Path(tmp) / file.name
        with open_file(file) as fh:
            try:
                with open(p, "wb") as out:
                    shutil.copyfileobj(fh, out, _CHUNK_BYTES)
            except OSError as exc:
                raise StorageError(f"{file.url}: cannot copy it to {tmp} ({exc})") from exc
        yield p


def _json_too_deep(text: str, max_depth: int) -> bool:
    """Whether arrays and objects in ``text`` nest deeper than ``max_depth`` (strings skipped)."""
    depth = 0
    in_string = escaped = False
    for c in text:
        if in_string:
            if escaped:
                escaped = False
            elif c == "\\":
                escaped = True
            elif c == '"':
                in_string = False
        elif c == '"':
            in_string = True
        elif c in "[{":
            depth += 1
            if depth > max_depth:
                return True
        elif c in "]}":
            depth -= 1
    return False


def _read_json(fs: fsspec.AbstractFileSystem, path: str, limits: ReadLimits) -> dict[str, Any] | None:
    """The JSON object of a side-car, or None when there is none; read within ``limits``."""
    where = clean_text(path)
    if not fs.exists(path):
        return None
    too_big = RecordingTooLargeError(
        f"{where}: larger than {size_text(limits.max_json_bytes)} (ReadLimits.max_json_bytes); "
        "a side-car holds a few names: fix or remove it"
    )
    try:
        if int(fs.size(path) or 0) > limits.max_json_bytes:
            raise too_big
        with fs.open(path, "rb") as fh:
            raw: bytes = fh.read(limits.max_json_bytes + 1)
    except OSError as exc:
        raise StorageError(f"{where}: cannot read it ({exc})") from exc
    if len(raw) > limits.max_json_bytes:
        raise too_big
    try:
        text = raw.decode("utf-8")
        if _json_too_deep(text, limits.max_json_depth):
            raise RecordingTooLargeError(
                f"{where}: nested deeper than {limits.max_json_depth} (ReadLimits.max_json_depth); "
                "a side-car is one flat JSON object: fix or remove it"
            )
        obj = json.loads(text)
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise RecordingError(
            f"{where}: not valid JSON ({clean_text(str(exc), 200)}); fix or remove the side-car"
        ) from exc
    if not isinstance(obj, dict):
        raise RecordingError(f"{where}: expected a JSON object")
    return obj


def _name_in(meta: dict[str, Any], key: str, where: str) -> str | None:
    """``meta[key]`` as a name the database can store (a string or a number), None when absent."""
    value = meta.get(key)
    if value is None:
        return None
    if isinstance(value, bool) or not isinstance(value, (str, int, float)):
        raise RecordingError(f"{where}: {key!r} must be a string")
    name = str(value)
    why = _unstorable(name)
    if why is not None:
        raise RecordingError(f"{where}: {key!r} {why}; fix it")
    if not name.strip() or len(name) > MAX_NAME_CHARS:
        raise RecordingError(
            f"{where}: {key!r} must have 1 to {MAX_NAME_CHARS} characters (it has {len(name)})"
        )
    return name


def read_contributor(file: InboxFile, limits: ReadLimits = DEFAULT_READ_LIMITS) -> str:
    """The contributor named by the file's ``.meta.json`` side-car, or :data:`ANONYMOUS`.

    Raises
    ------
    RecordingError
        The side-car is not a JSON object within ``limits``, or its contributor is not a non-empty
        string of valid UTF-8.
    """
    fs, path = _fs(file.url)
    meta = _read_json(fs, path + ".meta.json", limits)
    if meta is None:
        return ANONYMOUS
    who = meta.get("contributor")
    where = clean_text(path + ".meta.json")
    if not isinstance(who, str) or not who:
        raise RecordingError(f"{where}: 'contributor' must be a non-empty string")
    try:
        who.encode("utf-8")
    except UnicodeEncodeError as exc:
        raise RecordingError(f"{where}: 'contributor' is not valid UTF-8; fix it") from exc
    return who


def read_room_meta(file: InboxFile, limits: ReadLimits = DEFAULT_READ_LIMITS) -> RoomMeta:
    """What the ``room.json`` beside the file says about its room (empty for a top-level file).

    Raises
    ------
    RecordingError
        ``room.json`` is not a JSON object within ``limits``, or a name in it cannot be stored (over
        200 characters, control characters, not UTF-8), or its anchor is not numbers in range, or it
        names a building without its site.
    """
    fs, path = _fs(file.url)
    parent = str(PurePosixPath(path).parent)
    if PurePosixPath(parent).name != file.room_key:
        return RoomMeta()
    meta = _read_json(fs, f"{parent}/{_ROOM_META}", limits)
    if meta is None:
        return RoomMeta()
    where = clean_text(f"{parent}/{_ROOM_META}")
    site, building = _name_in(meta, "site", where), _name_in(meta, "building", where)
    if building is not None and site is None:
        raise RecordingError(f"{where}: 'building' needs its 'site'; add the site")
    georef = None
    if meta.get("anchor_lon_deg") is not None or meta.get("anchor_lat_deg") is not None:
        try:
            georef = Georeference(
                float(meta["anchor_lon_deg"]),
                float(meta["anchor_lat_deg"]),
                float(meta.get("heading_deg", 0.0)),
            )
        except (KeyError, TypeError, ValueError, OverflowError) as exc:
            raise RecordingError(
                f"{where}: anchor_lon_deg, anchor_lat_deg (and heading_deg) must be numbers in range"
                + (f" ({clean_text(str(exc), 200)})" if isinstance(exc, InvalidInputError) else "")
            ) from exc
    return RoomMeta(site=site, building=building, georef=georef)
