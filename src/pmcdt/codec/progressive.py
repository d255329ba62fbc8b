"""Progressive multi-scale streams (docs/format.md, section 10).

A progressive stream is the coarsest level of a `pmcdt.levels` hierarchy as the
geometry sections of a compact stream, then one refinement per finer level, then
the attributes once.  A refinement lists, per map edge of the level it refines,
the vertices that come back on it (coded by their place along the edge and their
small offset across it), the chains that come back inside merged faces, and the
feature of every face the decoder's new triangulation has (mostly "as before").
The chain structure is explicit, so no edge bit is sent again; the last level is
exactly the map a single-level stream gives.
"""

from __future__ import annotations

import struct
import zlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .. import _core
from ..geometry import edge_keys, keys_in, point_keys
from .attributes import parse_table
from .container import MAGIC, MAX_INFLATED, StreamError, read_varint, require
from .decoded import DecodedMap
from .grid import Grid
from .stream import (
    MAX_NODES,
    RANGE_DECISIONS,
    _varint,
    attribute_text,
    constrain_mesh,
    decode_sections,
    delaunay_mesh,
    read_header,
)

#: The version progressive streams carry (single-level streams stay 2.2).
VERSION = (2, 4)
#: The geometry sections of the coarsest level, as in a single-level stream.
BASE_TAGS = ("HEAD", "NODE", "EDGE", "CONS", "FACE")
GRID_LIMIT = 1 << 30

# Contexts of the refinement coder (docs/format.md section 10.3): each a zero flag, a sign
# flag and an Elias-gamma size class; one suffix table for all.
C_COUNT, C_ALONG, C_ACROSS = 0, 16, 32   # + size class of the edge / of the spacing
C_CHAINS, C_LENGTH = 48, 49
C_FX, C_FY = 50, 51                      # a chain's first point: C_FY + class(dx)
C_DX, C_DY = 67, 115                     # + 3 class(pdx) + sign(pdx); + 3 class(dx) + sign(pdy)
C_FACE = 163                             # + whether the face has a prediction
N_CONTEXTS = 165
_POW2 = 1 << np.arange(16, dtype=np.int64)
#: The most nodes that come back on one edge (keeps every product of section 10.3 exact).
MAX_PER_EDGE = 1 << 22


def size_class(v: NDArray) -> NDArray[np.int32]:
    """Bit length of |v|, capped at 15 (as the compact profile's ``mag``)."""
    return np.minimum(np.searchsorted(_POW2, np.abs(v), side="right"), 15).astype(np.int32)


@dataclass
class LevelState:
    """A decoded level: nodes in decoder order, the map edges, the triangulation."""

    points: NDArray[np.int64]
    segments: NDArray[np.int64]      # (S, 2) node pairs a < b, sorted
    triangles: NDArray[np.int32]
    triangle_face: NDArray[np.int64]
    edges: NDArray[np.int32]
    bits: NDArray[np.uint8]
    cons: NDArray[np.int64]
    halfedges: NDArray[np.int32]
    seen: int                        # features numbered so far (section 10.3, faces)


# ---------------------------------------------------------------------------- container

def _section(tag: str, payload: bytes) -> bytes:
    t = tag.encode("ascii")
    crc = struct.pack("<I", zlib.crc32(t + payload))
    return t + struct.pack("<I", len(payload)) + payload + crc


def _pack(parts: list[tuple[str, bytes]]) -> bytes:
    """Magic, the version, the sections, then END with the CRC of everything before it."""
    out = MAGIC + struct.pack("<HH", *VERSION) + b"".join(_section(t, p) for t, p in parts)
    return out + _section("END ", struct.pack("<I", zlib.crc32(out)))


