"""Deployment settings, read from the environment once.

=========================== ==================================================== ==========================
variable                    meaning                                              default
=========================== ==================================================== ==========================
``W2M_DATABASE_URL``        SQLAlchemy URL (``sqlite:///...`` or                  ``<data dir>/walk2map.db``
                            ``postgresql+psycopg://...``)
``W2M_BLOB_ROOT``           folder for raw uploads (content-addressed)           ``<data dir>/blobs``
``W2M_CONTRIBUTOR_KEY``     secret key of the keyed hash that turns device ids   ``<data dir>/contributor.key``,
                            into pseudonymous contributor ids                    created on first use
``W2M_DATA_DIR``            where the defaults above live                        the user's data directory
=========================== ==================================================== ==========================

The contributor key is never hard-coded: without ``W2M_CONTRIBUTOR_KEY`` a random key is generated once
per installation and kept (mode 0600) beside the default database. Production deployments should set
``W2M_CONTRIBUTOR_KEY`` so every worker derives the same pseudonyms.
"""

from __future__ import annotations

import functools
import os
import secrets
from pathlib import Path

import platformdirs
from pydantic import SecretStr
from pydantic_settings import BaseSettings, SettingsConfigDict

from w2m_core.errors import StorageError

__all__ = ["StorageSettings", "get_settings"]

_KEY_FILE = "contributor.key"


class StorageSettings(BaseSettings):
    """Where the plan database and the raw uploads live.

    Attributes
    ----------
    database_url : SQLAlchemy URL; ``None`` means a SQLite file in ``data_dir``.
    blob_root : folder of the blob store; ``None`` means ``data_dir / "blobs"``.
    contributor_key : secret of the keyed hash (HMAC-SHA256) for contributor ids; ``None`` means a
        per-installation key file in ``data_dir``.
    data_dir : folder of the defaults; ``None`` means the user's data directory (platformdirs).
    """

    model_config = SettingsConfigDict(env_prefix="W2M_", extra="ignore")

    database_url: str | None = None
    blob_root: Path | None = None
    contributor_key: SecretStr | None = None
    data_dir: Path | None = None

    def resolved_data_dir(self) -> Path:
        """The folder of the default database, blob store and key file."""
        if self.data_dir is not None:
            return Path(self.data_dir).expanduser()
        return Path(platformdirs.user_data_dir("walk2map", appauthor=False))

    @property
    def uses_default_database(self) -> bool:
        """Whether the database is the default SQLite file of the data directory (its folder is ours to create)."""
        return not self.database_url

    def resolved_database_url(self) -> str:
        """``database_url``, or ``sqlite:///<data dir>/walk2map.db``."""
        if self.database_url:
            return self.database_url
        return f"sqlite:///{self.resolved_data_dir() / 'walk2map.db'}"

    def resolved_blob_root(self) -> Path:
        """``blob_root``, or ``<data dir>/blobs``."""
        if self.blob_root is not None:
            return Path(self.blob_root).expanduser()
        return self.resolved_data_dir() / "blobs"

    def contributor_key_bytes(self) -> bytes:
        """The secret of the contributor hash; creates the per-installation key file when needed.

        Raises
        ------
        StorageError
            The key file cannot be created or read.
        """
        if self.contributor_key is not None:
            key = self.contributor_key.get_secret_value().encode("utf-8")
            if len(key) < 16:
                raise StorageError(
                    "W2M_CONTRIBUTOR_KEY is shorter than 16 characters; use a long random secret"
                )
            return key
        path = self.resolved_data_dir() / _KEY_FILE
        try:
            if not path.exists():
                path.parent.mkdir(parents=True, exist_ok=True)
                fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
                with os.fdopen(fd, "w") as f:
                    f.write(secrets.token_hex(32))
            key = path.read_text().strip().encode("utf-8")
        except FileExistsError:
            key = path.read_text().strip().encode("utf-8")
        except OSError as exc:
            raise StorageError(
                f"cannot create or read the contributor key {path} ({exc}); set W2M_CONTRIBUTOR_KEY "
                "or W2M_DATA_DIR to a writable folder"
            ) from exc
        if not key:
            raise StorageError(f"the contributor key file {path} is empty; delete it to make a new one")
        return key


@functools.cache
def get_settings() -> StorageSettings:
    """The settings, read from the environment on the first call.

    ``get_settings.cache_clear()`` makes the next call re-read them.
    """
    return StorageSettings()
