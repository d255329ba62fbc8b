"""Encode a triangulated map into a .pmcdt stream and decode it back (docs/format.md).

The encoder's input is a `TriangulatedMap`: grid nodes (original vertices
first, then Steiner points), the map edges between them, the canonical
triangulation and the feature of every triangle.  The stream carries only the
nodes, one bit per canonical edge, the explicit constraints, what identifies
each face and the attributes; the decoder rebuilds the triangulation itself.
"""

from __future__ import annotations

import json
import struct
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..constrained import DelaunayMesh
from ..geometry import edge_keys, keys_in, unique_keys
from ..planarmap.model import Grid
from . import container
from .attributes import attribute_table, encode_table, json_features, read_attribute_table
from .container import StreamError, deflate, inflate, require
from .decoded import DecodedMap
from .order import stream_order

PROFILES = ("compact", "paper")


@dataclass
class TriangulatedMap:
    """What the encoder needs: a map embedded in a canonical (constrained) Delaunay triangulation.

    Attributes
    ----------
    points : (N, 2) int64
        Grid coordinates; the first `n_original` are the map's own vertices,
        the rest Steiner points.
    n_original : int
    map_edges : (K, 2) int
        Node pairs that are map edges (every chain edge, constraints included).
    triangles : (M, 3) int
        The canonical triangulation of `points` (constrained by `constraints`).
    triangle_feature : (M,) int
        Feature index of every triangle, -1 outside every feature.
    features : list of dict
        ``{"id": ..., "properties": {...}}`` per feature index.
    grid : Grid
    constraints : (C, 2) int
        Map edges sent explicitly (usually none).
    column_types : dict of str to str
        The type of each attribute column whose JSON values need one (`attributes.TYPES`).
    """

    points: NDArray[np.int64]
    n_original: int
    map_edges: NDArray[np.int64]
    triangles: NDArray[np.int32]
    triangle_feature: NDArray[np.int64]
    features: list[dict[str, Any]]
    grid: Grid
    constraints: NDArray[np.int64] = field(default_factory=lambda: np.empty((0, 2), np.int64))
    column_types: dict[str, str] = field(default_factory=dict)


def _pairs(keys: NDArray[np.int64]) -> NDArray[np.int64]:
    """The (from, to) pairs of `edge_keys`."""
    return np.stack([keys >> 32, keys & 0xFFFFFFFF], axis=1)


def _region_features(region: NDArray, n_regions: int, tri_feature: NDArray) -> NDArray[np.int64]:
    """The single feature of each region; raises when a region mixes features."""
    out = np.full(n_regions, -2, dtype=np.int64)
    out[region] = tri_feature
    bad = np.flatnonzero(out[region] != tri_feature)
    if len(bad):
        t = int(bad[0])
        raise ValueError(f"triangle {t} (feature {int(tri_feature[t])}) shares a region with "
                         f"feature {int(out[region[t]])}: the map edges do not separate them")
    return out


