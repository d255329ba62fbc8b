"""The decoded map: triangles with faces, and the original polygons straightened back.

Every feature's boundary is traced on the triangulation (the half-edges with
the feature on their left and something else on their right), Steiner points
are dropped from the rings (each Steiner chain straightens back into its
original segment), counter-clockwise rings become shells and clockwise rings
holes.  All of it is exact integer work on the grid; grid coordinates turn into
CRS coordinates only at the very end.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..extras import need
from ..geometry import edge_keys, keys_in, normalize_triangles, triangle_edges
from .attributes import FeatureRows, typed_column
from .grid import Grid


@dataclass
class DecodedMap:
    """A map rebuilt from a stream.

    Attributes
    ----------
    points : (N, 2) int64
        Grid coordinates; the first `n_original` are the map's vertices, the
        rest Steiner points.
    n_original : int
    triangles : (M, 3) int32
        The canonical (constrained) Delaunay triangulation, in the convention of
        `pmcdt.delaunay`.
    triangle_face : (M,) int32
        Feature index of each triangle, -1 outside every feature.
    edges : (E, 2) int32
        Triangulation edges, ``from < to``, sorted.
    edge_is_map : (E,) bool
        Whether each edge lies on a map edge.
    constraints : (C, 2) int32
        Map edges that were sent explicitly.
    features : list of dict
        ``{"id": ..., "properties": {...}}`` per feature index.
    grid : Grid
    profile : str
    column_types : dict of str to str
        Columns whose JSON values in `features` stand for another type: ``"float"``
        (infinities as text, missing as null), ``"datetime"``, ``"date"`` (ISO text),
        ``"bytes"`` (hex); `to_geodataframe` gives them back as that type.
    tile : dict or None
        For a tile of a tiled map: ``z, x, y``, its ``box`` and its ``cuts`` (the nodes the
        cut added, as an ``(K, 2)`` int64 array), docs/format.md section 7.1.
    """

    points: NDArray[np.int64]
    n_original: int
    triangles: NDArray[np.int32]
    triangle_face: NDArray[np.int32]
    edges: NDArray[np.int32]
    edge_is_map: NDArray[np.bool_]
    constraints: NDArray[np.int32]
    features: list[dict[str, Any]]
    grid: Grid
    profile: str
    _steiner: NDArray[np.bool_] | None = None
    _halfedges: NDArray[np.int32] | None = None  # twin of half-edge 3t + i, as the mesh had it
    column_types: dict[str, str] = field(default_factory=dict)
    tile: dict[str, Any] | None = None

    @classmethod
    def from_stream(cls, P, steiner, tri, tri_face, edges, bits, cons, features, grid, profile,
                    halfedges=None, column_types=None):
        return cls(P, int((~steiner).sum()), tri, np.asarray(tri_face, dtype=np.int32), edges,
                   bits, np.asarray(cons, dtype=np.int32).reshape(-1, 2), features, grid,
                   profile, steiner, halfedges, dict(column_types or {}))

    @property
    def is_steiner(self) -> NDArray[np.bool_]:
        if self._steiner is not None:
            return self._steiner
        s = np.zeros(len(self.points), dtype=bool)
        s[self.n_original:] = True
        return s

    def originals_first(self) -> DecodedMap:
        """The same map with the original vertices relabelled to come first (stable)."""
        st = self.is_steiner
        order = np.concatenate([np.flatnonzero(~st), np.flatnonzero(st)])
        if np.array_equal(order, np.arange(len(order))):
            return DecodedMap(self.points, self.n_original, self.triangles, self.triangle_face,
                              self.edges, self.edge_is_map, self.constraints, self.features,
                              self.grid, self.profile, None, self._halfedges,
                              self.column_types)
        new = np.empty(len(order), dtype=np.int64)
        new[order] = np.arange(len(order))
        # Relabelled, the triangles go back into the one convention, twins and faces along.
        canon = normalize_triangles(new[self.triangles], self._halfedges)
        tri = canon.triangles
        edges = triangle_edges(tri, len(order))
        old_keys = edge_keys(new[self.edges])
        map_keys = old_keys[self.edge_is_map]
        is_map = keys_in(edge_keys(edges), np.sort(map_keys))
        cons = np.sort(new[self.constraints], axis=1).astype(np.int32)
        return DecodedMap(self.points[order], self.n_original, tri,
                          self.triangle_face[canon.order], edges, is_map, cons, self.features,
                          self.grid, self.profile, None, canon.halfedges, self.column_types)

    # ------------------------------------------------------------------ polygons
    def feature_rings(self) -> list[list[list[int]]]:
        """Per feature, its boundary rings as lists of original vertex indices.

        Counter-clockwise rings bound the feature from outside, clockwise ones
        are holes.  Steiner points are removed (chains straightened).
        """
        return [[r for r, _ in rings] for rings in self._rings()]

    def _rings(self) -> list[list[tuple[list[int], int]]]:
        """Per feature, its rings with the sign of their area (> 0: shell, < 0: hole)."""
        verts, offsets, feature = _trace_rings(self.triangles, self.triangle_face,
                                               self._halfedges)
        keep = ~self.is_steiner[verts]
        ring_of = np.repeat(np.arange(len(feature)), np.diff(offsets))[keep]
        verts = verts[keep]
        offsets = np.concatenate([[0], np.cumsum(np.bincount(ring_of, minlength=len(feature)))])
        rings: list[list[tuple[list[int], int]]] = [[] for _ in self.features]
        simple = ~_has_repeats(verts, ring_of, len(feature))
        area = _twice_areas(self.points, verts, offsets)
        vl, ol = verts.tolist(), offsets.tolist()
        for k, f in enumerate(feature.tolist()):
            ring = vl[ol[k]:ol[k + 1]]
            if simple[k]:
                if len(ring) >= 3:
                    rings[f].append((ring, int(np.sign(area[k]))))
                continue
            for r in _split_at_repeats(ring):
                if len(r) >= 3:
                    rings[f].append((r, int(np.sign(_twice_areas(
                        self.points, np.asarray(r), np.array([0, len(r)]))[0]))))
        return rings

    def feature_polygons(self) -> list[list[tuple[list[int], list[list[int]]]]]:
        """Per feature, its polygons as (shell, holes) of original vertex indices."""
        out = []
        for rings in self._rings():
            shells = [r for r, sign in rings if sign > 0]
            holes = [r for r, sign in rings if sign < 0]
            out.append(_assign_holes(self.points, shells, holes))
        return out

    def to_geojson(self) -> dict[str, Any]:
        """A GeoJSON FeatureCollection in the grid's CRS coordinates."""
        xy = self.grid.to_crs_coords(self.points).tolist()

        def ring(r: list[int]) -> list[list[float]]:
            return [xy[v] for v in r] + [xy[r[0]]]

        feats = []
        for info, polys in zip(self.features, self.feature_polygons()):
            coords = [[ring(s)] + [ring(h) for h in hs] for s, hs in polys]
            geom = ({"type": "Polygon", "coordinates": coords[0]} if len(coords) == 1 else
                    {"type": "MultiPolygon", "coordinates": coords})
            feats.append({"type": "Feature", "id": info.get("id"),
                          "properties": info.get("properties", {}), "geometry": geom})
        return {"type": "FeatureCollection", "features": feats}

    def columns(self) -> tuple[str, dict[str, list[Any]]]:
        """The feature table as JSON values per column: the id column's name, and every
        column (the ids first, under that name, then the properties in order).

        The id goes in column ``id``, unless a property of that name holds something else:
        then in ``feature_id`` (or ``feature_id_2``, ...), never overwritten by it.
        """
        feats = self.features
        if isinstance(feats, FeatureRows) and len(feats) > 0:
            props = dict(feats.columns)
            ids = feats.ids
        else:
            ids = [f.get("id") for f in feats]
            names = list(dict.fromkeys(k for f in feats for k in f.get("properties", {})))
            props = {n: [f.get("properties", {}).get(n) for f in feats] for n in names}
        key = "id"
        if "id" in props and props["id"] != ids:
            key, n = "feature_id", 1
            while key in props:
                n += 1
                key = f"feature_id_{n}"
        return key, {key: ids, **{n: v for n, v in props.items() if n != key}}

    def geometries(self) -> NDArray[np.object_]:
        """One shapely geometry per feature in CRS coordinates: a Polygon, a MultiPolygon
        for several parts, an empty MultiPolygon for a feature left without area."""
        return _shapely_polygons(self.grid.to_crs_coords(self.points), self.feature_polygons())

    def to_geodataframe(self):
        """A geopandas GeoDataFrame (requires geopandas), with the CRS when known.

        One row per feature: its id in the column `columns` names, then its properties,
        typed as the stream's `column_types` say.
        """
        gpd = need("geopandas", "geo", "DecodedMap.to_geodataframe")
        key, data = self.columns()
        gdf = gpd.GeoDataFrame(data, geometry=self.geometries(), crs=self.grid.crs)
        for name, kind in self.column_types.items():
            if name in gdf.columns and name not in (key, "geometry"):
                gdf[name] = typed_column(data[name], kind)
        return gdf