def _walk(data: bytes) -> list[tuple[str, bytes, int]]:
    """Every section as (tag, payload, end offset), CRCs checked, END checked and dropped."""
    data = bytes(data)
    if len(data) < len(MAGIC) + 4 or data[: len(MAGIC)] != MAGIC:
        raise StreamError("container", "not a pmcdt stream (bad magic bytes)")
    pos, out = len(MAGIC) + 4, []
    while True:
        if pos + 8 > len(data):
            raise StreamError("END", f"truncated: the stream ends at byte {len(data)} before END")
        tag = data[pos: pos + 4].decode("latin-1")
        (length,) = struct.unpack_from("<I", data, pos + 4)
        end = pos + 8 + length
        if end + 4 > len(data):
            raise StreamError(tag, f"truncated: declares {length} bytes, the stream ends first")
        payload = data[pos + 8: end]
        if struct.unpack_from("<I", data, end)[0] != zlib.crc32(data[pos: pos + 4] + payload):
            raise StreamError(tag, "checksum mismatch (corrupt data)")
        if tag == "END ":
            require("END", payload == struct.pack("<I", zlib.crc32(data[:pos])),
                    "whole-stream checksum mismatch (corrupt container)")
            require("END", end + 4 == len(data), f"{len(data) - end - 4} unexpected bytes "
                                                 "after the end")
            return out
        out.append((tag, payload, end + 4))
        pos = end + 4


def _expect(found: list[tuple[str, bytes, int]], i: int, tag: str) -> bytes:
    if i >= len(found) or found[i][0] != tag:
        got = repr(found[i][0]) if i < len(found) else "the end"
        raise StreamError(tag.strip(), f"expected section {i + 1} to be {tag}, found {got}")
    return found[i][1]


def split_stream(data: bytes) -> dict[str, Any]:
    """The parts of a progressive stream: base sections, level table, refinements, ATTR.

    Returns ``{"base": {tag: payload}, "tolerances": [...], "refinements": [payload, ...],
    "attributes": payload, "ends": [end offset of each level's last section], ...}``.
    """
    found = _walk(data)
    base = {t: _expect(found, i, t) for i, t in enumerate(BASE_TAGS)}
    tol = read_levels(_expect(found, 5, "LEVS"))
    refs, ends, i = [], [found[5][2]], 6
    while i < len(found) and found[i][0] == "REFN":
        refs.append(found[i][1])
        ends.append(found[i][2])
        i += 1
    require("REFN", len(refs) <= len(tol) - 1,
            f"{len(refs)} refinements, the level table has {len(tol)} levels")
    attr = _expect(found, i, "ATTR")
    require("ATTR", i + 1 == len(found), f"section {found[-1][0]!r} after ATTR")
    return {"base": base, "tolerances": tol, "refinements": refs, "attributes": attr,
            "ends": ends, "base_end": found[4][2], "attr_start": found[i - 1][2]}


def write_levels(tolerances: list[float]) -> bytes:
    """LEVS: the number of levels L (varint), then the L - 1 tolerances (f64), coarsest first."""
    return _varint(len(tolerances)) + struct.pack(f"<{len(tolerances) - 1}d", *tolerances[:-1])


def read_levels(payload: bytes) -> list[float]:
    """The tolerances of LEVS, the last level's (0) included."""
    n, pos = read_varint(payload, 0, "LEVS", "the level count")
    require("LEVS", 1 <= n <= 64, f"{n} levels (1 to 64 allowed)")
    require("LEVS", len(payload) == pos + 8 * (n - 1),
            f"{len(payload)} bytes, {pos + 8 * (n - 1)} expected for {n} levels")
    tol = list(struct.unpack_from(f"<{n - 1}d", payload, pos))
    ok = all(np.isfinite(t) and t > 0 for t in tol) and all(
        a > b for a, b in zip(tol, tol[1:], strict=False))
    require("LEVS", ok, f"the tolerances {tol} are not positive and strictly decreasing")
    return tol + [0.0]


# ---------------------------------------------------------------------------- geometry

