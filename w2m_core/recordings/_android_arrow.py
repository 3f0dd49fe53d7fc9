"""Zero-copy Arrow arrays over the bytes of an Android sensor log, and the type code of each line.

The byte spans of fields (from :mod:`._android_fields`) become the offsets of Arrow string or binary
arrays over the file's buffer, so that the type names are looked up and the numbers converted by a
fixed number of Arrow calls per file, not per line.
"""

from __future__ import annotations

from typing import Literal, cast

import numpy as np
import pyarrow as pa
import pyarrow.compute as pc
from numpy.typing import NDArray

from w2m_core.recordings._android_names import _NAME_SET, _UNKNOWN


def _spans(
    data: pa.Buffer,
    offsets: NDArray[np.int32] | NDArray[np.int64],
    bitmap: NDArray[np.uint8],
    length: int,
    n_valid: int,
    kind: Literal["string", "binary"],
    offset: int = 0,
) -> pa.Array:
    """A zero-copy Arrow string or binary array over the bytes ``data``.

    Element ``i`` spans bytes ``offsets[offset + i]`` to ``offsets[offset + i + 1]``; it is valid where
    bit ``offset + i`` of ``bitmap`` is set (``n_valid`` elements), null elsewhere.
    """
    big = offsets.dtype == np.int64
    typ = (
        (pa.large_string() if big else pa.string())
        if kind == "string"
        else (pa.large_binary() if big else pa.binary())
    )
    return pa.Array.from_buffers(
        typ,
        length,
        [pa.py_buffer(bitmap), pa.py_buffer(offsets), data],
        null_count=length - n_valid,
        offset=offset,
    )


def _field_spans(
    fields: NDArray[np.int32] | NDArray[np.int64], first: NDArray[np.intp], n_fields: int
) -> NDArray[np.int32] | NDArray[np.int64]:
    """The byte spans of ``n_fields`` consecutive fields from each field in ``first``, flat.

    ``fields`` holds the first and one-past-the-last byte of every field of the file; the result is
    ``fields[2 j : 2 (j + n_fields)]`` for each ``j`` of ``first``, concatenated (one gather of
    fixed-size records, not one per number).
    """
    pair = 2 * fields.itemsize
    windows: NDArray[np.void] = np.ndarray(
        shape=(fields.shape[0] // 2 - n_fields + 1,),
        dtype=np.dtype((np.void, pair * n_fields)),
        buffer=fields,
        strides=(pair,),
    )
    return cast("NDArray[np.int32] | NDArray[np.int64]", windows[first].view(fields.dtype))


def _classify(data: pa.Buffer, type_span: NDArray[np.int32] | NDArray[np.int64]) -> NDArray[np.uint8]:
    """Type code of each data line: index into ``_NAMES``, or ``_UNKNOWN``.

    ``type_span`` holds, for each line, the first and one-past-the-last byte of its type field.
    """
    m = type_span.shape[0] // 2
    bitmap = np.full((2 * m + 6) // 8, 0x55, dtype=np.uint8)  # the names, not the gaps between them
    names = _spans(data, type_span, bitmap, 2 * m - 1, m, "binary")
    value_set = _NAME_SET if names.type == pa.binary() else _NAME_SET.cast(pa.large_binary())
    found = pc.index_in(names, value_set=value_set)
    o = found.offset
    code = np.frombuffer(found.buffers()[1], dtype=np.int32, count=o + 2 * m - 1)[o::2].astype(np.uint8)
    if found.null_count > m - 1:  # some names are unknown
        valid = np.unpackbits(np.frombuffer(found.buffers()[0], dtype=np.uint8), bitorder="little")
        code[valid[o : o + 2 * m - 1 : 2] == 0] = _UNKNOWN
    return code