def encode(tm: TriangulatedMap, profile: str = "compact", verify: bool = True) -> bytes:
    """Encode a triangulated map as a .pmcdt stream.

    Parameters
    ----------
    tm : TriangulatedMap
    profile : {"compact", "paper"}
        ``"paper"``: the paper's plain bitmap, raw coordinates and one seed
        point per face, each deflate-compressed.  ``"compact"``: context-modelled
        range coding, faces identified without coordinates.
    verify : bool
        Decode the stream again and check it gives back the same map.

    Returns
    -------
    bytes
    """
    if profile not in PROFILES:
        raise ValueError(f"profile must be one of {PROFILES}, got {profile!r}")
    pts = np.asarray(tm.points, dtype=np.int64)
    n = len(pts)
    map_keys = unique_keys(edge_keys(tm.map_edges))
    cons = unique_keys(edge_keys(tm.constraints))

    if profile == "compact":
        pairs = _pairs(map_keys)
        # The walk takes constraint edges first where it has a choice: between consecutive
        # nodes a constraint costs a fraction of a bit, between others about 20 bits.
        order = stream_order(pts, tm.n_original, pairs, _pairs(cons))
    else:
        order = np.arange(n, dtype=np.int64)
    new = np.empty(n, dtype=np.int64)
    new[order] = np.arange(n)
    P = np.ascontiguousarray(pts[order])
    steiner = np.ascontiguousarray((order >= tm.n_original).astype(np.uint8))
    tri = new[np.asarray(tm.triangles, dtype=np.int64)].astype(np.int32)
    cons_new = edge_keys(np.stack([new[cons >> 32], new[cons & 0xFFFFFFFF]], axis=1))
    cons_new.sort()
    mesh = DelaunayMesh(P)
    dt_edges = None
    if len(cons_new):
        # A constraint that is a Delaunay edge changes nothing (the constrained
        # triangulation keeps every Delaunay edge that crosses no constraint),
        # and the compact profile never sends one.
        dt_edges = mesh.edges()[0]
        cons_new = cons_new[~keys_in(cons_new, edge_keys(dt_edges))]
    cons_pairs = _pairs(cons_new)
    if len(cons_pairs):
        mesh.constrain(cons_pairs)
    # The decoder rebuilds the canonical triangulation: the map must live on exactly it.
    if not _same_triangles(tri, mesh.triangles()):
        raise ValueError("the triangles are not the canonical (constrained) Delaunay "
                         "triangulation of the points; use pmcdt.delaunay, "
                         "pmcdt.constrained_delaunay or pmcdt.canonicalize")
    # The same triangles (checked just above), so the mesh's edges are those of `tri`, and
    # its constraint flags the edges whose bits the stream leaves out.
    edges, known = mesh.edges()
    ekeys = edge_keys(edges)
    mk = unique_keys(edge_keys(np.stack([new[map_keys >> 32], new[map_keys & 0xFFFFFFFF]],
                                        axis=1)))
    bits = keys_in(ekeys, mk)
    if bits.sum() != len(mk):
        missing = mk[~keys_in(mk, ekeys)][0]
        raise ValueError(f"map edge ({order[missing >> 32]}, {order[missing & 0xFFFFFFFF]}) is "
                         "not an edge of the triangulation")
    bits_u8 = np.ascontiguousarray(bits.astype(np.uint8))
    known = known.view(np.uint8)
    region, n_regions = _core.label_regions(np.ascontiguousarray(tri), edges, bits_u8, n)
    rfeat = _region_features(region, n_regions, np.asarray(tm.triangle_feature, np.int64))

    # Number features in order of first appearance over the regions; features with no area
    # (rows kept with an empty geometry) follow, in the table only.
    first = [int(f) for f in dict.fromkeys(rfeat.tolist()) if f >= 0]
    first += sorted(set(range(len(tm.features))) - set(first))
    renum = np.full(len(tm.features) + 1, -1, dtype=np.int64)
    renum[first] = np.arange(len(first))
    rfeat_new = np.where(rfeat >= 0, renum[rfeat], -1)
    # As a decoder reads them back (the table and the self-check both need them so).
    features = json_features([tm.features[f] for f in first], tm.column_types)

    header = {
        "profile": profile,
        "grid": {"origin": list(map(float, tm.grid.origin)),
                 "scale": list(map(float, tm.grid.scale)), "crs": tm.grid.crs},
        "counts": {"nodes": n, "original": int(tm.n_original), "triangles": len(tri),
                   "edges": len(edges), "map_edges": int(bits.sum()),
                   "constraints": len(cons_pairs), "regions": int(n_regions),
                   "features": len(features)},
    }
    sections = {
        "HEAD": _write_header(header),
        # No constraints: an empty payload.
        "CONS": b"" if len(cons_pairs) == 0 else (
            _core.encode_constraints(cons_pairs.astype(np.int32), dt_edges, n)
            if profile == "compact" else deflate(cons_pairs.astype("<u4").tobytes())),
        "ATTR": deflate(encode_table(attribute_table(features, tm.column_types))),
    }
    if profile == "compact":
        sections["NODE"] = _core.encode_nodes(P, steiner)
        sections["EDGE"] = _core.encode_edge_bits(edges, bits_u8, steiner, known)
        sections["FACE"] = _core.encode_regions(np.ascontiguousarray(rfeat_new))
    else:
        sections["NODE"] = deflate(P.astype("<u4").tobytes())
        sections["EDGE"] = deflate(np.packbits(bits).tobytes())
        sections["FACE"] = deflate(_paper_seeds(P, tri, region, rfeat_new))
    data = container.pack(sections)
    if verify:
        _verify(data, P, tri, rfeat_new[region], features)
    return data