def triangulate(P: NDArray[np.int64], segments: NDArray[np.int64], section: str,
                seen: int) -> tuple[LevelState, NDArray[np.int32], int]:
    """The canonical constrained triangulation of a level, its map edges marked, its regions.

    The map edges that are not Delaunay edges go in as constraints: exactly what a
    single-level compact stream of the same map sends, hence the same triangulation.
    """
    mesh = delaunay_mesh(P, section)
    skeys = edge_keys(segments)
    cons = segments[~keys_in(skeys, edge_keys(mesh.edges()[0]))]
    constrain_mesh(mesh, cons, section, "the map edges")
    tri = mesh.triangles
    edges, known = mesh.edges()
    bits = np.ascontiguousarray(keys_in(edge_keys(edges), skeys).astype(np.uint8))
    require(section, int(bits.sum()) == len(segments),
            "a map edge passes through a node (it is not an edge of the triangulation)")
    region, n_regions = _core.label_regions(np.ascontiguousarray(tri), edges, bits, len(P))
    st = LevelState(P, segments, tri, np.empty(0, np.int64), edges, bits,
                    edges[known].astype(np.int64), mesh.halfedges, seen)
    return st, region, n_regions


def _halfedge_lookup(tri: NDArray) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """Sorted directed half-edge keys ``a << 32 | b`` of the triangles, and each one's triangle."""
    t = np.asarray(tri, dtype=np.int64)
    keys = ((t << 32) | t[:, [1, 2, 0]]).ravel()
    order = np.argsort(keys)
    return keys[order], order // 3


def _left_triangle(lookup, a: NDArray, b: NDArray) -> NDArray[np.int64]:
    """The triangle left of each directed edge a -> b, -1 where there is none (the hull)."""
    keys, tri_of = lookup
    k = (a.astype(np.int64) << 32) | b.astype(np.int64)
    if len(keys) == 0:
        return np.full(len(k), -1, dtype=np.int64)
    i = np.minimum(np.searchsorted(keys, k), len(keys) - 1)
    return np.where(keys[i] == k, tri_of[i], -1)


class Reader:
    """Symbols from a refinement payload, the decisions it may hold counted (section 10.3)."""

    def __init__(self, payload: bytes) -> None:
        try:
            self.dec = _core.SymbolDecoder(payload, N_CONTEXTS)
        except ValueError as e:
            raise StreamError("REFN", str(e)) from None
        self.budget = RANGE_DECISIONS * len(payload)
        self.used = 0

    def get(self, ctx: NDArray, what: str, **info) -> NDArray[np.int64]:
        self.used += len(ctx)
        require("REFN", self.used <= self.budget,
                f"more symbols ({what}) than {self.budget // RANGE_DECISIONS:,} bytes can hold")
        try:
            return self.dec.get(np.ascontiguousarray(ctx, dtype=np.int32))
        except ValueError as e:
            raise StreamError("REFN", f"{what}: {e}") from None


