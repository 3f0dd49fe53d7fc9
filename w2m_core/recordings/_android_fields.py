"""Where the lines and fields of an Android sensor log lie: one numpy pass over its bytes.

Every tab and newline is found at once (in blocks of :data:`_BLOCK` bytes); a field is the text
between two such separators, a line the text before a newline (carriage returns that end lines
excluded). The file-sized arrays live in the per-thread scratch memory.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from numpy.typing import NDArray

from w2m_core.recordings._android_names import _CR, _LF, _TAB
from w2m_core.recordings._android_scratch import _SCRATCH

_BLOCK = 1 << 20  # bytes scanned for separators at a time


@dataclass(frozen=True, slots=True)
class _Scan:
    """Byte positions of the lines and fields of a log.

    The separators are the tabs and newlines, and a virtual newline ending the file when its last
    byte is not one; field ``j`` is the text that ends at separator ``j`` (before a carriage return
    that ends a line).
    """

    buf: NDArray[np.uint8]
    fields: NDArray[np.int32] | NDArray[np.int64]  # field j spans bytes fields[2 j] to fields[2 j + 1]
    line_sep: NDArray[np.intp]  # (n_lines,) index of the separator (newline) ending each line
    line_start: NDArray[np.intp]  # (n_lines,) byte where each line starts
    line_end: NDArray[np.intp]  # (n_lines,) byte where each line's text ends (before any CR)


def _scan(data: bytes | memoryview) -> _Scan:
    """The separators, fields and lines of the bytes ``data`` (see :class:`_Scan`)."""
    buf = np.frombuffer(data, dtype=np.uint8)
    n = buf.size
    dtype = np.int64 if n >= 2**31 - 2 else np.int32
    cap = n // 8 + 64  # room for separators, grown when needed
    fields = _SCRATCH.array("fields", 2 * cap + 2, dtype)
    kinds = _SCRATCH.array("kinds", cap + 1, np.uint8)
    mask = _SCRATCH.array("mask", min(n, _BLOCK), np.bool_)
    newlines: list[tuple[NDArray[np.intp], NDArray[np.intp]]] = []  # (separator index, byte) per block
    fields[0] = 0
    k = 0  # separators found so far
    for a in range(0, n, _BLOCK):  # (one block unless the file is huge)
        block = buf[a : a + _BLOCK]
        is_sep = mask[: block.size]
        np.less_equal(block, _LF, out=is_sep)
        found = np.flatnonzero(is_sep)
        m = found.size
        if k + m > cap:
            cap = 2 * (k + m)
            fields = _grow(fields, "fields", 2 * cap + 2, 2 * k + 1)
            kinds = _grow(kinds, "kinds", cap + 1, k)
        np.add(found, a, out=fields[2 * k + 1 : 2 * (k + m) + 1 : 2], casting="unsafe")
        np.add(found, a + 1, out=fields[2 * k + 2 : 2 * (k + m) + 2 : 2], casting="unsafe")
        block_kinds = np.take(block, found, out=kinds[k : k + m])
        nl = np.flatnonzero(block_kinds == _LF)
        newlines.append((nl + k, found[nl] + a))
        k += m
    if n == 0 or buf[-1] != _LF:  # a virtual newline ends the last line
        fields[2 * k + 1] = n
        kinds[k] = _LF
        newlines.append((np.array([k]), np.array([n])))
        k += 1
    fields, kinds = fields[: 2 * k], kinds[:k]
    if k and kinds.min() < _TAB:  # other control bytes are part of fields: drop them
        keep = kinds >= _TAB
        seps = fields[1::2][keep]
        fields = np.empty(2 * seps.size, dtype=dtype)
        fields[0] = 0
        fields[1::2] = seps
        fields[2::2] = seps[:-1] + 1
        line_sep = np.flatnonzero(kinds[keep] == _LF)
        nl_pos = seps[line_sep].astype(np.intp)
    elif len(newlines) == 1:
        line_sep, nl_pos = newlines[0]
    else:
        line_sep = np.concatenate([sep for sep, _ in newlines])
        nl_pos = np.concatenate([pos for _, pos in newlines])
    line_start = np.empty_like(nl_pos)
    line_start[0] = 0
    np.add(nl_pos[:-1], 1, out=line_start[1:])
    line_end = nl_pos
    host = cast("bytes | bytearray", data.obj) if isinstance(data, memoryview) else data
    if host.find(b"\r", 0, n) >= 0:
        cr = (buf[nl_pos - 1] == _CR) & (nl_pos > line_start)  # (nl_pos - 1 >= 0 where it counts)
        fields[2 * line_sep[cr] + 1] -= 1
        line_end = nl_pos - cr
    return _Scan(buf, fields, line_sep, line_start, line_end)


def _grow(a: NDArray[Any], key: str, n: int, n_used: int) -> NDArray[Any]:
    """A scratch array of ``n`` elements that starts with the first ``n_used`` of ``a``."""
    new = _SCRATCH.array(key, n, a.dtype.type)
    if not np.may_share_memory(new, a):
        new[:n_used] = a[:n_used]
    return new
