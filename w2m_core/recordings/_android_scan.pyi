"""Type stub of the compiled one-pass scanner of Android sensor logs (``_android_scan.c``)."""

def scan(
    data: bytes | bytearray | memoryview,
    names: tuple[bytes, ...],
    n_values: tuple[int, ...],
    quaternion: int,
    /,
) -> tuple[int, int, bytes, tuple[int, ...], bytes, tuple[tuple[bytes, bytes], ...]] | None: ...
