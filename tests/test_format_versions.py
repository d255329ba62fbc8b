"""Every format version still decodes, and version 2.4's node coding (docs/format.md 5.1).

tests/data/vectors holds streams written by the encoders of earlier versions (2.2 single-level
streams, a 2.3 progressive stream) with what the reference decoder of their day read from them;
both decoders (this one, and web/test/vectors.test.js) must still read exactly that.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from test_codec import make_map

from pmcdt import _core
from pmcdt.codec import StreamError, container, decode, encode

VECTORS = Path(__file__).parent / "data" / "vectors"
NAMES = sorted(p.stem for p in VECTORS.glob("*.pmcdt"))


def view(d) -> dict:
    """What the vectors store of a decoded map; triangles as a set (their order is free), each
    with its feature."""
    return {"points": d.points.tolist(), "edges": d.edges.tolist(),
            "edgeIsMap": d.edge_is_map.astype(int).tolist(), "features": list(d.features),
            "nOriginal": d.n_original, "steiner": d.is_steiner.astype(int).tolist(),
            "triangles": triangle_faces(d.triangles.tolist(), d.triangle_face.tolist())}


def triangle_faces(triangles: list, faces: list) -> dict:
    return {tuple(sorted(t)): f for t, f in zip(triangles, faces)}


def stored(name: str) -> dict:
    ref = json.loads((VECTORS / f"{name}.json").read_text())
    ref["triangles"] = triangle_faces(ref["triangles"], ref.pop("triangleFace"))
    return ref


def test_vectors_cover_every_older_version():
    versions = {struct.unpack_from("<HH", (VECTORS / f"{n}.pmcdt").read_bytes(), 8) for n in NAMES}
    assert {(2, 2), (2, 3)} <= versions and container.VERSION == (2, 4)


@pytest.mark.parametrize("name", NAMES)
def test_older_streams_decode_to_what_they_held(name):
    data = (VECTORS / f"{name}.pmcdt").read_bytes()
    assert view(decode(data, _stream_order=True)) == stored(name)


def test_the_same_map_in_version_2_4_decodes_to_what_version_2_2_held():
    data = encode(make_map(1, n=40, span=60), "compact")  # as v2.2-small was made
    assert struct.unpack_from("<HH", data, 8) == (2, 4)
    old = (VECTORS / "v2.2-small.pmcdt").read_bytes()
    assert container.unpack(data)["NODE"] != container.unpack(old)["NODE"]
    assert view(decode(data, _stream_order=True)) == stored("v2.2-small")


def test_only_node_and_the_version_differ_from_version_2_2():
    data = encode(make_map(1, n=40, span=60), "compact")
    new, old = container.unpack(data), container.unpack((VECTORS / "v2.2-small.pmcdt").read_bytes())
    assert [t for t in container.SECTIONS if new[t] != old[t]] == ["NODE", "END "]


def random_walk(rng, n: int, step: int, steiner: float = 0.0):
    xy = np.cumsum(rng.integers(-step, step + 1, (n, 2)), axis=0)
    xy -= xy.min(axis=0)
    flags = (rng.random(n) < steiner).astype(np.uint8)
    return np.ascontiguousarray(xy, np.int64), flags


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 300),
       step=st.sampled_from([1, 40, 3000, 2**20, 2**29]), steiner=st.sampled_from([0.0, 0.3]))
def test_nodes_round_trip_in_every_coding(seed, n, step, steiner):
    xy, flags = random_walk(np.random.default_rng(seed), n, step, steiner)
    xy = np.minimum(xy, 2**30 - 1)
    for minor in (2, 3, 4):
        data = _core.encode_nodes(xy, flags, minor)
        got, got_flags = _core.decode_nodes(data, n, minor)
        np.testing.assert_array_equal(got, xy)
        np.testing.assert_array_equal(got_flags, flags)


def mode(payload: bytes) -> int:
    """2.4's first decision (fresh model, p = 1/2): the code's top bit after the zero byte."""
    return payload[1] >> 7


def test_classes_are_written_for_real_looking_deltas_and_gamma_for_repeated_values():
    xy, flags = random_walk(np.random.default_rng(3), 2000, 3000)
    assert mode(_core.encode_nodes(xy, flags)) == 0
    # A rectilinear grid of 500-unit steps: the low bits repeat, gamma models them.
    steps = np.random.default_rng(4).choice([-1000, -500, 0, 500, 1000], (2000, 2))
    grid = np.cumsum(steps, axis=0)
    grid = np.ascontiguousarray(grid - grid.min(axis=0), np.int64)
    assert mode(_core.encode_nodes(grid, flags)) == 1
    gamma = _core.encode_nodes(grid, flags, 2)
    assert len(_core.encode_nodes(grid, flags)) <= len(gamma) + 1


class Encoder:
    """The range encoder of section 5.0 over named bit models, with direct bits: payloads no
    reference encoder writes (a class beyond 30), to check that decoders reject them."""

    def __init__(self):
        self.low, self.range, self.cache, self.pending, self.out = 0, 0xFFFFFFFF, 0, 1, []
        self.models: dict = {}

    def _shift(self):
        if self.low < 0xFF000000 or self.low >= 1 << 32:
            carry, byte = self.low >> 32, self.cache
            while True:
                self.out.append((byte + carry) & 0xFF)
                byte = 0xFF
                self.pending -= 1
                if self.pending == 0:
                    break
            self.cache = (self.low >> 24) & 0xFF
        self.pending += 1
        self.low = (self.low & 0x00FFFFFF) << 8

    def _norm(self):
        while self.range < 1 << 24:
            self.range <<= 8
            self._shift()

    def bit(self, key, b: int) -> None:
        p, n = self.models.get(key, (32768, 0))
        bound = (self.range >> 16) * p
        if b:
            self.low += bound
            self.range -= bound
        else:
            self.range = bound
        d = min(2 * n + 3, 128)
        p = p - 2 * p // d if b else p + 2 * (65536 - p) // d
        self.models[key] = (p, min(n + 1, 63))
        self._norm()

    def direct(self, v: int, n: int) -> None:
        self.range >>= n
        self.low += v * self.range
        self._norm()

    def finish(self) -> bytes:
        for _ in range(5):
            self._shift()
        return bytes(self.out)


def class_31_payload() -> bytes:
    """Mode 0, node 0 at (0, 0), then an original vertex whose dx has size class 31."""
    e = Encoder()
    e.bit("mode", 0)
    e.bit(("ST", 0), 0)
    for _ in range(4):
        e.direct(0, 15)
    e.bit(("ST", 0), 0)
    node = 1
    for _ in range(5):
        e.bit(("TX", 0, node), 1)
        node = 2 * node + 1
    for _ in range(40):
        e.bit("pad", 0)
    return e.finish()


def test_the_encoder_of_the_tests_is_the_core_s():
    # Mode 0, node 0 at (2^29 + 5, 2^29 + 9) by direct bits: the bytes the core writes.
    e = Encoder()
    e.bit("mode", 0)
    e.bit(("ST", 0), 0)
    for v in (1 << 14, 5, 1 << 14, 9):
        e.direct(v, 15)
    node = np.array([[(1 << 29) + 5, (1 << 29) + 9]], np.int64)
    assert e.finish() == _core.encode_nodes(node, np.zeros(1, np.uint8))


def test_a_size_class_beyond_30_is_rejected():
    with pytest.raises(ValueError, match="class 31"):
        _core.decode_nodes(class_31_payload(), 2, 4)


def test_corrupt_node_payloads_are_rejected_naming_the_section():
    data = encode(make_map(2, n=200, span=300), "compact")
    s = container.unpack(data)
    rng = np.random.default_rng(7)
    rejected = 0
    for _ in range(100):
        bad = bytearray(s["NODE"])
        k = int(rng.integers(1, len(bad)))
        bad[k] ^= 1 << int(rng.integers(0, 8))
        try:
            decode(container.pack(dict(s, NODE=bytes(bad))))
        except StreamError as e:
            assert e.section in {"NODE", "CONS", "EDGE", "FACE", "ATTR"}, e
            rejected += 1
    assert rejected > 80