def refine(st: LevelState, read: Callable, n_features: int, max_nodes: int = MAX_NODES
           ) -> LevelState:
    """Apply one refinement to a decoded level (docs/format.md section 10.3).

    `read(contexts, what, **info)` returns the next symbols, one per context: a
    `Reader` when decoding, the encoder's own values when encoding.
    """
    P, S = st.points, st.segments
    n = len(P)
    a, b = S[:, 0], S[:, 1]
    D = P[b] - P[a]
    major = np.where(np.abs(D[:, 0]) >= np.abs(D[:, 1]), 0, 1)
    rows = np.arange(len(S))
    length = np.abs(D[rows, major])
    # 1. Vertices coming back on the edges of the level.
    count = read(C_COUNT + size_class(length), "counts")
    require("REFN", bool(np.all((count >= 0) & (count <= MAX_PER_EDGE))),
            f"a vertex count outside 0 to {MAX_PER_EDGE:,} on one edge")
    total = int(count.sum())
    require("REFN", reader_room(read, 2 * total), "more inserted nodes than the payload can hold")
    require("REFN", n + total <= max_nodes,
            f"{n + total:,} nodes, beyond this decoder's limit of {max_nodes:,} (max_nodes)")
    seg = np.repeat(rows, count)
    first = np.cumsum(count) - count
    i = np.arange(total, dtype=np.int64) - first[seg] + 1
    L, c1 = length[seg], count[seg] + 1
    spacing = L // c1
    ctx = np.stack([C_ALONG + size_class(spacing), C_ACROSS + size_class(spacing)], axis=1)
    off = read(ctx.ravel(), "inserted nodes", segment=seg, index=i).reshape(-1, 2)
    m, o = major[seg], 1 - major[seg]
    A = P[a[seg]]
    Dm, Dn = D[seg, m], D[seg, o]
    step = np.sign(Dm)
    t = off[:, 0] + (i * L) // c1
    pm = A[np.arange(total), m] + step * t
    require("REFN", bool(np.all((pm >= 0) & (pm < GRID_LIMIT))), "an inserted node is off the grid")
    pn = A[np.arange(total), o] + (2 * t * Dn + L) // (2 * L) + off[:, 1]
    require("REFN", bool(np.all((pn >= 0) & (pn < GRID_LIMIT))), "an inserted node is off the grid")
    Q = np.empty((total, 2), dtype=np.int64)
    Q[np.arange(total), m] = pm
    Q[np.arange(total), o] = pn
    # 2. Chains coming back (faces that split again), as coordinates.
    g = int(read(np.array([C_CHAINS]), "chain count")[0])
    require("REFN", g >= 0, "a negative chain count")
    require("REFN", reader_room(read, g), "more chains than the payload can hold")
    lens = read(np.full(g, C_LENGTH), "chain lengths") + 2
    require("REFN", bool(np.all(lens >= 2)), "a chain of fewer than 2 points")
    n_pts = int(lens.sum())
    require("REFN", reader_room(read, 2 * n_pts), "more chain points than the payload can hold")
    starts = np.cumsum(lens) - lens
    C = _chain_points(read, starts.tolist(), n_pts)
    # Node ids: the level's, the inserted ones, then chain points that are no node yet.
    keys = point_keys(np.concatenate([P, Q]))
    order = np.argsort(keys, kind="stable")
    sk = keys[order]
    require("REFN", bool(np.all(sk[1:] != sk[:-1])), "an inserted node is already a node")
    ck = point_keys(C)
    j = np.minimum(np.searchsorted(sk, ck), max(len(sk) - 1, 0))
    hit = sk[j] == ck if len(sk) else np.zeros(n_pts, dtype=bool)
    cid = np.where(hit, order[j], -1)
    newk, first_at, inv = np.unique(ck[~hit], return_index=True, return_inverse=True)
    rank = np.empty(len(newk), dtype=np.int64)
    rank[np.argsort(first_at, kind="stable")] = np.arange(len(newk))
    cid[~hit] = n + total + rank[inv]
    n_new = n + total + len(newk)
    require("REFN", n_new <= max_nodes,
            f"{n_new:,} nodes, beyond this decoder's limit of {max_nodes:,} (max_nodes)")
    new_pts = np.concatenate([P, Q, C[~hit][np.sort(first_at)]]) if len(newk) else \
        np.concatenate([P, Q])
    # The map edges of the finer level: each edge of the level as its path, then the chains.
    seq_owner = np.concatenate([rows, seg, rows])
    seq_pos = np.concatenate([np.zeros(len(S)), i, count + 1.0])
    seq_node = np.concatenate([a, n + np.arange(total), b])
    o2 = np.lexsort((seq_pos, seq_owner))
    owner, node = seq_owner[o2], seq_node[o2]
    same = owner[1:] == owner[:-1]
    old_from, old_to, old_of = node[:-1][same], node[1:][same], owner[:-1][same]
    in_chain = np.ones(max(n_pts - 1, 0), dtype=bool)
    in_chain[starts[1:] - 1] = False
    ch_from, ch_to = cid[:-1][in_chain], cid[1:][in_chain]
    require("REFN", bool(np.all(ch_from != ch_to)), "a chain repeats a point")
    pa = np.concatenate([old_from, ch_from])
    pb = np.concatenate([old_to, ch_to])
    segs = np.stack([np.minimum(pa, pb), np.maximum(pa, pb)], axis=1)
    sk2 = edge_keys(segs)
    so = np.argsort(sk2, kind="stable")
    require("REFN", bool(np.all(sk2[so][1:] != sk2[so][:-1])), "a map edge appears twice")
    new, region, n_regions = triangulate(new_pts, segs[so], "REFN", st.seen)
    # 3. Faces: the feature of every region, predicted from the sides of the level's edges.
    look = _halfedge_lookup(st.triangles)
    face = np.concatenate([st.triangle_face, [-1]])
    left = face[_left_triangle(look, a, b)]
    right = face[_left_triangle(look, b, a)]
    look2 = _halfedge_lookup(new.triangles)
    hf = np.concatenate([old_from, old_to])
    ht = np.concatenate([old_to, old_from])
    lab = np.concatenate([left[old_of], right[old_of]])
    tri = _left_triangle(look2, hf, ht)
    ok = tri >= 0
    hk = (hf[ok] << 32) | ht[ok]
    hr, lab = region[tri[ok]], lab[ok]
    ho = np.argsort(hk)
    hr, lab = hr[ho], lab[ho]
    r_first, idx = np.unique(hr, return_index=True)
    has = np.zeros(n_regions, dtype=np.int32)
    pred = np.full(n_regions, -1, dtype=np.int64)
    has[r_first], pred[r_first] = 1, lab[idx]
    sym = read(C_FACE + has, "faces", prediction=pred, has=has, state=new, region=region)
    require("REFN", bool(np.all(sym >= 0)), "a negative face symbol")
    require("REFN", bool(np.all((sym != 0) | (has == 1))), "a face without prediction keeps it")
    is_new = sym == 1
    seen_before = st.seen + np.cumsum(is_new) - is_new
    rfeat = np.where(sym == 0, pred, np.where(is_new, seen_before, np.where(sym == 2, -1, sym - 3)))
    require("REFN", bool(np.all((sym < 3) | (sym - 3 < seen_before))),
            "a face names a feature not yet numbered")
    new.seen = st.seen + int(is_new.sum())
    require("REFN", new.seen <= n_features, f"{new.seen} features, the header says {n_features}")
    new.triangle_face = rfeat[region]
    return new


