"""Writers of the formats that ``bench/sizes.py`` compares the .pmcdt stream with.

Every writer puts the same map on the same integer grid as the stream, so that the sizes compare
what it costs to carry one map exactly, not a difference of precision:

- TopoJSON: the file's own object with only the arcs it uses (re-indexed), or, for sources that
  are not quantized TopoJSON, a topology built from the planar map on its grid;
- GeoJSON, Geobuf, FlatGeobuf: the features' polygons in integer grid coordinates;
- Draco: a triangulation of the map's points as a mesh, quantized with a step of one grid cell;
- the bare arcs: LEB128 varints of their zigzag deltas, and their static order-0 entropy.

Nothing here is part of the pmcdt package.
"""

from __future__ import annotations

import gzip
import json
import os
import tempfile
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

# ---------------------------------------------------------------------------------------------
# Byte counts.


def compressed_sizes(data: bytes) -> tuple[int, int, int]:
    """Bytes of `data` raw, after ``gzip -9`` and after ``brotli -q 11``.

    Examples
    --------
    >>> raw, gz, br = compressed_sizes(b"abc" * 1000)
    >>> raw, gz < 100, br < 100
    (3000, True, True)
    """
    import brotli

    return (len(data), len(gzip.compress(data, compresslevel=9, mtime=0)),
            len(brotli.compress(data, quality=11)))


def minified_json(obj: Any) -> bytes:
    """JSON without any optional whitespace, UTF-8."""
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False).encode("utf-8")


# ---------------------------------------------------------------------------------------------
# Integers: zigzag, varints, order-0 entropy.


def zigzag(v: NDArray[np.integer]) -> NDArray[np.int64]:
    """Signed to unsigned: 0, -1, 1, -2, ... -> 0, 1, 2, 3, ...

    Examples
    --------
    >>> zigzag(np.array([0, -1, 1, -2, 2])).tolist()
    [0, 1, 2, 3, 4]
    """
    v = np.asarray(v, dtype=np.int64)
    return np.where(v >= 0, 2 * v, -2 * v - 1)


def varints(values: NDArray[np.integer]) -> bytes:
    """Unsigned LEB128: 7 bits per byte, low groups first, high bit set on all but the last.

    Examples
    --------
    >>> varints(np.array([0, 1, 127, 128, 300])).hex()
    '00017f8001ac02'
    """
    v = np.asarray(values, dtype=np.uint64).ravel()
    if v.size == 0:
        return b""
    if (np.asarray(values) < 0).any():
        raise ValueError("varints of negative values: zigzag them first")
    # Number of 7-bit groups of each value (at least one), then every group as a byte.
    groups = np.ones(v.size, dtype=np.int64)
    rest = v >> np.uint64(7)
    while rest.any():
        groups += rest > 0
        rest >>= np.uint64(7)
    starts = np.concatenate([[0], np.cumsum(groups)[:-1]])
    out = np.zeros(int(groups.sum()), dtype=np.uint8)
    for g in range(int(groups.max())):
        sel = groups > g
        byte = (v[sel] >> np.uint64(7 * g)) & np.uint64(0x7F)
        more = (groups[sel] > g + 1).astype(np.uint64) << np.uint64(7)
        out[starts[sel] + g] = (byte | more).astype(np.uint8)
    return out.tobytes()


def order0_entropy_bytes(values: NDArray[np.integer]) -> float:
    """Static order-0 entropy of a sequence, in bytes: ``sum(-log2(count/n)) / 8``.

    The model (the symbol counts) is not counted: this is the bound that any coder using one
    fixed distribution for the whole sequence cannot beat.

    Examples
    --------
    >>> order0_entropy_bytes(np.array([0, 1, 0, 1, 0, 1, 0, 1]))
    1.0
    >>> order0_entropy_bytes(np.array([5, 5, 5]))
    0.0
    """
    v = np.asarray(values).ravel()
    if v.size == 0:
        return 0.0
    _, counts = np.unique(v, return_counts=True)
    return float(-(counts * np.log2(counts / v.size)).sum() / 8)


def _gamma_bits(v: NDArray[np.int64]) -> NDArray[np.int64]:
    """Bits of the Elias-gamma codes of positive integers: 2 floor(log2 v) + 1."""
    v = np.asarray(v, dtype=np.int64)
    return 2 * (np.floor(np.log2(np.maximum(v, 1))).astype(np.int64)) + 1


