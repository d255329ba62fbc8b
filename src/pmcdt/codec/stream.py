"""Encode a triangulated map into a .pmcdt stream and decode it back (docs/format.md).

The encoder's input is a `TriangulatedMap`: grid nodes (original vertices
first, then Steiner points), the map edges between them, the canonical
triangulation and the feature of every triangle.  The stream carries only the
nodes, one bit per canonical edge, the explicit constraints, what identifies
each face and the attributes; the decoder rebuilds the triangulation itself.
"""

from __future__ import annotations

import struct
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..constrained import DelaunayMesh
from ..geometry import edge_keys, keys_in, normalize_triangles, unique_keys
from . import container
from .attributes import FeatureTable, attribute_table, encode_table, read_table
from .container import (
    MAX_INFLATED,
    StreamError,
    deflate,
    deflate_attributes,
    inflate,
    read_varint,
    require,
)
from .decoded import DecodedMap
from .grid import Grid
from .order import stream_order
from .tile import read_tile, with_tile

PROFILES = ("compact", "paper")

#: The most nodes this decoder accepts unless told otherwise: a resource limit of its own,
#: not a rule of the format (``decode(..., max_nodes=...)``).
MAX_NODES = 1 << 24

#: A compact payload of L bytes holds at most RANGE_DECISIONS * L binary decisions: each
#: narrows the range by a factor of at least 1 - 2^-11 (a model's p stays within
#: [63, 65473]), and L bytes allow the range to shrink by at most 256^(L - 4).
RANGE_DECISIONS = 1 << 14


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
    features : FeatureTable or list of dict
        The ids and attribute columns (`attributes.FeatureTable`), or one
        ``{"id": ..., "properties": {...}}`` per feature index.
    grid : Grid
    constraints : (C, 2) int
        Map edges sent explicitly (usually none).
    column_types : dict of str to str
        The type of each attribute column whose JSON values need one (`attributes.TYPES`).
    tile : dict or None
        For a tile of a tiled map, its place and cut nodes (docs/format.md, section 7.1).
    """

    points: NDArray[np.int64]
    n_original: int
    map_edges: NDArray[np.int64]
    triangles: NDArray[np.int32]
    triangle_feature: NDArray[np.int64]
    features: FeatureTable | list[dict[str, Any]]
    grid: Grid
    constraints: NDArray[np.int64] = field(default_factory=lambda: np.empty((0, 2), np.int64))
    column_types: dict[str, str] = field(default_factory=dict)
    tile: dict[str, Any] | None = None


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
    mesh_tri = mesh.triangles
    canon = normalize_triangles(tri)  # row k: tri[canon.order[k]]
    if not np.array_equal(canon.triangles, mesh_tri):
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
    n_feat = len(tm.features)
    seen, where = np.unique(rfeat, return_index=True)
    where, seen = where[seen >= 0], seen[seen >= 0]
    unseen = np.ones(n_feat, dtype=bool)
    unseen[seen] = False
    first = np.concatenate([seen[np.argsort(where)], np.flatnonzero(unseen)])
    renum = np.full(n_feat + 1, -1, dtype=np.int64)
    renum[first] = np.arange(len(first))
    rfeat_new = np.where(rfeat >= 0, renum[rfeat], -1)
    table = with_tile(_feature_table(tm.features, first, tm.column_types), tm.tile)
    raw = encode_table(table)
    written = written_table(raw)

    header = {
        "profile": profile,
        "grid": {"origin": list(map(float, tm.grid.origin)),
                 "scale": list(map(float, tm.grid.scale)), "crs": tm.grid.crs},
        "counts": {"nodes": n, "original": int(tm.n_original), "triangles": len(tri),
                   "edges": len(edges), "map_edges": int(bits.sum()),
                   "constraints": len(cons_pairs), "regions": int(n_regions),
                   "features": n_feat},
    }
    sections = {
        "HEAD": _write_header(header),
        # No constraints: an empty payload.
        "CONS": b"" if len(cons_pairs) == 0 else (
            _core.encode_constraints(cons_pairs.astype(np.int32), dt_edges, n)
            if profile == "compact" else deflate(cons_pairs.astype("<u4").tobytes())),
        "ATTR": _varint(len(raw)) + deflate_attributes(raw),
    }
    if profile == "compact":
        sections["NODE"] = _core.encode_nodes(P, steiner, container.VERSION[1])
        sections["EDGE"] = _core.encode_edge_bits(edges, bits_u8, steiner, known)
        sections["FACE"] = _core.encode_regions(np.ascontiguousarray(rfeat_new))
    else:
        sections["NODE"] = deflate(P.astype("<u4").tobytes())
        sections["EDGE"] = deflate(np.packbits(bits).tobytes())
        sections["FACE"] = deflate(_paper_seeds(P, tri, region, rfeat_new))
    data = container.pack(sections)
    if verify:
        own = _Triangulation(P, mesh, cons_pairs, dt_edges, mesh_tri, edges, known)
        _verify(data, own, rfeat_new[region][canon.order], raw, written == table)
    return data


def _feature_table(features: FeatureTable | list[dict[str, Any]], rows: NDArray[np.int64],
                   types: dict[str, str]) -> dict[str, Any]:
    """The ATTR table of the features `rows`, in that order."""
    if isinstance(features, FeatureTable):
        return features.take(rows).table(types)
    return attribute_table([features[k] for k in rows.tolist()], types)


def written_table(raw: bytes) -> Any:
    """The JSON value a decoder reads from an ATTR text; what a decoder would reject, the
    encoder never writes (ValueError)."""
    try:
        return read_table(raw, rows=False)[0]
    except ValueError as e:
        raise ValueError(f"the attributes cannot be written: {e}") from None


def attribute_payload(raw: bytes) -> bytes:
    """ATTR (since 2.2): the inflated size as a varint, then the zlib stream."""
    written_table(raw)
    return _varint(len(raw)) + deflate_attributes(raw)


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


@dataclass
class _Triangulation:
    """The encoder's canonical triangulation of its nodes, which its self-check reuses."""

    P: NDArray[np.int64]
    mesh: DelaunayMesh
    cons: NDArray[np.int64]
    dt_edges: NDArray[np.int32] | None  # the Delaunay edges, before the constraints
    tri: NDArray[np.int32]
    edges: NDArray[np.int32]
    known: NDArray[np.uint8]


