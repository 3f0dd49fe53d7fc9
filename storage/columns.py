"""Portable column types: geometry, compressed numpy arrays, UTC timestamps.

*Geometry.* One column type for both backends. On PostgreSQL it is a PostGIS ``geometry(Geometry,
SRID)`` column (values go in with ``ST_GeomFromWKB`` and come out with ``ST_AsBinary``); on SQLite it
is a BLOB holding the same WKB. Either way Python sees shapely geometries. Spatial filtering on SQLite
uses the bounding-box columns stored beside the geometry.

*Arrays.* ``CompressedArray`` stores one numpy array as a self-describing blob: the magic ``W2MA``,
a format byte, a 4-byte little-endian header length, a JSON header ``{"dtype": "<f4", "shape": [64,
64]}``, then the zlib-compressed C-order bytes. No pickles; decoding is ``np.frombuffer``, so values
come back bit for bit.
"""

from __future__ import annotations

import datetime as dt
import json
import struct
import zlib
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray
from shapely.geometry.base import BaseGeometry
from sqlalchemy import DateTime, LargeBinary, func
from sqlalchemy.engine import Dialect
from sqlalchemy.sql.elements import ColumnElement
from sqlalchemy.types import TypeDecorator, TypeEngine, UserDefinedType

from w2m_core.errors import StorageError

__all__ = ["CompressedArray", "Geometry", "ReflectedGeometry", "UTCDateTime", "decode_array", "encode_array"]

_MAGIC = b"W2MA"
_FORMAT = 1
_ALLOWED_KINDS = "biuf"  # bool, signed, unsigned, float: plain numeric data only


def encode_array(a: NDArray[Any], level: int = 1) -> bytes:
    """A numpy array as a compressed, self-describing blob (see the module docstring).

    Raises
    ------
    StorageError
        The dtype is not a plain numeric type (objects would need pickles).
    """
    arr = np.asarray(a)
    if arr.dtype.kind not in _ALLOWED_KINDS:
        raise StorageError(f"cannot store an array of dtype {arr.dtype}; only bool, int and float arrays")
    header = json.dumps({"dtype": arr.dtype.str, "shape": list(arr.shape)}).encode("ascii")
    body = zlib.compress(np.ascontiguousarray(arr).tobytes(), level)
    return _MAGIC + struct.pack("<BI", _FORMAT, len(header)) + header + body


def decode_array(blob: bytes) -> NDArray[Any]:
    """The array of an :func:`encode_array` blob (read-only).

    Raises
    ------
    StorageError
        The blob is not an encoded array or is damaged.
    """
    b = bytes(blob)
    if b[:4] != _MAGIC or len(b) < 9:
        raise StorageError("a stored array is damaged (bad magic); the row cannot be read")
    fmt, n = struct.unpack("<BI", b[4:9])
    if fmt != _FORMAT:
        raise StorageError(f"a stored array has format {fmt}, this version reads {_FORMAT}; upgrade walk2map")
    header = json.loads(b[9 : 9 + n].decode("ascii"))
    dtype = np.dtype(header["dtype"])
    if dtype.kind not in _ALLOWED_KINDS:
        raise StorageError(f"a stored array has dtype {dtype}; only numeric arrays are stored")
    shape = tuple(int(s) for s in header["shape"])
    try:
        raw = zlib.decompress(b[9 + n :])
    except zlib.error as exc:
        raise StorageError(f"a stored array is damaged ({exc})") from exc
    out: NDArray[Any] = np.frombuffer(raw, dtype=dtype).reshape(shape)
    return out


class CompressedArray(TypeDecorator[NDArray[Any]]):
    """A numpy array stored as a compressed blob (:func:`encode_array`)."""

    impl = LargeBinary
    cache_ok = True

    def process_bind_param(self, value: NDArray[Any] | None, dialect: Dialect) -> bytes | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        return None if value is None else encode_array(value)

    def process_result_value(self, value: Any, dialect: Dialect) -> NDArray[Any] | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        return None if value is None else decode_array(value)