def arc_figures(arcs: list[NDArray[np.int64]]) -> dict[str, float]:
    """The two "bare arcs" anchors for arcs given in absolute grid coordinates.

    ``entropy``: static order-0 entropy of the zigzag deltas inside the arcs, with one model
    for x and one for y, plus that of the arc starts, each coded as the zigzag delta from the
    previous arc's last point (again one model per axis; the first arc starts from (0, 0)).
    This reproduces the issue's figures (81,913 bytes for counties-10m, 149,296 for
    countries-50m). ``varint_stream``: per arc, its point count, then its start (delta from
    the previous arc's end) and its deltas, x and y interleaved, all zigzag LEB128 varints: a
    stream that rebuilds the arcs (but no topology); ``bench/sizes.py`` brotli-compresses it.
    """
    if not arcs:
        return {"entropy": 0.0, "varint_stream": b"", "symbols": 0, "values": 0, "points": 0,
                "distinct": 0, "table": 0.0}
    starts = np.array([a[0] for a in arcs], dtype=np.int64)
    ends = np.array([a[-1] for a in arcs], dtype=np.int64)
    prev_end = np.vstack([np.zeros((1, 2), np.int64), ends[:-1]])
    start_d = zigzag(starts - prev_end)
    inner = [np.diff(a, axis=0) for a in arcs]
    deltas = zigzag(np.concatenate(inner)) if inner else np.empty((0, 2), np.int64)
    models = (deltas[:, 0], deltas[:, 1], start_d[:, 0], start_d[:, 1])
    entropy = sum(order0_entropy_bytes(m) for m in models)
    # The size of the four alphabets, which the static bound does not charge: when it nears
    # the number of coded values, the bound says little (most symbols occur once).
    symbols = sum(len(np.unique(m)) for m in models)
    # What a real static order-0 coder would add: its tables, here each model's sorted
    # distinct symbols as Elias-gamma gaps and their counts as Elias-gamma.
    table_bits = 0
    for m in models:
        values, counts = np.unique(m, return_counts=True)
        gaps = np.diff(np.concatenate([[-1], values])).astype(np.int64)
        table_bits += int(_gamma_bits(gaps).sum() + _gamma_bits(counts).sum())
    parts = []
    for a, s, d in zip(arcs, start_d, inner):
        parts.append(np.array([len(a)], np.int64))
        parts.append(s)
        parts.append(zigzag(d).ravel())
    stream = varints(np.concatenate(parts))
    distinct = len(np.unique(np.concatenate(arcs), axis=0))
    return {"entropy": entropy, "varint_stream": stream, "symbols": symbols,
            "table": table_bits / 8,
            "values": int(sum(m.size for m in models)),
            "points": int(sum(len(a) for a in arcs)), "distinct": distinct}


# ---------------------------------------------------------------------------------------------
# TopoJSON.


def _arc_refs(arcs: Any, out: list[int]) -> None:
    """Collect every arc index of a (nested) TopoJSON ``arcs`` member."""
    if isinstance(arcs, int):
        out.append(arcs)
    else:
        for a in arcs:
            _arc_refs(a, out)


def _remap_refs(arcs: Any, new: dict[int, int]) -> Any:
    """The same nesting with arc ``i`` renamed ``new[i]`` (``~i`` -> ``~new[i]``)."""
    if isinstance(arcs, int):
        return new[arcs] if arcs >= 0 else ~new[~arcs]
    return [_remap_refs(a, new) for a in arcs]


def _geometries(obj: dict) -> list[dict]:
    if obj.get("type") == "GeometryCollection":
        out = []
        for g in obj.get("geometries", []):
            out.extend(_geometries(g))
        return out
    return [obj]