def _verify(data: bytes, own: _Triangulation, tri_face: NDArray, raw: bytes,
            same_table: bool) -> None:
    """The stream decodes to the map it was made from: the same nodes, constraints and
    triangle faces, and the ATTR text the encoder checked (`same_table`: a decoder reads it
    back as the table it was written from).  Every section is decoded and checked as
    `decode` does; only the triangulation of the nodes is not computed again when the nodes
    and constraints decode to the encoder's own (it is a function of them)."""
    g = _decode_geometry(data, MAX_NODES, MAX_INFLATED, own)
    if not (same_table and attribute_text(g.sections["ATTR"], g.minor) == raw
            and g.tri is own.tri and np.array_equal(g.tri_face, tri_face)):
        raise AssertionError("pmcdt encoder self-check failed: the stream does not decode to "
                             "the map it was made from (please report this as a bug)")


def decode(data: bytes, _stream_order: bool = False, *, level: int | None = None,
           max_nodes: int = MAX_NODES, max_inflated: int = MAX_INFLATED) -> DecodedMap:
    """Decode a .pmcdt stream.

    Parameters
    ----------
    data : bytes
    level : int, optional
        For a progressive stream (docs/format.md section 10), the level to decode:
        0 is the coarsest, the default the finest the stream holds.
    max_nodes, max_inflated : int
        This decoder's resource limits: the most nodes, and the most bytes a section may
        inflate to.  A stream beyond them is rejected before anything is allocated.

    Raises
    ------
    StreamError
        (a ValueError) naming the section at fault when the stream is corrupt,
        truncated, foreign, inconsistent or beyond the limits; a stream is never decoded
        into a wrong map.  Work and memory are bounded by the stream's length.
    """
    if container.is_progressive(data):
        from .progressive import decode_progressive

        return decode_progressive(data, level=level, max_nodes=max_nodes,
                                  max_inflated=max_inflated)
    if level is not None:
        raise ValueError("level= needs a progressive stream (pmcdt encode --levels); this "
                         "stream has one level")
    g = _decode_geometry(data, max_nodes, max_inflated)
    c = g.header["counts"]
    raw = attribute_text(g.sections["ATTR"], g.minor, max_inflated)
    try:
        table, features, types = read_table(raw)
        tile = read_tile(table, g.P) if "tile" in table else None
    except ValueError as e:
        raise StreamError("ATTR", f"not a valid attribute table ({e})") from None
    require("ATTR", len(features) == c["features"],
            f"{len(features)} features, the header says {c['features']}")

    h = g.header["grid"]
    grid = Grid(tuple(h["origin"]), tuple(h["scale"]), h["crs"], method="stream")
    dm = DecodedMap.from_stream(g.P, g.steiner.astype(bool), g.tri, g.tri_face, g.edges,
                                g.bits.astype(bool), g.cons, features, grid, g.header["profile"],
                                g.mesh.halfedges, types)
    dm = dm if _stream_order else dm.originals_first()
    dm.tile = tile
    return dm


