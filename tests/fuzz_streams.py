"""A fuzz target for the stream decoder: sections mutated behind valid checksums.

`mutant(base, data)` turns fuzzer bytes into a hostile stream: counts in HEAD set to
interesting values, payload bytes overwritten, cut or inserted, the inflated content of a
zlib-coded section changed and compressed again (so the attack reaches what lies behind
the deflate layer), JSON values of ATTR replaced; every CRC is recomputed.  `check` decodes
it: a DecodedMap or a StreamError, nothing else, in bounded time.

Run on demand with coverage guidance (atheris, ``pip install atheris``)::

    python tests/fuzz_streams.py [-max_total_time=600]   # or: make fuzz

tests/test_fuzz_streams.py runs the same target briefly under hypothesis (PMCDT_FUZZ_EXAMPLES,
default 150) and compares the two decoders on a seeded corpus.
"""

from __future__ import annotations

import random
import struct
import sys
import zlib
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from pmcdt.codec import StreamError, decode  # noqa: E402
from pmcdt.codec import stream as S  # noqa: E402
from pmcdt.codec.container import pack, unpack  # noqa: E402

#: The decoders' inflation limit under fuzzing.
LIMIT = 1 << 22
_INTERESTING = [0, 1, 2, 3, 7, 8, 255, 256, 2**16, 2**24, 2**27, 2**31, 2**32 - 1, 2**32,
                2**40 - 1]
_JSON = [b"NaN", b"Infinity", b"1e400", b"-0", b"9007199254740993", b"9007199254740992",
         b'"Infinity"', b'"2021-02-30"', b'"zz"', b"[]", b"{}", b"null", b"true", b'"\\ud800"',
         b"[" * 70 + b"]" * 70, b'"' + b"a" * 100 + b'"']


class Bytes:
    """Fuzzer bytes as numbers (zeros once they run out)."""

    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def int(self, n: int) -> int:
        """0 <= value < n."""
        if n <= 1:
            return 0
        k = (n.bit_length() + 7) // 8
        chunk = self.data[self.pos:self.pos + k]
        self.pos += k
        return int.from_bytes(chunk.ljust(k, b"\0"), "little") % n

    def bytes(self, n: int) -> bytes:
        out = self.data[self.pos:self.pos + n]
        self.pos += n
        return out.ljust(n, b"\0")


def _zlib_sections(profile: str) -> tuple[str, ...]:
    return ("NODE", "EDGE", "CONS", "FACE", "ATTR") if profile == "paper" else ("ATTR",)


def mutant(base: bytes, data: bytes) -> bytes:
    src = Bytes(data)
    s = unpack(base)
    del s["END "]
    h = S.read_header(s["HEAD"])
    for _ in range(1 + src.int(3)):
        op = src.int(6)
        tag = ("HEAD", "NODE", "EDGE", "CONS", "FACE", "ATTR")[src.int(6)]
        p = bytearray(s[tag])
        if op == 0:  # a count set to an interesting value
            key = S._COUNTS[src.int(len(S._COUNTS))]
            v = _INTERESTING[src.int(len(_INTERESTING))]
            h["counts"][key] = max(0, v + src.int(3) - 1) % (1 << 40)
            s["HEAD"] = S._write_header(h)
            continue
        if op == 1 and p:  # bytes overwritten
            for _ in range(1 + src.int(4)):
                p[src.int(len(p))] = src.int(256)
        elif op == 2:  # cut
            del p[src.int(len(p) + 1):]
        elif op == 3:  # bytes inserted
            at = src.int(len(p) + 1)
            p[at:at] = src.bytes(1 + src.int(8))
        elif op == 4 and tag in _zlib_sections(h["profile"]):
            p = bytearray(_rezip(tag, bytes(p), src))
        elif op == 5:
            p = bytearray(_json_mutant(bytes(s["ATTR"]), src))
            tag = "ATTR"
        s[tag] = bytes(p)
    return pack(s)


def _inflated(tag: str, payload: bytes) -> bytes | None:
    try:
        return S.attribute_text(payload) if tag == "ATTR" else zlib.decompress(payload)
    except (ValueError, zlib.error):
        return None


def _zipped(tag: str, raw: bytes) -> bytes:
    z = zlib.compress(raw, 6)
    return S._varint(len(raw)) + z if tag == "ATTR" else z


def _rezip(tag: str, payload: bytes, src: Bytes) -> bytes:
    """The inflated content changed (a u32 set to an interesting value, bytes cut)."""
    raw = _inflated(tag, payload)
    if raw is None:
        return payload
    raw = bytearray(raw)
    if src.int(2) and len(raw) >= 4:
        at = src.int(len(raw) - 3)
        raw[at:at + 4] = struct.pack("<I", _INTERESTING[src.int(len(_INTERESTING))] % 2**32)
    else:
        del raw[src.int(len(raw) + 1):]
    return _zipped(tag, bytes(raw))


def _json_mutant(payload: bytes, src: Bytes) -> bytes:
    """ATTR with one JSON value (a number, string or literal) replaced."""
    raw = _inflated("ATTR", payload)
    if raw is None:
        return payload
    import re

    spots = [m.span() for m in re.finditer(rb'-?\d+(?:\.\d+)?(?:[eE][-+]?\d+)?|"[^"\\]*"|null',
                                           raw)]
    if not spots:
        return payload
    a, b = spots[src.int(len(spots))]
    return _zipped("ATTR", raw[:a] + _JSON[src.int(len(_JSON))] + raw[b:])


def outcome(data: bytes) -> str:
    """``"ok"`` or ``"StreamError <section>"``; anything else raises."""
    try:
        decode(data, max_inflated=LIMIT)
    except StreamError as e:
        return f"StreamError {e.section}"
    return "ok"


def bases() -> list[bytes]:
    from test_codec import make_map

    from pmcdt.codec import encode

    tm = make_map(9, n=40, span=60, n_steiner=6)
    tm.features = [{"id": f["id"], "properties": {**f["properties"], "when": "2020-01-02"}}
                   for f in tm.features]
    tm.column_types = {"when": "date", "ratio": "float"}
    return [encode(tm, "compact"), encode(tm, "paper")]


def corpus(n: int, seed: int = 0) -> list[bytes]:
    """`n` seeded mutants of the bases (the differential corpus)."""
    rng = random.Random(seed)
    b = bases()
    return [mutant(b[k % len(b)], rng.randbytes(64)) for k in range(n)]


def _instrument(atheris) -> None:
    """Coverage of the codec's own Python functions guides the mutations (all of numpy
    instrumented would take minutes)."""
    import inspect

    for name, mod in list(sys.modules.items()):
        if name.startswith("pmcdt.codec"):
            for attr, f in vars(mod).items():
                if inspect.isfunction(f) and f.__module__ == name:
                    setattr(mod, attr, atheris.instrument_func(f))


def main() -> None:  # pragma: no cover - the atheris entry point
    import atheris

    b = bases()

    def one(data: bytes) -> None:
        if data:
            outcome(mutant(b[data[0] % len(b)], data[1:]))

    _instrument(atheris)
    atheris.Setup(sys.argv, one)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