_SEED = struct.Struct("<qqi")


def _paper_seeds(P: NDArray, tri: NDArray, region: NDArray, rfeat: NDArray) -> bytes:
    """One seed per face with a feature: 3 x the centroid of one of its triangles, exact."""
    first_tri = np.full(len(rfeat), -1, dtype=np.int64)
    first_tri[region[::-1]] = np.arange(len(region))[::-1]
    out = bytearray()
    for r in np.flatnonzero(rfeat >= 0):
        s = P[tri[first_tri[r]]].sum(axis=0)
        out += _SEED.pack(int(s[0]), int(s[1]), int(rfeat[r]))
    return bytes(out)


def _sorted_triangles(t: NDArray, f: NDArray | None = None):
    """Triangles as sorted vertex triples in lexicographic order (and their faces)."""
    t = np.sort(np.asarray(t, dtype=np.int64), axis=1)
    n = int(t.max(initial=0)) + 1
    if n < 2**21:  # one int64 key per triangle: a radix sort instead of a three-key lexsort
        key = (t[:, 0] * n + t[:, 1]) * n + t[:, 2]
        order = np.argsort(key, kind="stable")
    else:
        order = np.lexsort((t[:, 2], t[:, 1], t[:, 0]))
    return t[order], (None if f is None else np.asarray(f)[order])


def _same_triangles(a: NDArray, b: NDArray) -> bool:
    return len(a) == len(b) and np.array_equal(_sorted_triangles(a)[0], _sorted_triangles(b)[0])


def _verify(data: bytes, P: NDArray, tri: NDArray, tri_face: NDArray, features: list) -> None:
    d = decode(data, _stream_order=True)
    (ta, fa), (tb, fb) = _sorted_triangles(tri, tri_face), _sorted_triangles(d.triangles,
                                                                            d.triangle_face)
    if not (np.array_equal(d.points, P) and np.array_equal(ta, tb) and np.array_equal(fa, fb)
            and d.features == features):
        raise AssertionError("pmcdt encoder self-check failed: the stream does not decode to "
                             "the map it was made from (please report this as a bug)")