def extract_object(topo: dict, name: str, attributes: bool) -> tuple[dict, list[int]]:
    """One object of a topology with only the arcs it uses, re-indexed in their file order.

    The transform (the file's quantization) is kept as it is. Without `attributes`, every
    ``id``, ``properties`` and ``bbox`` member is dropped (the .pmcdt stream carries ids and
    attributes in its ATTR section, which its geometry-only size excludes); with them, ``id``
    and ``properties`` are kept as in the file. The topology's own ``bbox`` is dropped
    (derivable). Returns the new topology and the original indices of the kept arcs.

    Examples
    --------
    >>> topo = {"type": "Topology", "arcs": [[[0, 0], [1, 0]], [[5, 5], [1, 1]],
    ...                                       [[1, 0], [0, 1], [-1, -1]]],
    ...         "objects": {"a": {"type": "GeometryCollection", "geometries": [
    ...             {"type": "Polygon", "arcs": [[0, ~2]], "id": 7}]}}}
    >>> out, kept = extract_object(topo, "a", attributes=False)
    >>> kept, out["objects"]["a"]["geometries"], len(out["arcs"])
    ([0, 2], [{'type': 'Polygon', 'arcs': [[0, -2]]}], 2)
    """
    obj = topo["objects"][name]
    refs: list[int] = []
    for g in _geometries(obj):
        _arc_refs(g.get("arcs", []), refs)
    kept = sorted({r if r >= 0 else ~r for r in refs})
    new = {old: i for i, old in enumerate(kept)}
    keep = ("id", "properties") if attributes else ()

    def copy(g: dict) -> dict:
        out = {"type": g["type"]}
        if g["type"] == "GeometryCollection":
            out["geometries"] = [copy(h) for h in g.get("geometries", [])]
        elif "arcs" in g:
            out["arcs"] = _remap_refs(g["arcs"], new)
        elif "coordinates" in g:
            out["coordinates"] = g["coordinates"]
        for k in keep:
            if k in g:
                out[k] = g[k]
        return out

    result: dict[str, Any] = {"type": "Topology"}
    if "transform" in topo:
        result["transform"] = topo["transform"]
    result["objects"] = {name: copy(obj)}
    result["arcs"] = [topo["arcs"][i] for i in kept]
    return result, kept


def absolute_arcs(topo: dict) -> list[NDArray]:
    """The arcs of a topology in absolute coordinates (delta-decoded when quantized)."""
    quantized = "transform" in topo
    out = []
    for a in topo["arcs"]:
        arr = np.asarray(a, dtype=np.int64 if quantized else np.float64)[:, :2]
        out.append(np.cumsum(arr, axis=0) if quantized else arr)
    return out


def quantize_topology(topo: dict, grid) -> tuple[dict, list[NDArray[np.int64]]]:
    """A topology with float arcs, quantized onto `grid` (pmcdt's ``Grid``).

    For TopoJSON files without a transform (absolute float coordinates): the arcs are moved to
    the grid the stream uses, consecutive repeated points are dropped (an arc keeps at least
    two positions, as TopoJSON requires), and the arcs are delta-encoded under a transform
    equal to the grid. Returns the topology and its arcs in absolute grid coordinates.
    """
    if "transform" in topo:
        raise ValueError("the topology is already quantized")
    arcs = []
    for a in absolute_arcs(topo):
        g = grid.from_crs_coords(a)
        keep = np.concatenate([[True], (np.diff(g, axis=0) != 0).any(axis=1)])
        g = g[keep]
        if len(g) == 1:
            g = np.vstack([g, g])
        arcs.append(g)
    out = dict(topo)
    out["transform"] = {"scale": list(map(float, grid.scale)),
                        "translate": list(map(float, grid.origin))}
    out["arcs"] = [np.vstack([a[:1], np.diff(a, axis=0)]).tolist() for a in arcs]
    # Keep the key order of a TopoJSON file: type, transform, objects, arcs.
    out = {k: out[k] for k in ("type", "transform", "objects", "arcs")}
    return out, arcs