class _PostGISGeometry(UserDefinedType[Any]):
    """PostGIS ``geometry(Geometry, srid)``; WKB in, WKB out."""

    cache_ok = True

    def __init__(self, srid: int = 0) -> None:
        self.srid = srid

    def get_col_spec(self, **kw: Any) -> str:
        """See :class:`sqlalchemy.types.UserDefinedType`."""
        return f"geometry(GEOMETRY,{self.srid})"

    def bind_expression(self, bindvalue: Any) -> ColumnElement[Any]:
        """See :class:`sqlalchemy.types.UserDefinedType`."""
        return func.ST_GeomFromWKB(bindvalue, self.srid, type_=self)

    def column_expression(self, colexpr: Any) -> ColumnElement[Any]:
        """See :class:`sqlalchemy.types.UserDefinedType`."""
        return func.ST_AsBinary(colexpr, type_=colexpr.type)


class ReflectedGeometry(UserDefinedType[Any]):
    """What reflection of a PostGIS ``geometry(TYPE, SRID)`` column gives (for migration checks)."""

    cache_ok = True

    def __init__(self, geometry_type: str = "GEOMETRY", srid: int | str = 0) -> None:
        self.geometry_type = str(geometry_type).upper()
        self.srid = int(srid)

    def get_col_spec(self, **kw: Any) -> str:
        """See :class:`sqlalchemy.types.UserDefinedType`."""
        return f"geometry({self.geometry_type},{self.srid})"


class Geometry(TypeDecorator[BaseGeometry]):
    """A shapely geometry: PostGIS geometry on PostgreSQL, WKB in a BLOB elsewhere.

    Parameters
    ----------
    srid : spatial reference id; 0 for a local metric frame, 4326 for WGS84 lon/lat.
    """

    impl = LargeBinary
    cache_ok = True

    def __init__(self, srid: int = 0) -> None:
        super().__init__()
        self.srid = srid

    def load_dialect_impl(self, dialect: Dialect) -> TypeEngine[Any]:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        if dialect.name == "postgresql":
            return dialect.type_descriptor(_PostGISGeometry(self.srid))
        return dialect.type_descriptor(LargeBinary())

    def process_bind_param(self, value: BaseGeometry | None, dialect: Dialect) -> bytes | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        if value is None:
            return None
        if not isinstance(value, BaseGeometry):
            raise StorageError(f"a geometry column got a {type(value).__name__}, expected a shapely geometry")
        wkb: bytes = shapely.to_wkb(value, output_dimension=2)
        return wkb

    def process_result_value(self, value: Any, dialect: Dialect) -> BaseGeometry | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        if value is None:
            return None
        geom: BaseGeometry = shapely.from_wkb(bytes(value))
        return geom

    def __repr__(self) -> str:
        return f"Geometry(srid={self.srid})"


class UTCDateTime(TypeDecorator[dt.datetime]):
    """A timezone-aware UTC timestamp on every backend (SQLite keeps naive UTC text)."""

    impl = DateTime(timezone=True)
    cache_ok = True

    def process_bind_param(self, value: dt.datetime | None, dialect: Dialect) -> dt.datetime | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        if value is None:
            return None
        if value.tzinfo is None:
            raise StorageError("timestamps must be timezone-aware (use datetime.now(timezone.utc))")
        v = value.astimezone(dt.UTC)
        return v.replace(tzinfo=None) if dialect.name == "sqlite" else v

    def process_result_value(self, value: dt.datetime | None, dialect: Dialect) -> dt.datetime | None:
        """See :class:`sqlalchemy.types.TypeDecorator`."""
        if value is None:
            return None
        return value.replace(tzinfo=dt.UTC) if value.tzinfo is None else value.astimezone(dt.UTC)