def _chain_points(read: Callable, starts: list[int], n_pts: int) -> NDArray[np.int64]:
    """Step 2's points: deltas from the previous point, each in the context of the last."""
    out = np.empty((n_pts, 2), dtype=np.int64)
    first = set(starts)
    x = y = pdx = pdy = 0
    one = np.empty(1, dtype=np.int32)
    for j in range(n_pts):
        if j in first:
            one[0] = C_FX
            dx = int(read(one, "chain x")[0])
            one[0] = C_FY + _cls(dx)
            dy = int(read(one, "chain y")[0])
            pdx = pdy = 0
        else:
            one[0] = C_DX + 3 * _cls(pdx) + (pdx > 0) - (pdx < 0) + 1
            dx = int(read(one, "chain x")[0])
            one[0] = C_DY + 3 * _cls(dx) + (pdy > 0) - (pdy < 0) + 1
            dy = int(read(one, "chain y")[0])
            pdx, pdy = dx, dy
        x, y = x + dx, y + dy
        require("REFN", 0 <= x < GRID_LIMIT and 0 <= y < GRID_LIMIT,
                "a chain point is off the grid")
        out[j] = x, y
    return out


def _cls(v: int) -> int:
    return min(abs(v).bit_length(), 15)


def reader_room(read: Callable, k: int) -> bool:
    """Whether a decoding `read` may still give k symbols (always true when encoding)."""
    r = getattr(read, "__self__", None)
    return not isinstance(r, Reader) or r.used + k <= r.budget