def _shapely_polygons(xy: NDArray, polygons: list) -> NDArray[np.object_]:
    """One shapely geometry per feature (a Polygon, or a MultiPolygon for several parts) from
    rings of vertex indices into `xy`, built in one call (as GeoArrow ragged arrays)."""
    import shapely

    idx: list[int] = []
    ring_off, poly_off, feat_off = [0], [0], [0]
    for polys in polygons:
        for shell, holes in polys:
            for r in [shell, *holes]:
                idx.extend(r)
                idx.append(r[0])
                ring_off.append(len(idx))
            poly_off.append(len(ring_off) - 1)
        feat_off.append(len(poly_off) - 1)
    coords = xy[np.asarray(idx, dtype=np.int64)] if idx else np.empty((0, 2))
    geoms = shapely.from_ragged_array(
        shapely.GeometryType.MULTIPOLYGON, coords,
        (np.asarray(ring_off), np.asarray(poly_off), np.asarray(feat_off)))
    single = shapely.get_num_geometries(geoms) == 1
    geoms[single] = shapely.get_geometry(geoms[single], 0)
    return geoms


def _trace_rings(tri: NDArray, face: NDArray, halfedges: NDArray | None = None):
    """Every boundary ring of every feature: (vertices, offsets, feature per ring).

    A boundary half-edge has a feature on its left and another face (or the
    hull) on its right.  From the end vertex of one boundary half-edge the next
    is found by rotating through the feature's triangles around that vertex,
    which keeps rings that touch at a vertex apart.  Ring ``k`` is
    ``vertices[offsets[k]:offsets[k + 1]]``; rings come in the order of their
    first boundary half-edge (by index), each starting there.  `halfedges`, the
    twin of every half-edge, is found from the triangles when not given.
    """
    tri = np.asarray(tri, dtype=np.int64)
    m = len(tri)
    he_from = tri.reshape(-1)
    opp = (_twins(tri) if halfedges is None else np.asarray(halfedges, dtype=np.int64))
    he_face = np.repeat(np.asarray(face, dtype=np.int64), 3)
    boundary = (he_face >= 0) & ((opp < 0) | (he_face[np.maximum(opp, 0)] != he_face))
    nxt = np.arange(3 * m).reshape(-1, 3)[:, [1, 2, 0]].reshape(-1)
    # Rotate every boundary half-edge's successor candidate around its end vertex at once;
    # a non-boundary half-edge has the same feature across it, so its twin exists.
    bnd = np.flatnonzero(boundary)
    e = nxt[bnd]
    todo = np.flatnonzero(~boundary[e])
    while len(todo):
        e[todo] = nxt[opp[e[todo]]]
        todo = todo[~boundary[e[todo]]]
    # The successors form a permutation of the boundary half-edges; its cycles are the rings.
    where = np.full(3 * m, -1, dtype=np.int64)
    where[bnd] = np.arange(len(bnd))
    lead, pos = _cycles(where[e])
    order = np.lexsort((pos, lead))
    starts = np.flatnonzero(pos[order] == 0)
    offsets = np.append(starts, len(order)).astype(np.int64)
    return he_from[bnd[order]], offsets, he_face[bnd[order[starts]]]


