"""The .pmcdt container: magic, version, then checksummed sections (docs/format.md)."""

from __future__ import annotations

import struct
import zlib

MAGIC = b"\x89PMC\r\n\x1a\n"
VERSION = (2, 4)
MEDIA_TYPE = "application/vnd.pmcdt"

#: Section tags in the order the stream must hold them; each appears exactly once.
SECTIONS = ("HEAD", "NODE", "EDGE", "CONS", "FACE", "ATTR", "END ")


class StreamError(ValueError):
    """A stream that is corrupt, truncated, foreign or inconsistent.

    ``section`` names the section at fault (or ``"container"``).
    """

    def __init__(self, section: str, message: str):
        self.section = section.strip()
        super().__init__(f"pmcdt stream, section {self.section}: {message}")


#: Varints (section 2) are below 2^40, so at most 6 bytes; longer or over-long ones are rejected.
VARINT_LIMIT = 1 << 40
VARINT_BYTES = 6

#: A deflate stream of L bytes inflates to at most DEFLATE_RATIO * L bytes (a 258-byte match
#: takes at least two bits), so a declared size above that is a lie, rejected before inflating.
DEFLATE_RATIO = 1032

#: What this decoder inflates per section unless told otherwise: a resource limit of its own,
#: not a rule of the format (``decode(..., max_inflated=...)``).
MAX_INFLATED = 1 << 28


def pack(sections: dict[str, bytes], version: tuple[int, int] = VERSION) -> bytes:
    """Serialize the sections (all of `SECTIONS` but END, which is computed) into a stream."""
    out = [MAGIC, struct.pack("<HH", *version)]
    for tag in SECTIONS:
        # END carries the CRC-32 of every byte before it, so that no flipped
        # byte anywhere (version fields included) goes unnoticed.
        payload = struct.pack("<I", zlib.crc32(b"".join(out))) if tag == "END " else sections[tag]
        t = tag.encode("ascii")
        out.append(t + struct.pack("<I", len(payload)))
        out.append(payload)
        out.append(struct.pack("<I", zlib.crc32(t + payload)))
    return b"".join(out)


def version(data: bytes) -> tuple[int, int]:
    """(major, minor) of a stream whose container `unpack` accepted."""
    return struct.unpack_from("<HH", data, len(MAGIC))


def is_progressive(data: bytes) -> bool:
    """Whether `data` has the progressive layout of version 2.3 (docs/format.md section 10): a
    minor version of 3 or more and `LEVS` as its sixth section (framing only, no CRC checked)."""
    if len(data) < len(MAGIC) + 4 or bytes(data[: len(MAGIC)]) != MAGIC or \
            struct.unpack_from("<HH", data, len(MAGIC)) < (VERSION[0], 3):
        return False
    pos = len(MAGIC) + 4
    for _ in range(5):
        if pos + 8 > len(data):
            return False
        pos += 12 + struct.unpack_from("<I", data, pos + 4)[0]
    return bytes(data[pos: pos + 4]) == b"LEVS"


def unpack(data: bytes) -> dict[str, bytes]:
    """Split a stream into its sections, checking magic, version, order, lengths and CRCs."""
    data = bytes(data)
    if len(data) < len(MAGIC) + 4:
        raise StreamError("container", f"{len(data)} bytes is too short for a pmcdt stream")
    if data[: len(MAGIC)] != MAGIC:
        raise StreamError("container", "not a pmcdt stream (bad magic bytes)")
    major, minor = struct.unpack_from("<HH", data, len(MAGIC))
    if major != VERSION[0]:
        raise StreamError("container", f"format version {major}.{minor} is not supported "
                                       f"(this decoder reads {VERSION[0]}.x)")
    pos = len(MAGIC) + 4
    sections: dict[str, bytes] = {}
    for tag in SECTIONS:
        if tag == "END ":
            whole = zlib.crc32(data[:pos])
        if pos + 8 > len(data):
            raise StreamError(tag, f"truncated: the stream ends at byte {len(data)} before it")
        found = data[pos: pos + 4]
        if found != tag.encode("ascii"):
            raise StreamError(tag, f"expected at byte {pos}, found tag {found!r}")
        (length,) = struct.unpack_from("<I", data, pos + 4)
        end = pos + 8 + length
        if end + 4 > len(data):
            raise StreamError(tag, f"truncated: declares {length} bytes, the stream ends first")
        payload = data[pos + 8: end]
        (crc,) = struct.unpack_from("<I", data, end)
        if crc != zlib.crc32(found + payload):
            raise StreamError(tag, "checksum mismatch (corrupt data)")
        sections[tag] = payload
        pos = end + 4
    if pos != len(data):
        raise StreamError("END", f"{len(data) - pos} unexpected bytes after the end")
    if sections["END "] != struct.pack("<I", whole):
        raise StreamError("END", "whole-stream checksum mismatch (corrupt container)")
    return sections


