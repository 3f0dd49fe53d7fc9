"""The optional extras of walk2map: a missing one is a one-line error naming it, not a traceback.

============ ======================================= ==========================================
extra        what needs it                           installs
============ ======================================= ==========================================
``postgres`` a PostgreSQL plan database              psycopg 3 (binary)
             (``W2M_DATABASE_URL=postgresql+...``)
``dask``     ``--executor dask`` (a local cluster    dask.distributed, prefect-dask
             or ``W2M_DASK_ADDRESS``)
``gis``      ``w2m export gpkg`` (a GeoPackage)      pyogrio (GDAL)
============ ======================================= ==========================================

A SQLite-only installation (``pip install walk2map``) needs neither.
"""

from __future__ import annotations

import importlib
from types import ModuleType
from typing import Literal

from w2m_core.errors import W2MError

__all__ = ["EXTRAS", "MissingExtraError", "import_extra"]

Extra = Literal["postgres", "dask", "gis"]

EXTRAS: dict[Extra, str] = {
    "postgres": "a PostgreSQL database (W2M_DATABASE_URL=postgresql+psycopg://...)",
    "dask": "--executor dask",
    "gis": "w2m export gpkg (a GeoPackage)",
}
"""What each extra is for, as the error message says it."""


class MissingExtraError(W2MError, ModuleNotFoundError):
    """An optional dependency is not installed; the message names the extra that installs it."""


def import_extra(module: str, extra: Extra) -> ModuleType:
    """Import ``module``, which the extra ``extra`` of walk2map installs.

    Raises
    ------
    MissingExtraError
        ``module`` (or a module it needs) is not installed: install ``walk2map[<extra>]``.
    """
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        raise MissingExtraError(
            f"{EXTRAS[extra]} needs {exc.name or module}, which is not installed; "
            f"pip install 'walk2map[{extra}]'",
            name=exc.name,
        ) from exc