# ---------------------------------------------------------------------------- decoding

def base_state(base: dict[str, bytes], header: dict, max_nodes: int, max_inflated: int,
               minor: int = VERSION[1]) -> LevelState:
    """The coarsest level from its geometry sections (a compact stream's HEAD to FACE) of a
    stream of version 2.`minor` (its NODE coding: section 5.1)."""
    require("HEAD", header["profile"] == "compact", "a progressive stream is compact")
    g = decode_sections(base, minor, max_nodes, max_inflated)
    require("NODE", not g.steiner.any(), "a progressive stream has no Steiner points")
    segs = g.edges[g.bits.astype(bool)].astype(np.int64)
    seen = int(g.tri_face.max(initial=-1)) + 1
    return LevelState(g.P, segs, g.tri, g.tri_face, g.edges, g.bits, g.cons, g.mesh.halfedges,
                      seen)


@dataclass
class ProgressiveMap:
    """A progressive stream being decoded: the finest level so far, refined as data arrives.

    Attributes
    ----------
    state : LevelState
        The current level's nodes, map edges and triangulation.
    level : int
        Its index (0: the coarsest).
    tolerances : list of float
        Every level's tolerance in grid cells, coarsest first (the last is 0).
    header : dict
        The stream's header (its counts are those of level 0).
    features : list of dict
        The attribute table (placeholders ``{"id": k}`` until ATTR has been read).
    """

    state: LevelState
    level: int
    tolerances: list[float]
    header: dict
    features: list[dict[str, Any]]
    column_types: dict[str, str]
    base_crc: int
    max_nodes: int = MAX_NODES
    pending: list[bytes] = field(default_factory=list)  # refinements read but not applied

    @property
    def n_features(self) -> int:
        return self.header["counts"]["features"]

    def apply(self, payload: bytes) -> None:
        """Apply the refinement from the current level to the next."""
        if self.level + 1 >= len(self.tolerances):
            raise StreamError("REFN", f"a refinement beyond the last level ({self.level})")
        self.state = refine(self.state, Reader(payload).get, self.n_features, self.max_nodes)
        self.level += 1

    def refine(self, data: bytes) -> None:
        """Apply a refinement stream (`refinement_stream`, the server's ``from=`` answer)."""
        found = _walk(data)
        base = _expect(found, 0, "BASE")
        k, pos = read_varint(base, 0, "BASE", "the level")
        require("BASE", len(base) == pos + 4, "not a level and a CRC")
        require("BASE", struct.unpack_from("<I", base, pos)[0] == self.base_crc,
                "the refinements are of another stream")
        require("BASE", k == self.level, f"the refinements start at level {k}, this map is at "
                                          f"level {self.level}")
        for i in range(1, len(found)):
            self.apply(_expect(found, i, "REFN"))

    def decoded(self) -> DecodedMap:
        """The current level as a `DecodedMap` (features merged away: rows without geometry)."""
        s, h = self.state, self.header
        grid = Grid(tuple(h["grid"]["origin"]), tuple(h["grid"]["scale"]), h["grid"]["crs"],
                    method="stream")
        dm = DecodedMap.from_stream(s.points, np.zeros(len(s.points), dtype=bool), s.triangles,
                                    s.triangle_face, s.edges, s.bits.astype(bool), s.cons,
                                    self.features, grid, "compact", s.halfedges,
                                    self.column_types)
        dm.level = self.level
        dm.tolerance = self.tolerances[self.level]
        return dm