def section_sizes(data: bytes) -> dict[str, int]:
    """Bytes per section, framing (tag, length, CRC) included, plus the container header."""
    sections = unpack(data)
    sizes = {"container": len(MAGIC) + 4}
    for tag in SECTIONS:
        sizes[tag.strip()] = len(sections[tag]) + 12
    return sizes


def read_varint(data: bytes, pos: int, section: str, what: str = "a varint") -> tuple[int, int]:
    """The unsigned LEB128 integer at `pos` and the position after it (section 2 of
    docs/format.md): at most 6 bytes, no over-long encoding, below 2^40."""
    v = 0
    for k in range(VARINT_BYTES):
        if pos + k >= len(data):
            raise StreamError(section, f"{what} is truncated")
        b = data[pos + k]
        v |= (b & 0x7F) << (7 * k)
        if not b & 0x80:
            if b == 0 and k > 0:
                raise StreamError(section, f"{what} is over-long (a zero last byte)")
            if v >= VARINT_LIMIT:
                raise StreamError(section, f"{what} of {v} is 2^40 or more")
            return v, pos + k + 1
    raise StreamError(section, f"{what} runs over {VARINT_BYTES} bytes")


def inflate(section: str, payload: bytes, size: int | None = None, at_most: int | None = None,
            limit: int = MAX_INFLATED) -> bytes:
    """Inflate one complete zlib stream that fills the whole payload.

    Parameters
    ----------
    size : int, optional
        The exact size it must inflate to, when the format knows it.
    at_most : int, optional
        The most the format allows it to inflate to.
    limit : int
        This decoder's own limit (`MAX_INFLATED` unless the caller says otherwise).

    Nothing beyond the smallest of these (and of `DEFLATE_RATIO` times the payload) is
    inflated: a zlib bomb stops there.
    """
    if size is not None and size > DEFLATE_RATIO * len(payload):
        raise StreamError(section, f"{len(payload):,} deflate bytes cannot inflate to the "
                                   f"{size:,} bytes declared")
    if size is not None and size > limit:
        raise StreamError(section, f"declares {size:,} inflated bytes, beyond this "
                                   f"decoder's limit of {limit:,} (max_inflated)")
    allowed = DEFLATE_RATIO * len(payload)
    if at_most is not None:
        allowed = min(allowed, at_most)
    cap = size if size is not None else min(allowed, limit)
    d = zlib.decompressobj()
    try:
        out = d.decompress(payload, cap + 1)
    except zlib.error as e:
        raise StreamError(section, f"bad deflate data ({e})") from None
    if len(out) > cap:
        raise StreamError(section, f"inflates to more than {cap:,} bytes" + (
            " (this decoder's limit, max_inflated)" if size is None and cap < allowed else ""))
    if not d.eof:
        raise StreamError(section, "truncated deflate data")
    if d.unused_data:
        raise StreamError(section, f"{len(d.unused_data)} bytes after the deflate data")
    if size is not None and len(out) != size:
        raise StreamError(section, f"inflates to {len(out):,} bytes, {size:,} expected")
    return out


def deflate(payload: bytes, level: int = 9) -> bytes:
    return zlib.compress(payload, level)


#: Attribute texts longer than this are deflated at level 6, not 9: on the 1.2 MB table of
#: 100,000 parcels level 9 took 2.6x level 6's time for 0.6 % of the compressed table
#: (0.2 % of the stream); below it the time is small and level 9 stays.
ATTR_FAST_DEFLATE = 1 << 20


def deflate_attributes(raw: bytes) -> bytes:
    """The zlib stream of an ATTR text (docs/format.md, section 7): level 9, or 6 for a
    text beyond `ATTR_FAST_DEFLATE` bytes (any level decodes alike)."""
    return deflate(raw, 6 if len(raw) > ATTR_FAST_DEFLATE else 9)


def require(section: str, ok: bool, message: str) -> None:
    if not ok:
        raise StreamError(section, message)