def decode(data: bytes, _stream_order: bool = False) -> DecodedMap:
    """Decode a .pmcdt stream.

    Raises
    ------
    StreamError
        (a ValueError) naming the section at fault when the stream is corrupt,
        truncated, foreign or inconsistent; a stream is never decoded into a
        wrong map.
    """
    s = container.unpack(data)
    header = read_header(s["HEAD"])
    c = header["counts"]
    profile = header["profile"]
    n = c["nodes"]

    if profile == "compact":
        try:
            P, steiner = _core.decode_nodes(s["NODE"], n)
        except ValueError as e:
            raise StreamError("NODE", str(e)) from None
    else:
        raw = inflate("NODE", s["NODE"])
        require("NODE", len(raw) == 8 * n, f"{len(raw)} bytes for {n} nodes")
        P = np.frombuffer(raw, dtype="<u4").reshape(n, 2).astype(np.int64)
        steiner = (np.arange(n) >= c["original"]).astype(np.uint8)
    require("NODE", int((steiner == 0).sum()) == c["original"],
            f"{int((steiner == 0).sum())} original nodes, the header says {c['original']}")

    # One Delaunay triangulation: the compact CONS section is read against its edges, then
    # the constraints go into the same mesh (docs/format.md section 4).
    try:
        mesh = DelaunayMesh(P)
    except ValueError as e:
        raise StreamError("NODE", f"the nodes do not triangulate: {e}") from None
    cons = _read_constraints(s["CONS"], c["constraints"], n, profile, mesh)
    if len(cons):
        try:
            mesh.constrain(cons)
        except ValueError as e:
            raise StreamError("CONS", f"the constraints do not fit the nodes: {e}") from None
    tri = mesh.triangles()
    require("NODE", len(tri) == c["triangles"],
            f"the triangulation has {len(tri)} triangles, the header says {c['triangles']}")
    edges, known = mesh.edges()
    known = known.view(np.uint8)
    require("EDGE", len(edges) == c["edges"],
            f"the triangulation has {len(edges)} edges, the header says {c['edges']}")

    if profile == "compact":
        try:
            bits = _core.decode_edge_bits(s["EDGE"], edges, np.ascontiguousarray(steiner), known)
        except ValueError as e:
            raise StreamError("EDGE", str(e)) from None
    else:
        raw = inflate("EDGE", s["EDGE"])
        require("EDGE", len(raw) == (len(edges) + 7) // 8, "bitmap length differs from the edges")
        bits = np.unpackbits(np.frombuffer(raw, np.uint8))
        require("EDGE", not bits[len(edges):].any(), "nonzero padding bits")
        bits = np.ascontiguousarray(bits[: len(edges)])
    require("EDGE", int(bits.sum()) == c["map_edges"],
            f"{int(bits.sum())} map edges, the header says {c['map_edges']}")
    if len(cons):  # `known` flags exactly the constraint edges
        require("CONS", bool(bits[known.astype(bool)].all()),
                "an explicit constraint is not marked as a map edge")

    region, n_regions = _core.label_regions(np.ascontiguousarray(tri), edges, bits, n)
    require("FACE", n_regions == c["regions"],
            f"{n_regions} regions, the header says {c['regions']}")
    if profile == "compact":
        try:
            rfeat = _core.decode_regions(s["FACE"], n_regions)
        except ValueError as e:
            raise StreamError("FACE", str(e)) from None
    else:
        rfeat = _read_seeds(inflate("FACE", s["FACE"]), P, tri, region, n_regions)
    require("FACE", int(rfeat.max(initial=-1)) < c["features"],
            "a face refers to a feature that does not exist")

    try:
        features, types = read_attribute_table(
            json.loads(inflate("ATTR", s["ATTR"]).decode("utf-8")))
    except (ValueError, KeyError, TypeError) as e:
        raise StreamError("ATTR", f"not a valid attribute table ({e})") from None
    require("ATTR", len(features) == c["features"],
            f"{len(features)} features, the header says {c['features']}")

    grid = Grid(tuple(header["grid"]["origin"]), tuple(header["grid"]["scale"]),
                header["grid"]["crs"], method="stream")
    dm = DecodedMap.from_stream(P, steiner.astype(bool), tri, rfeat[region], edges,
                                bits.astype(bool), cons, features, grid, profile,
                                mesh.halfedges(), types)
    return dm if _stream_order else dm.originals_first()


def _read_constraints(payload: bytes, count: int, n: int, profile: str,
                      mesh: DelaunayMesh) -> NDArray[np.int64]:
    """The CONS section: sorted (from, to) pairs (section 4 of docs/format.md); `mesh` is the
    Delaunay triangulation of the `n` nodes, not yet constrained."""
    if count == 0:
        require("CONS", payload == b"", "no constraints, yet the payload is not empty")
        return np.empty((0, 2), dtype=np.int64)
    if profile == "compact":
        dt_edges = mesh.edges()[0]
        try:
            cons = _core.decode_constraints(payload, count, dt_edges, n).astype(np.int64)
        except ValueError as e:
            raise StreamError("CONS", str(e)) from None
        return cons[np.lexsort((cons[:, 1], cons[:, 0]))]
    raw = inflate("CONS", payload)
    require("CONS", len(raw) == 8 * count, "constraint count differs from the header")
    cons = np.frombuffer(raw, dtype="<u4").reshape(-1, 2).astype(np.int64)
    require("CONS", bool(np.all(cons < n)), "constraint refers to a node that does not exist")
    return cons


_COUNTS = ("nodes", "original", "triangles", "edges", "map_edges", "constraints", "regions",
           "features")
_VARINT_LIMIT = 1 << 40


def _varint(v: int) -> bytes:
    out = bytearray()
    while True:
        b = v & 0x7F
        v >>= 7
        out.append(b | (0x80 if v else 0))
        if not v:
            return bytes(out)


def _write_header(h: dict) -> bytes:
    """HEAD (docs/format.md section 2): fixed binary fields, varint counts."""
    g = h["grid"]
    crs = None if g["crs"] is None else g["crs"].encode("utf-8")
    out = [bytes([PROFILES.index(h["profile"])]),
           struct.pack("<4d", *g["origin"], *g["scale"]),
           _varint(0 if crs is None else len(crs) + 1), crs or b""]
    out += [_varint(int(h["counts"][k])) for k in _COUNTS]
    return b"".join(out)


class _Reader:
    def __init__(self, data: bytes):
        self.data, self.pos = data, 0

    def take(self, n: int) -> bytes:
        if self.pos + n > len(self.data):
            raise ValueError("truncated")
        self.pos += n
        return self.data[self.pos - n: self.pos]

    def varint(self) -> int:
        v, shift = 0, 0
        while True:
            b = self.take(1)[0]
            v |= (b & 0x7F) << shift
            shift += 7
            if not b & 0x80:
                break
        if v >= _VARINT_LIMIT:
            raise ValueError("a count is too large")
        return v


def read_header(payload: bytes) -> dict:
    """The HEAD section as ``{"profile", "grid": {"origin", "scale", "crs"}, "counts"}``."""
    try:
        r = _Reader(payload)
        profile = r.take(1)[0]
        if profile >= len(PROFILES):
            raise ValueError(f"unknown profile {profile}")
        origin_x, origin_y, scale_x, scale_y = struct.unpack("<4d", r.take(32))
        n_crs = r.varint()
        crs = None if n_crs == 0 else r.take(n_crs - 1).decode("utf-8")
        counts = {k: r.varint() for k in _COUNTS}
        if r.pos != len(payload):
            raise ValueError(f"{len(payload) - r.pos} bytes after the last field")
    except (ValueError, IndexError, struct.error, UnicodeDecodeError) as e:
        raise StreamError("HEAD", f"not a valid header ({e})") from None
    require("HEAD", counts["original"] <= counts["nodes"], "more original nodes than nodes")
    return {"profile": PROFILES[profile],
            "grid": {"origin": [origin_x, origin_y], "scale": [scale_x, scale_y], "crs": crs},
            "counts": counts}


def _read_seeds(raw: bytes, P: NDArray, tri: NDArray, region: NDArray, n_regions: int):
    require("FACE", len(raw) % _SEED.size == 0, "truncated seed list")
    seeds = np.frombuffer(raw, dtype=np.dtype([("x", "<i8"), ("y", "<i8"), ("f", "<i4")]))
    sums = P[tri].sum(axis=1)
    lookup = {(int(x), int(y)): t for t, (x, y) in enumerate(sums.tolist())}
    rfeat = np.full(n_regions, -1, dtype=np.int64)
    for x, y, f in seeds.tolist():
        t = lookup.get((x, y))
        if t is None:
            t = _locate(P, tri, x, y)
        r = region[t]
        require("FACE", rfeat[r] in (-1, f), f"two seeds in one face ({rfeat[r]} and {f})")
        require("FACE", f >= 0, "negative feature index in a seed")
        rfeat[r] = f
    return rfeat


def _locate(P: NDArray, tri: NDArray, x3: int, y3: int) -> int:
    """Triangle strictly containing the point (x3 / 3, y3 / 3), exactly (general seeds)."""
    a, b, c = (P[tri[:, k]] * 3 for k in range(3))
    q = np.array([x3, y3], dtype=object)

    def side(u, v):
        u, v = u.astype(object), v.astype(object)
        return (v[:, 0] - u[:, 0]) * (q[1] - u[:, 1]) - (v[:, 1] - u[:, 1]) * (q[0] - u[:, 0])

    inside = np.flatnonzero((side(a, b) > 0) & (side(b, c) > 0) & (side(c, a) > 0))
    require("FACE", len(inside) == 1, f"seed ({x3}/3, {y3}/3) is not strictly inside a triangle")
    return int(inside[0])