@dataclass
class _Geometry:
    """A stream decoded but for its attributes."""

    sections: dict[str, bytes]
    minor: int
    header: dict
    P: NDArray[np.int64]
    steiner: NDArray[np.uint8]
    mesh: DelaunayMesh
    tri: NDArray[np.int32]
    tri_face: NDArray[np.int64]
    edges: NDArray[np.int32]
    bits: NDArray[np.uint8]
    cons: NDArray[np.int64]


def _decode_geometry(data: bytes, max_nodes: int, max_inflated: int,
                     own: _Triangulation | None = None) -> _Geometry:
    """Every section of a stream but ATTR decoded and checked (`decode` reads ATTR); `own`,
    the encoder's triangulation, is taken when the nodes and constraints decode to its."""
    return decode_sections(container.unpack(data), container.version(data)[1], max_nodes,
                           max_inflated, own)


def decode_sections(s: dict[str, bytes], minor: int, max_nodes: int = MAX_NODES,
                    max_inflated: int = MAX_INFLATED, own: _Triangulation | None = None
                    ) -> _Geometry:
    """`_decode_geometry` of a stream already split into its sections: HEAD to FACE are all
    it reads (the base of a progressive stream, docs/format.md section 10, has no ATTR)."""
    header = read_header(s["HEAD"])
    c = header["counts"]
    profile = header["profile"]
    n = c["nodes"]
    _check_lengths(c, s, profile, max_nodes)

    if profile == "compact":
        try:
            P, steiner = _core.decode_nodes(s["NODE"], n, minor)
        except ValueError as e:
            raise StreamError("NODE", str(e)) from None
    else:
        raw = inflate("NODE", s["NODE"], size=8 * n, limit=max_inflated)
        P = np.frombuffer(raw, dtype="<u4").reshape(n, 2).astype(np.int64)
        steiner = (np.arange(n) >= c["original"]).astype(np.uint8)
    require("NODE", int((steiner == 0).sum()) == c["original"],
            f"{int((steiner == 0).sum())} original nodes, the header says {c['original']}")

    mesh, cons, tri, edges, known = _triangulation(P, s["CONS"], c["constraints"], profile,
                                                   max_inflated, own)
    require("NODE", len(tri) == c["triangles"],
            f"the triangulation has {len(tri)} triangles, the header says {c['triangles']}")
    require("EDGE", len(edges) == c["edges"],
            f"the triangulation has {len(edges)} edges, the header says {c['edges']}")

    if profile == "compact":
        try:
            bits = _core.decode_edge_bits(s["EDGE"], edges, np.ascontiguousarray(steiner), known)
        except ValueError as e:
            raise StreamError("EDGE", str(e)) from None
    else:
        raw = inflate("EDGE", s["EDGE"], size=(len(edges) + 7) // 8, limit=max_inflated)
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
        raw = inflate("FACE", s["FACE"], at_most=_SEED.size * n_regions, limit=max_inflated)
        rfeat = _read_seeds(raw, P, tri, region, n_regions)
    require("FACE", int(rfeat.max(initial=-1)) < c["features"],
            "a face refers to a feature that does not exist")

    return _Geometry(s, minor, header, P, steiner, mesh, tri, rfeat[region], edges, bits, cons)


def _triangulation(P: NDArray[np.int64], payload: bytes, count: int, profile: str,
                   max_inflated: int, own: _Triangulation | None):
    """The constraints of the CONS section and the canonical triangulation of the nodes with
    them: (mesh, constraints, triangles, edges, constraint flags).  One Delaunay
    triangulation: the compact CONS section is read against its edges, then the constraints
    go into the same mesh (docs/format.md section 4).  The encoder's own (`own`) is taken
    when the nodes and constraints are its: the triangulation is a function of them."""
    n = len(P)
    if own is not None and np.array_equal(P, own.P) and (own.dt_edges is not None or
                                                          count == 0):
        cons = _read_constraints(payload, count, n, profile, lambda: own.dt_edges, max_inflated)
        if np.array_equal(cons, own.cons):
            return own.mesh, cons, own.tri, own.edges, own.known
    mesh = delaunay_mesh(P, "NODE")
    cons = _read_constraints(payload, count, n, profile, lambda: mesh.edges()[0], max_inflated)
    constrain_mesh(mesh, cons, "CONS", "the constraints")
    edges, known = mesh.edges()
    return mesh, cons, mesh.triangles, edges, known.view(np.uint8)


def delaunay_mesh(P: NDArray[np.int64], section: str) -> DelaunayMesh:
    """The Delaunay triangulation of a stream's nodes; a failure names `section`."""
    try:
        return DelaunayMesh(P)
    except ValueError as e:
        raise StreamError(section, f"the nodes do not triangulate: {e}") from None


def constrain_mesh(mesh: DelaunayMesh, cons: NDArray, section: str, what: str) -> None:
    """`cons` put into `mesh` (docs/format.md section 3); a failure names `section`, `what`."""
    if len(cons):
        try:
            mesh.constrain(cons)
        except ValueError as e:
            raise StreamError(section, f"{what} do not fit the nodes: {e}") from None


def _check_lengths(c: dict, s: dict[str, bytes], profile: str, max_nodes: int) -> None:
    """Counts no payload of its length can hold are rejected before anything is allocated
    (docs/format.md section 2)."""
    n, k = c["nodes"], c["constraints"]
    if profile == "compact":
        # Every node takes at least three decisions, every constraint one.
        require("NODE", 3 * n <= RANGE_DECISIONS * len(s["NODE"]),
                f"{n:,} nodes cannot be coded in {len(s['NODE']):,} bytes")
        require("CONS", k <= RANGE_DECISIONS * len(s["CONS"]),
                f"{k:,} constraints cannot be coded in {len(s['CONS']):,} bytes")
    else:
        require("NODE", 8 * n <= container.DEFLATE_RATIO * len(s["NODE"]),
                f"{n:,} nodes cannot be coded in {len(s['NODE']):,} deflate bytes")
        require("CONS", 8 * k <= container.DEFLATE_RATIO * len(s["CONS"]),
                f"{k:,} constraints cannot be coded in {len(s['CONS']):,} deflate bytes")
    require("NODE", n <= max_nodes,
            f"{n:,} nodes, beyond this decoder's limit of {max_nodes:,} (max_nodes)")


def attribute_text(payload: bytes, minor: int = container.VERSION[1],
                   max_inflated: int = MAX_INFLATED) -> bytes:
    """The ATTR JSON text of a stream of version 2.`minor`: since 2.2 its inflated size comes
    first (a varint), then the zlib stream."""
    if minor < 2:
        return inflate("ATTR", payload, limit=max_inflated)
    size, pos = read_varint(payload, 0, "ATTR", "the attribute size")
    return inflate("ATTR", payload[pos:], size=size, limit=max_inflated)


def _read_constraints(payload: bytes, count: int, n: int, profile: str,
                      dt_edges: Callable[[], NDArray[np.int32]],
                      max_inflated: int = MAX_INFLATED) -> NDArray[np.int64]:
    """The CONS section: sorted (from, to) pairs (section 4 of docs/format.md); `dt_edges`
    gives the edges of the Delaunay triangulation of the `n` nodes, not yet constrained."""
    if count == 0:
        require("CONS", payload == b"", "no constraints, yet the payload is not empty")
        return np.empty((0, 2), dtype=np.int64)
    if profile == "compact":
        try:
            cons = _core.decode_constraints(payload, count, dt_edges(), n).astype(np.int64)
        except ValueError as e:
            raise StreamError("CONS", str(e)) from None
        return cons[np.lexsort((cons[:, 1], cons[:, 0]))]
    raw = inflate("CONS", payload, size=8 * count, limit=max_inflated)
    cons = np.frombuffer(raw, dtype="<u4").reshape(-1, 2).astype(np.int64)
    require("CONS", bool(np.all(cons < n)), "constraint refers to a node that does not exist")
    require("CONS", bool(np.all(cons[:, 0] < cons[:, 1])), "a constraint has from >= to")
    key = cons[:, 0] * n + cons[:, 1]
    require("CONS", bool(np.all(key[1:] > key[:-1])), "constraints not in increasing order")
    return cons


_COUNTS = ("nodes", "original", "triangles", "edges", "map_edges", "constraints", "regions",
           "features")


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


#: Control characters a CRS may not hold (tab, line feed and carriage return may: WKT).
_CRS_CONTROL = frozenset(range(32)) - {9, 10, 13} | {127}


def read_header(payload: bytes) -> dict:
    """The HEAD section as ``{"profile", "grid": {"origin", "scale", "crs"}, "counts"}``."""
    payload = bytes(payload)
    require("HEAD", len(payload) >= 33, f"not a valid header (truncated at {len(payload)} bytes)")
    profile = payload[0]
    require("HEAD", profile < len(PROFILES), f"not a valid header (unknown profile {profile})")
    grid = struct.unpack_from("<4d", payload, 1)
    _check_grid(grid)
    n_crs, pos = read_varint(payload, 33, "HEAD", "the CRS length")
    crs = None
    if n_crs:
        text = payload[pos: pos + n_crs - 1]
        require("HEAD", len(text) == n_crs - 1, "the CRS runs past the header")
        try:
            crs = text.decode("utf-8")
        except UnicodeDecodeError as e:
            raise StreamError("HEAD", f"the CRS is not UTF-8 ({e})") from None
        blank = crs.strip(" \t\r\n") == ""
        require("HEAD", not blank and not any(ord(ch) in _CRS_CONTROL for ch in crs),
                f"the CRS {crs[:40]!r} is empty or holds control characters")
        pos += n_crs - 1
    counts = {}
    for k in _COUNTS:
        counts[k], pos = read_varint(payload, pos, "HEAD", f"the count {k}")
    require("HEAD", pos == len(payload), f"{len(payload) - pos} bytes after the last field")
    _check_counts(counts)
    return {"profile": PROFILES[profile],
            "grid": {"origin": list(grid[:2]), "scale": list(grid[2:]), "crs": crs},
            "counts": counts}


def _check_grid(grid: tuple[float, ...]) -> None:
    """Finite origin, finite nonzero scales, and every grid point finite in the CRS."""
    x0, y0, sx, sy = grid
    require("HEAD", all(np.isfinite(grid)), f"the grid {list(grid)} is not finite")
    require("HEAD", sx != 0 and sy != 0, f"the grid scale ({sx}, {sy}) is zero")
    with np.errstate(over="ignore"):
        far = np.array([x0 + sx * (2.0**30 - 1), y0 + sy * (2.0**30 - 1)])
    require("HEAD", bool(np.all(np.isfinite(far))), "grid points overflow the CRS's numbers")


def _check_counts(c: dict[str, int]) -> None:
    """What every triangulation of N nodes satisfies (section 2 of docs/format.md)."""
    n = c["nodes"]
    rules = (("original", n), ("triangles", 2 * n), ("edges", 3 * n),
             ("map_edges", c["edges"]), ("constraints", c["edges"]),
             ("regions", c["triangles"]))
    for key, most in rules:
        require("HEAD", c[key] <= most, f"{key} {c[key]:,} exceeds {most:,}, impossible with "
                                        f"{n:,} nodes and {c['edges']:,} edges")


def _read_seeds(raw: bytes, P: NDArray, tri: NDArray, region: NDArray, n_regions: int):
    """Paper FACE records: each seed the vertex sum of one triangle of its face (6.3)."""
    require("FACE", len(raw) % _SEED.size == 0, "truncated seed list")
    seeds = np.frombuffer(raw, dtype=np.dtype([("x", "<i8"), ("y", "<i8"), ("f", "<i4")]))
    sums = P[tri].sum(axis=1)
    lookup = {(int(x), int(y)): t for t, (x, y) in enumerate(sums.tolist())}
    rfeat = np.full(n_regions, -1, dtype=np.int64)
    for k, (x, y, f) in enumerate(seeds.tolist()):
        t = lookup.get((x, y))
        require("FACE", t is not None,
                f"seed {k} ({x}, {y}) is not the vertex sum of a triangle")
        r = region[t]
        require("FACE", rfeat[r] in (-1, f), f"two seeds in one face ({rfeat[r]} and {f})")
        require("FACE", f >= 0, "negative feature index in a seed")
        rfeat[r] = f
    return rfeat
