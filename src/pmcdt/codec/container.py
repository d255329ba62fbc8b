"""The .pmcdt container: magic, version, then checksummed sections (docs/format.md)."""

from __future__ import annotations

import struct
import zlib

MAGIC = b"\x89PMC\r\n\x1a\n"
VERSION = (2, 1)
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


def pack(sections: dict[str, bytes]) -> bytes:
    """Serialize the sections (all of `SECTIONS` but END, which is computed) into a stream."""
    out = [MAGIC, struct.pack("<HH", *VERSION)]
    for tag in SECTIONS:
        # END carries the CRC-32 of every byte before it, so that no flipped
        # byte anywhere (version fields included) goes unnoticed.
        payload = struct.pack("<I", zlib.crc32(b"".join(out))) if tag == "END " else sections[tag]
        t = tag.encode("ascii")
        out.append(t + struct.pack("<I", len(payload)))
        out.append(payload)
        out.append(struct.pack("<I", zlib.crc32(t + payload)))
    return b"".join(out)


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


def inflate(section: str, payload: bytes) -> bytes:
    """Inflate one complete zlib stream that fills the whole payload."""
    d = zlib.decompressobj()
    try:
        out = d.decompress(payload)
    except zlib.error as e:
        raise StreamError(section, f"bad deflate data ({e})") from None
    if not d.eof:
        raise StreamError(section, "truncated deflate data")
    if d.unused_data:
        raise StreamError(section, f"{len(d.unused_data)} bytes after the deflate data")
    return out


def deflate(payload: bytes) -> bytes:
    return zlib.compress(payload, 9)


def require(section: str, ok: bool, message: str) -> None:
    if not ok:
        raise StreamError(section, message)