def open_progressive(data: bytes, prefix: bool = False, level: int | None = None, *,
                     max_nodes: int = MAX_NODES, max_inflated: int = MAX_INFLATED
                     ) -> ProgressiveMap:
    """Decode a progressive stream (whole, cut to a level, or a prefix) up to a level.

    Parameters
    ----------
    data : bytes
        A progressive stream, or with ``prefix=True`` its first bytes up to the end of a
        level (`level_info` lists each level's prefix length): no ATTR, no END.
    level : int, optional
        Apply the refinements up to this level (default: every one the stream holds);
        the others stay in ``pending``.
    """
    if prefix:
        found = _walk_prefix(data)
        parts = {"base": {t: _expect(found, i, t) for i, t in enumerate(BASE_TAGS)},
                 "tolerances": read_levels(_expect(found, 5, "LEVS")),
                 "refinements": [_expect(found, i, "REFN") for i in range(6, len(found))],
                 "attributes": None}
        require("REFN", len(parts["refinements"]) < len(parts["tolerances"]),
                "more refinements than the level table has levels")
    else:
        parts = split_stream(data)
    held = len(parts["refinements"])
    level = held if level is None else level
    if not 0 <= level <= held:
        raise ValueError(f"level {level} is not in this stream: it holds levels 0 to {held}"
                         f" of {len(parts['tolerances'])}")
    header = read_header(parts["base"]["HEAD"])
    minor = struct.unpack_from("<H", data, len(MAGIC) + 2)[0]  # NODE's coding (section 5.1)
    st = base_state(parts["base"], header, max_nodes, max_inflated, minor)
    F = header["counts"]["features"]
    features: list[dict[str, Any]] = [{"id": k, "properties": {}} for k in range(F)]
    types: dict[str, str] = {}
    if parts["attributes"] is not None:
        raw = attribute_text(parts["attributes"], VERSION[1], max_inflated)
        try:
            features, types = parse_table(raw)
        except ValueError as e:
            raise StreamError("ATTR", f"not a valid attribute table ({e})") from None
        require("ATTR", len(features) == F, f"{len(features)} features, the header says {F}")
    pm = ProgressiveMap(st, 0, parts["tolerances"], header, features, types,
                        base_crc(parts["base"], parts["tolerances"]), max_nodes,
                        list(parts["refinements"]))
    for _ in range(level):
        pm.apply(pm.pending.pop(0))
    return pm


def _walk_prefix(data: bytes) -> list[tuple[str, bytes, int]]:
    """The sections of a stream prefix: whole sections, CRCs checked, no END."""
    data = bytes(data)
    require("container", len(data) >= 12 and data[:8] == MAGIC, "not a pmcdt stream prefix")
    pos, out = 12, []
    while pos < len(data):
        require("container", pos + 8 <= len(data), "the prefix ends inside a section")
        tag = data[pos: pos + 4].decode("latin-1")
        (length,) = struct.unpack_from("<I", data, pos + 4)
        end = pos + 8 + length
        require(tag, end + 4 <= len(data), "the prefix ends inside this section")
        payload = data[pos + 8: end]
        require(tag, struct.unpack_from("<I", data, end)[0] ==
                zlib.crc32(data[pos: pos + 4] + payload), "checksum mismatch (corrupt data)")
        out.append((tag, payload, end + 4))
        pos = end + 4
    return out


def base_crc(base: dict[str, bytes], tolerances: list[float]) -> int:
    """CRC-32 of the base sections' payloads and the level table: names one hierarchy."""
    crc = 0
    for t in BASE_TAGS:
        crc = zlib.crc32(base[t], crc)
    return zlib.crc32(write_levels(tolerances), crc)


def decode_progressive(data: bytes, level: int | None = None, prefix: bool = False, *,
                       max_nodes: int = MAX_NODES, max_inflated: int = MAX_INFLATED
                       ) -> DecodedMap:
    """Decode level `level` (default: the finest held) of a progressive stream."""
    return open_progressive(data, prefix, level, max_nodes=max_nodes,
                            max_inflated=max_inflated).decoded()


# ---------------------------------------------------------------------------- encoding