def topology_from_map(planar_map, polygons: NDArray[np.object_],
                      features: list[dict] | None = None,
                      name: str = "features") -> tuple[dict, list[NDArray[np.int64]]]:
    """A quantized TopoJSON topology of a planar map, on the map's grid.

    Arcs are the maximal chains of map segments between junctions (vertices where other than
    two segments meet); a ring without a junction is one closed arc starting at its smallest
    vertex. Arcs are numbered in order of first use, walking the features in order, and a ring
    that runs along an arc backwards refers to it as ``~i``, as TopoJSON does.

    Parameters
    ----------
    planar_map : pmcdt.planarmap.PlanarMap
    polygons : ndarray of shapely (Multi)Polygons
        ``planar_map.feature_polygons()`` (grid coordinates).
    features : list of dict, optional
        ``{"id": ..., "properties": {...}}`` per feature to keep as attributes.
    name : str
        The object's name.

    Returns
    -------
    topology : dict
    arcs : list of (n, 2) int64 arrays, absolute grid coordinates
    """
    pts = np.asarray(planar_map.points, dtype=np.int64)
    keys = pts[:, 0] * (1 << 31) + pts[:, 1]
    if not np.all(keys[1:] > keys[:-1]):
        raise ValueError("planar map points are not sorted and distinct")
    deg = np.bincount(np.asarray(planar_map.segments).ravel(), minlength=len(pts))
    arc_index: dict[tuple[int, ...], int] = {}
    arcs: list[NDArray[np.int64]] = []

    def ref(piece: list[int]) -> int:
        t = tuple(piece)
        if t in arc_index:
            return arc_index[t]
        r = t[::-1]
        if r in arc_index:
            return ~arc_index[r]
        arc_index[t] = len(arcs)
        arcs.append(pts[list(piece)])
        return arc_index[t]

    def ring_refs(ring) -> list[int]:
        c = np.asarray(shapely.get_coordinates(ring)[:-1], dtype=np.int64)
        k = c[:, 0] * (1 << 31) + c[:, 1]
        idx = np.searchsorted(keys, k)
        if (idx >= len(keys)).any() or (keys[np.minimum(idx, len(keys) - 1)] != k).any():
            raise ValueError("a polygon vertex is not a point of the planar map")
        idx = idx.tolist()
        junctions = [i for i, v in enumerate(idx) if deg[v] != 2]
        if not junctions:
            m = idx.index(min(idx))
            rot = idx[m:] + idx[:m]
            return [ref(rot + rot[:1])]
        j0 = junctions[0]
        rot = idx[j0:] + idx[:j0]
        cut = [i - j0 for i in junctions] + [len(rot)]
        rot = rot + rot[:1]
        return [ref(rot[a:b + 1]) for a, b in zip(cut[:-1], cut[1:])]

    def polygon(p) -> list[list[int]]:
        return [ring_refs(p.exterior)] + [ring_refs(r) for r in p.interiors]

    geoms = []
    for k, g in enumerate(polygons):
        if g.geom_type == "Polygon":
            out = {"type": "Polygon", "arcs": polygon(g)}
        else:
            out = {"type": "MultiPolygon", "arcs": [polygon(p) for p in g.geoms]}
        if features is not None:
            out["id"] = features[k]["id"]
            out["properties"] = features[k]["properties"]
        geoms.append(out)
    g = planar_map.grid
    topo = {"type": "Topology",
            "transform": {"scale": list(map(float, g.scale)),
                          "translate": list(map(float, g.origin))},
            "objects": {name: {"type": "GeometryCollection", "geometries": geoms}},
            "arcs": [np.vstack([a[:1], np.diff(a, axis=0)]).tolist() for a in arcs]}
    return topo, arcs


# ---------------------------------------------------------------------------------------------
# GeoJSON, Geobuf, FlatGeobuf.


def _ring_text(ring) -> str:
    c = np.asarray(shapely.get_coordinates(ring), dtype=np.int64)
    return "[" + ",".join(f"[{x},{y}]" for x, y in c.tolist()) + "]"


def _polygon_text(p) -> str:
    return "[" + ",".join([_ring_text(p.exterior)] + [_ring_text(r) for r in p.interiors]) + "]"


def geojson_bytes(polygons: NDArray[np.object_], features: list[dict] | None = None) -> bytes:
    """A minified GeoJSON FeatureCollection with integer grid coordinates.

    Without `features`, each Feature has ``"properties": null`` and no ``id`` (geometry only);
    with them, its ``id`` and ``properties``.

    Examples
    --------
    >>> geojson_bytes(np.array([shapely.box(0, 0, 1, 1)]))[:60]
    b'{"type":"FeatureCollection","features":[{"type":"Feature","g'
    """
    out = []
    for k, g in enumerate(polygons):
        if g.geom_type == "Polygon":
            geom = '{"type":"Polygon","coordinates":' + _polygon_text(g) + "}"
        else:
            geom = ('{"type":"MultiPolygon","coordinates":['
                    + ",".join(_polygon_text(p) for p in g.geoms) + "]}")
        if features is None:
            out.append('{"type":"Feature","geometry":' + geom + ',"properties":null}')
        else:
            f = features[k]
            out.append('{"type":"Feature","id":' + minified_json(f["id"]).decode()
                       + ',"geometry":' + geom + ',"properties":'
                       + minified_json(f["properties"]).decode() + "}")
    return ('{"type":"FeatureCollection","features":[' + ",".join(out) + "]}").encode("utf-8")


def geobuf_bytes(geojson: bytes) -> bytes:
    """Geobuf (PyPI ``geobuf``) of an integer-coordinate GeoJSON, with precision 0.

    Geobuf stores ``round(x * 10**precision)`` as delta-coded varints; the coordinates are
    grid integers, so precision 0 is exact and the finest that adds nothing.
    """
    import geobuf

    return geobuf.encode(json.loads(geojson), 0)


