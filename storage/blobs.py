"""The blob store: raw uploads kept content-addressed, by default in a folder (``W2M_BLOB_ROOT``).

A blob is named by the sha256 of its bytes and lives at ``ROOT/ab/cd/abcd...``. Writes go to a
temporary file that is renamed into place, so a crash never leaves a half blob under a real name;
putting the same bytes twice stores them once.
"""

from __future__ import annotations

import hashlib
import os
import re
import uuid
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import BinaryIO

from w2m_core.errors import StorageError

__all__ = ["LocalBlobStore", "StoredBlob", "sha256_hex"]

_HEX64 = re.compile(r"^[0-9a-f]{64}$")
_CHUNK_BYTES = 4 << 20


@dataclass(frozen=True, slots=True)
class StoredBlob:
    """Bytes already in the blob store (:meth:`LocalBlobStore.put_stream`): their sha256 and size."""

    sha256: str
    size_bytes: int


def sha256_hex(data: bytes) -> str:
    """The sha256 of ``data``, lowercase hex."""
    return hashlib.sha256(data).hexdigest()


class LocalBlobStore:
    """A content-addressed folder.

    Parameters
    ----------
    root : the folder; created on the first write.
    """

    def __init__(self, root: str | os.PathLike[str]) -> None:
        self.root = Path(root).expanduser()

    def path_of(self, sha256: str) -> Path:
        """Where the blob ``sha256`` lives (it may not exist)."""
        if not _HEX64.match(sha256):
            raise StorageError(f"{sha256!r} is not a sha256 hex digest")
        return self.root / sha256[:2] / sha256[2:4] / sha256

    def put(self, data: bytes) -> str:
        """Store ``data``; returns its sha256. Idempotent."""
        sha = sha256_hex(data)
        path = self.path_of(sha)
        if path.exists():
            return sha
        tmp = path.with_name(f".{sha}.tmp-{os.getpid()}-{uuid.uuid4().hex}")  # threads put the same bytes too
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            with open(tmp, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.replace(tmp, path)
        except OSError as exc:
            raise StorageError(
                f"cannot write blob {sha} under {self.root} ({exc}); check W2M_BLOB_ROOT"
            ) from exc
        finally:
            if tmp.exists():
                tmp.unlink()
        return sha

    def put_stream(self, fh: BinaryIO) -> StoredBlob:
        """Store what ``fh`` reads, a chunk at a time (never the whole in memory); idempotent.

        The bytes go to a temporary file under the root while they are hashed, then it is renamed to
        its sha256 (or removed, when those bytes were stored before).
        """
        digest, n = hashlib.sha256(), 0
        tmp = self.root / f".incoming-{os.getpid()}-{uuid.uuid4().hex}"
        try:
            self.root.mkdir(parents=True, exist_ok=True)
            with open(tmp, "wb") as out:
                while chunk := fh.read(_CHUNK_BYTES):
                    digest.update(chunk)
                    out.write(chunk)
                    n += len(chunk)
                out.flush()
                os.fsync(out.fileno())
            sha = digest.hexdigest()
            path = self.path_of(sha)
            if not path.exists():
                path.parent.mkdir(parents=True, exist_ok=True)
                os.replace(tmp, path)
        except OSError as exc:
            raise StorageError(f"cannot write a blob under {self.root} ({exc}); check W2M_BLOB_ROOT") from exc
        finally:
            if tmp.exists():
                tmp.unlink()
        return StoredBlob(sha, n)

    def get(self, sha256: str) -> bytes:
        """The bytes of blob ``sha256``.

        Raises
        ------
        StorageError
            There is no such blob, or it does not match its name.
        """
        path = self.path_of(sha256)
        try:
            data = path.read_bytes()
        except FileNotFoundError as exc:
            raise StorageError(f"blob {sha256} is missing from {self.root}") from exc
        if sha256_hex(data) != sha256:
            raise StorageError(f"blob {sha256} in {self.root} is damaged (its sha256 differs)")
        return data

    def exists(self, sha256: str) -> bool:
        """Whether blob ``sha256`` is stored."""
        return self.path_of(sha256).exists()

    def delete(self, sha256: str) -> bool:
        """Remove blob ``sha256``; returns whether it existed."""
        path = self.path_of(sha256)
        try:
            path.unlink()
        except FileNotFoundError:
            return False
        return True

    def iter_blobs(self) -> Iterator[tuple[str, float]]:
        """Every stored blob as ``(sha256, modified_unix_s)``; temporary files and strangers are skipped."""
        if not self.root.is_dir():
            return
        for first in sorted(self.root.iterdir()):
            if not (first.is_dir() and len(first.name) == 2):
                continue
            for second in sorted(first.iterdir()):
                if not second.is_dir():
                    continue
                for path in sorted(second.iterdir()):
                    if _HEX64.match(path.name) and path.name.startswith(first.name + second.name):
                        try:
                            yield path.name, path.stat().st_mtime
                        except FileNotFoundError:  # removed meanwhile
                            continue