class _Writer:
    """The encoder's side of `refine`: hands over prepared values, coding them as it goes."""

    def __init__(self, values: dict[str, NDArray], faces: Callable) -> None:
        self.enc = _core.SymbolEncoder(N_CONTEXTS)
        self.faces = faces
        self.values = {k: np.asarray(v, dtype=np.int64).ravel().tolist() for k, v in values.items()}
        self.taken = dict.fromkeys(values, 0)

    def get(self, ctx: NDArray, what: str, **info) -> NDArray[np.int64]:
        if what == "faces":
            v = self.faces(**info)
        else:  # the next len(ctx) values of that kind
            i = self.taken[what]
            v, self.taken[what] = self.values[what][i: i + len(ctx)], i + len(ctx)
        v = np.ascontiguousarray(v, dtype=np.int64).ravel()
        if len(v) != len(ctx):
            raise AssertionError(f"progressive encoder: {len(v)} {what} for {len(ctx)} contexts")
        self.enc.put(np.ascontiguousarray(ctx, dtype=np.int32), v)
        return v


# ---------------------------------------------------------------------------- serving

def level_stream(data: bytes, level: int) -> bytes:
    """The stream cut to levels 0 to `level`: what ``map?level=K`` serves (attributes kept)."""
    parts = split_stream(data)
    _check_level(parts, level)
    base = [(t, parts["base"][t]) for t in BASE_TAGS]
    levs = ("LEVS", write_levels(parts["tolerances"]))
    refs = [("REFN", r) for r in parts["refinements"][:level]]
    return _pack(base + [levs] + refs + [("ATTR", parts["attributes"])])


def refinement_stream(data: bytes, start: int, level: int | None = None) -> bytes:
    """The refinements from level `start` up to `level` (default: the last): ``from=K``."""
    parts = split_stream(data)
    level = len(parts["refinements"]) if level is None else level
    _check_level(parts, level)
    if not 0 <= start <= level:
        raise ValueError(f"from={start} must lie between 0 and the level {level}")
    head = _varint(start) + struct.pack("<I", base_crc(parts["base"], parts["tolerances"]))
    return _pack([("BASE", head)] + [("REFN", r) for r in parts["refinements"][start:level]])


def _check_level(parts: dict, level: int) -> None:
    held = len(parts["refinements"])
    if not 0 <= level <= held:
        raise ValueError(f"level {level} is not in this stream: it holds levels 0 to {held}")


def level_info(data: bytes) -> list[dict[str, Any]]:
    """Per level, coarsest first: tolerance (grid cells), bytes of the prefix up to it, nodes."""
    return _levels_of(data)[0]


def _levels_of(data: bytes) -> tuple[list[dict[str, Any]], ProgressiveMap]:
    parts = split_stream(data)
    pm = open_progressive(data, level=0)
    out = []
    for k, end in enumerate(parts["ends"]):
        if k:
            pm.apply(pm.pending.pop(0))
        out.append({"level": k, "tolerance": parts["tolerances"][k], "bytes": end,
                    "nodes": len(pm.state.points), "map_edges": len(pm.state.segments),
                    "features": len(np.unique(pm.state.triangle_face[
                        pm.state.triangle_face >= 0]))})
    return out, pm


def progressive_info(data: bytes) -> dict[str, Any]:
    """What ``pmcdt info`` shows of a progressive stream: its header, sections and levels."""
    parts = split_stream(data)
    header = read_header(parts["base"]["HEAD"])
    sizes: dict[str, int] = {"container": len(MAGIC) + 4}
    for tag, payload, _ in _walk(data):
        key = tag.strip()
        sizes[key] = sizes.get(key, 0) + len(payload) + 12
    sizes["END"] = 16
    levels, pm = _levels_of(data)
    P = pm.state.points
    bbox = P.min(axis=0).tolist() + P.max(axis=0).tolist() if len(P) else None
    return {"bytes": len(data), "profile": header["profile"], "grid": header["grid"],
            "bbox": bbox, "counts": header["counts"] | {"steiner": 0}, "sections": sizes,
            "levels": levels, "attributes": len(parts["attributes"]) + 12}
