"""The tile archive: many .pmcdt streams in one file, with a directory for random access
(docs/format.md, "Tile archive").  The codec knows tiles by (z, x, y) and bytes only."""

from __future__ import annotations

import json
import struct
import zlib
from bisect import bisect_left
from pathlib import Path
from typing import Any

MAGIC = b"\x89PMT\r\n\x1a\n"
VERSION = 1
_HEAD = struct.Struct("<8sHHIQI")  # magic, version, flags, tiles, data offset, metadata length
_ENTRY = struct.Struct("<QQI")      # key, offset, length
#: Zoom levels and tile indices an archive holds: z < 64, x and y < 2^24.
MAX_ZOOM, MAX_INDEX = 24, 1 << 24


class ArchiveError(ValueError):
    """A malformed archive; the message names the byte offset at fault."""


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON")


def _spread(v: int) -> int:
    out = 0
    for b in range(24):
        out |= ((v >> b) & 1) << (2 * b)
    return out


def tile_key(z: int, x: int, y: int) -> int:
    """The directory key of a tile: the zoom, then x and y interleaved (Morton order), so
    that tiles near each other on the map lie near each other in the file.

    Examples
    --------
    >>> tile_key(1, 1, 0), tile_key(1, 0, 1), tile_key(2, 3, 3)
    (288230376151711745, 288230376151711746, 576460752303423503)
    """
    if not (0 <= z <= MAX_ZOOM and 0 <= x < MAX_INDEX and 0 <= y < MAX_INDEX):
        raise ValueError(f"tile {z}/{x}/{y} is outside the archive's range (z <= {MAX_ZOOM}, "
                         f"x, y < 2^24)")
    return (z << 58) | _spread(x) | (_spread(y) << 1)


def _unspread(v: int) -> int:
    out = 0
    for b in range(24):
        out |= ((v >> (2 * b)) & 1) << b
    return out


def key_tile(key: int) -> tuple[int, int, int]:
    """The (z, x, y) of a directory key."""
    return key >> 58, _unspread(key), _unspread(key >> 1)


def write_archive(path: str | Path, tiles: dict[tuple[int, int, int], bytes],
                  metadata: dict[str, Any]) -> int:
    """Write tiles and a JSON metadata object as one archive; returns its size in bytes."""
    meta = json.dumps(metadata, separators=(",", ":"), allow_nan=False).encode("utf-8")
    keyed = sorted((tile_key(*t), bytes(d)) for t, d in tiles.items())
    head_len = _HEAD.size + len(meta) + len(keyed) * _ENTRY.size + 4
    entries, offset = [], head_len
    for k, d in keyed:
        entries.append(_ENTRY.pack(k, offset, len(d)))
        offset += len(d)
    front = _HEAD.pack(MAGIC, VERSION, 0, len(keyed), head_len, len(meta)) + meta + \
        b"".join(entries)
    with open(path, "wb") as fh:
        fh.write(front + struct.pack("<I", zlib.crc32(front)))
        for _k, d in keyed:
            fh.write(d)
    return offset


class Archive:
    """Random access to the tiles of an archive file: the directory is read once, each tile
    with one read at its offset."""

    def __init__(self, path: str | Path):
        self.path = Path(path)
        with open(self.path, "rb") as fh:
            head = fh.read(_HEAD.size)
            if len(head) < _HEAD.size or head[:8] != MAGIC:
                raise ArchiveError(f"{self.path}: not a pmcdt tile archive (bytes 0-7)")
            _m, version, flags, n, data_offset, meta_len = _HEAD.unpack(head)
            if version != VERSION:
                raise ArchiveError(f"{self.path}: archive version {version} at byte 8; this "
                                   f"reader knows version {VERSION}")
            if flags != 0:
                raise ArchiveError(f"{self.path}: flags {flags:#06x} at byte 10 (version "
                                   f"{VERSION} has none: 0)")
            size = self.path.stat().st_size
            want = _HEAD.size + meta_len + n * _ENTRY.size + 4
            if want > size:  # checked before anything of that size is read
                raise ArchiveError(f"{self.path}: the directory runs past the end of the file "
                                   f"(bytes 12-27 say {n:,} tiles and {meta_len:,} bytes of "
                                   f"metadata: {want:,} bytes, the file has {size:,})")
            rest = fh.read(want - _HEAD.size)
        front = head + rest[:-4]
        if len(rest) != want - _HEAD.size or data_offset != want:
            raise ArchiveError(f"{self.path}: the data offset {data_offset:,} at byte 16 is "
                               f"not where the directory ends (byte {want:,})")
        if struct.unpack("<I", rest[-4:])[0] != zlib.crc32(front):
            raise ArchiveError(f"{self.path}: header CRC mismatch (byte {data_offset - 4})")
        try:
            self.metadata = json.loads(rest[:meta_len].decode("utf-8"),
                                       parse_constant=_no_constant)
        except (ValueError, RecursionError) as e:
            raise ArchiveError(f"{self.path}: metadata at byte {_HEAD.size} is not JSON "
                               f"({e})") from None
        if not isinstance(self.metadata, dict):
            raise ArchiveError(f"{self.path}: metadata at byte {_HEAD.size} is not a JSON "
                               "object")
        self.keys, self.spans = [], []
        end = data_offset
        for i in range(n):
            k, off, length = _ENTRY.unpack_from(rest, meta_len + i * _ENTRY.size)
            at = _HEAD.size + meta_len + i * _ENTRY.size
            if (self.keys and k <= self.keys[-1]) or off != end or off + length > size:
                raise ArchiveError(f"{self.path}: directory entry {i} (byte {at}) is out of "
                                   "order or points outside the tile data")
            z, x, y = key_tile(k)
            if z > MAX_ZOOM or k & ~((63 << 58) | ((1 << 48) - 1)):
                raise ArchiveError(f"{self.path}: directory entry {i} (byte {at}) has the key "
                                   f"{k:#x}, of no tile (z <= {MAX_ZOOM}, x, y < 2^24)")
            self.keys.append(k)
            self.spans.append((off, length))
            end = off + length
        if end != size:
            raise ArchiveError(f"{self.path}: {size - end} bytes after the last tile (byte "
                               f"{end})")

    def offset(self, z: int, x: int, y: int) -> int | None:
        """The byte offset of tile z/x/y's stream in the file (None when not held)."""
        i = self._find(z, x, y)
        return None if i is None else self.spans[i][0]

    def tiles(self) -> list[tuple[int, int, int]]:
        """Every tile held, as (z, x, y), in the archive's order."""
        return [key_tile(k) for k in self.keys]

    def __len__(self) -> int:
        return len(self.keys)

    def __contains__(self, zxy: tuple[int, int, int]) -> bool:
        return self._find(*zxy) is not None

    def _find(self, z: int, x: int, y: int) -> int | None:
        try:
            k = tile_key(z, x, y)
        except ValueError:
            return None
        i = bisect_left(self.keys, k)
        return i if i < len(self.keys) and self.keys[i] == k else None

    def tile(self, z: int, x: int, y: int) -> bytes | None:
        """The stream of tile z/x/y, or None when the archive does not hold it."""
        i = self._find(z, x, y)
        if i is None:
            return None
        off, length = self.spans[i]
        with open(self.path, "rb") as fh:
            fh.seek(off)
            return fh.read(length)