def _twins(tri: NDArray[np.int64]) -> NDArray[np.int64]:
    """The twin of every half-edge of a triangle list, -1 on the hull."""
    he_from = tri.reshape(-1)
    he_to = tri[:, [1, 2, 0]].reshape(-1)
    keys = (he_from << 32) | he_to
    order = np.argsort(keys)
    rev = (he_to << 32) | he_from
    pos = np.minimum(np.searchsorted(keys[order], rev), len(keys) - 1)
    return np.where(keys[order][pos] == rev, order[pos], -1)


def _cycles(succ: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    """For a permutation `succ` of ``0..n-1``: per element, the smallest element of its cycle
    (the leader) and its distance from the leader along the cycle.

    Pointer jumping, about log2 of the longest cycle rounds of whole-array steps: walking each
    cycle element by element in Python took most of the time of building the polygons.
    """
    idx = np.arange(len(succ))
    # After k rounds lead[i] is the least of the 2^k elements from i on.  Once a round
    # changes nothing, that window's least never grows along the cycle in steps of 2^k, so it
    # is the same at every start and is the cycle's least.
    lead, jump = idx.copy(), succ.copy()
    while True:
        new = np.minimum(lead, lead[jump])
        if np.array_equal(new, lead):
            break
        lead, jump = new, jump[jump]
    # Cut every cycle before its leader, then count each element's steps to the cut.
    tail = succ == lead
    dist = np.where(tail, 0, 1)
    jump = np.where(tail, idx, succ)
    while not np.array_equal(jump[jump], jump):
        dist, jump = dist + dist[jump], jump[jump]
    return lead, dist[lead] - dist


def _has_repeats(verts: NDArray, ring_of: NDArray, n_rings: int) -> NDArray[np.bool_]:
    """Per ring: does it pass some vertex twice?"""
    key = np.sort((ring_of.astype(np.int64) << 32) | verts)
    dup = key[1:][key[1:] == key[:-1]] >> 32
    out = np.zeros(n_rings, dtype=bool)
    out[dup] = True
    return out


def _twice_areas(points: NDArray, verts: NDArray, offsets: NDArray) -> NDArray[np.int64]:
    """Twice the signed area of each ring ``verts[offsets[k]:offsets[k + 1]]``.

    Exact in int64: each product is below 2^60, and each sum, which may wrap modulo 2^64
    on the way, ends at twice an area within the 2^30 grid, below 2^61 in magnitude.
    """
    if len(verts) == 0:
        return np.zeros(len(offsets) - 1, dtype=np.int64)
    nxt = np.arange(1, len(verts) + 1)
    lengths = np.diff(offsets)
    ends = offsets[1:][lengths > 0] - 1
    nxt[ends] = offsets[:-1][lengths > 0]
    p, q = points[verts].astype(np.int64), points[verts[nxt]].astype(np.int64)
    with np.errstate(over="ignore"):
        cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
        sums = np.add.reduceat(cross, offsets[:-1][lengths > 0]) if len(ends) else cross[:0]
    out = np.zeros(len(lengths), dtype=np.int64)
    out[lengths > 0] = sums
    return out


def _split_at_repeats(ring: list[int]) -> list[list[int]]:
    """Split a closed walk that passes a vertex twice into simple rings.

    Tracing keeps apart the parts of a feature that meet at a vertex, but a
    hole touching its shell at a vertex comes out as one walk through that
    vertex twice; simple features want a shell and a hole touching there.
    """
    out, stack = [], [ring]
    while stack:
        r = stack.pop()
        first: dict[int, int] = {}
        for j, v in enumerate(r):
            i = first.setdefault(v, j)
            if i != j:
                stack.append(r[i:j])
                stack.append(r[:i] + r[j:])
                break
        else:
            out.append(r)
    return out


def _assign_holes(points, shells, holes):
    """Give each hole to the smallest shell that contains it."""
    if len(shells) <= 1 or not holes:
        return [(s, holes) for s in shells]
    import shapely

    polys = [shapely.Polygon(points[s]) for s in shells]
    areas = [p.area for p in polys]
    out = [(s, []) for s in shells]
    for h in holes:
        probe = shapely.Polygon(points[h]).point_on_surface()
        inside = [k for k, p in enumerate(polys) if p.contains(probe)]
        if not inside:
            raise ValueError("a hole lies in no shell of its feature")
        out[min(inside, key=lambda k: areas[k])][1].append(h)
    return out