def geobuf_coordinates(data: bytes) -> NDArray[np.int64]:
    """All coordinates of a Geobuf, decoded, rings closed, as GeoJSON lists them."""
    import geobuf

    fc = geobuf.decode(data)
    geoms = [shapely.geometry.shape(f["geometry"]) for f in fc["features"]]
    return np.asarray(shapely.get_coordinates(np.array(geoms, dtype=object)))


def flatgeobuf_bytes(polygons: NDArray[np.object_]) -> bytes:
    """FlatGeobuf written by GDAL (pyogrio), geometry only, without the spatial index.

    No attribute columns and no CRS (the coordinates are grid integers). The optional packed
    R-tree (``SPATIAL_INDEX=YES``, GDAL's default) is left out: it serves spatial queries, not
    the map, and would only add bytes to the anchor.
    """
    from pyogrio.raw import write

    types = {g.geom_type for g in polygons}
    gtype = types.pop() if len(types) == 1 else "Unknown"
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "map.fgb")
        write(path, shapely.to_wkb(polygons), field_data=[], fields=[], driver="FlatGeobuf",
              geometry_type=gtype, layer_options={"SPATIAL_INDEX": "NO"})
        with open(path, "rb") as f:
            return f.read()


def flatgeobuf_geometries(data: bytes) -> NDArray[np.object_]:
    """Read a FlatGeobuf back (for the exactness check)."""
    from pyogrio.raw import read

    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "map.fgb")
        with open(path, "wb") as f:
            f.write(data)
        meta, _, geometry, _ = read(path)
    return shapely.from_wkb(geometry)


# ---------------------------------------------------------------------------------------------
# Draco.

#: Largest quantization that float32 positions keep exact through Draco's quantizer: it
#: computes ``floor((v - origin) * inv_delta + 0.5)`` in float32, and from 2**23 on the
#: ``+ 0.5`` rounds to even (measured: 23 bits exact, 24 bits moves about half the points by
#: one cell).
DRACO_EXACT_BITS = 23


def draco_bytes(points: NDArray[np.integer], triangles: NDArray[np.integer],
                bits: int | None = None) -> tuple[bytes, dict[str, Any]]:
    """A Draco mesh (PyPI ``DracoPy``) of a 2-D triangulation: positions (x, y, 0).

    The positions are the grid coordinates minus their minimum. With ``quantization_origin =
    0`` and ``quantization_range = 2**bits - 1``, Draco's quantization step is exactly one grid
    cell, so the quantized values are the grid integers themselves: the finest quantization
    that adds nothing and, up to `DRACO_EXACT_BITS`, lossless. `bits` defaults to the number of
    bits of the largest extent. Compression level 10 (the best), default (edgebreaker)
    connectivity, vertex order not preserved.

    Returns
    -------
    data : bytes
    info : dict
        ``bits``, ``lossless`` (every decoded position is an input point and the decoded
        triangles are the input triangles, as sets of coordinates) and ``moved`` (input
        points not found among the decoded positions).
    """
    import DracoPy

    P = np.asarray(points, dtype=np.int64)
    P = P - P.min(axis=0)
    T = np.asarray(triangles, dtype=np.int64)
    if bits is None:
        bits = max(1, int(P.max()).bit_length())
    if not 1 <= bits <= 30:
        raise ValueError(f"Draco quantization bits must be in 1..30, got {bits}")
    pos = np.column_stack([P, np.zeros(len(P), np.int64)]).astype(np.float64)
    data = DracoPy.encode(pos, T.astype(np.uint32), quantization_bits=bits,
                          compression_level=10, quantization_range=float(2**bits - 1),
                          quantization_origin=[0.0, 0.0, 0.0])
    m = DracoPy.decode(data)
    Q = np.asarray(m.points, dtype=np.float64)[:, :2]
    F = np.asarray(m.faces, dtype=np.int64).reshape(-1, 3)
    integral = bool(np.all(Q == np.rint(Q)))
    Qi = np.rint(Q).astype(np.int64)

    def keyed(a: NDArray[np.int64]) -> NDArray[np.int64]:
        return a[:, 0] * (1 << 31) + a[:, 1]

    in_keys, out_keys = keyed(P), keyed(Qi)
    moved = int((~np.isin(in_keys, out_keys)).sum())

    def tri_set(keys: NDArray[np.int64], tri: NDArray[np.int64]) -> NDArray[np.int64]:
        return np.unique(np.sort(keys[tri], axis=1), axis=0)

    same_tris = (len(F) == len(T)
                 and np.array_equal(tri_set(in_keys, T), tri_set(out_keys, F)))
    lossless = integral and moved == 0 and len(Q) == len(P) and same_tris
    return data, {"bits": bits, "lossless": lossless, "moved": moved}
