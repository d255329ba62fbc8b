"""The decoded map: triangles with faces, and the original polygons straightened back.

Every feature's boundary is traced on the triangulation (the half-edges with
the feature on their left and something else on their right), Steiner points
are dropped from the rings (each Steiner chain straightens back into its
original segment), counter-clockwise rings become shells and clockwise rings
holes.  All of it is exact integer work on the grid; grid coordinates turn into
CRS coordinates only at the very end.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..geometry import edge_keys, triangle_edges
from ..planarmap.model import Grid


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
        The canonical (constrained) Delaunay triangulation, counter-clockwise.
    triangle_face : (M,) int64
        Feature index of each triangle, -1 outside every feature.
    edges : (E, 2) int32
        Triangulation edges, ``from < to``, sorted.
    edge_is_map : (E,) bool
        Whether each edge lies on a map edge.
    constraints : (C, 2) int64
        Map edges that were sent explicitly.
    features : list of dict
        ``{"id": ..., "properties": {...}}`` per feature index.
    grid : Grid
    profile : str
    """

    points: NDArray[np.int64]
    n_original: int
    triangles: NDArray[np.int32]
    triangle_face: NDArray[np.int64]
    edges: NDArray[np.int32]
    edge_is_map: NDArray[np.bool_]
    constraints: NDArray[np.int64]
    features: list[dict[str, Any]]
    grid: Grid
    profile: str
    _steiner: NDArray[np.bool_] | None = None

    @classmethod
    def from_stream(cls, P, steiner, tri, tri_face, edges, bits, cons, features, grid, profile):
        return cls(P, int((~steiner).sum()), tri, tri_face, edges, bits, cons, features, grid,
                   profile, steiner)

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
                              self.grid, self.profile)
        new = np.empty(len(order), dtype=np.int64)
        new[order] = np.arange(len(order))
        tri = new[self.triangles].astype(np.int32)
        edges = triangle_edges(tri, len(order))
        old_keys = edge_keys(new[self.edges])
        map_keys = old_keys[self.edge_is_map]
        is_map = np.isin(edge_keys(edges), map_keys)
        cons = np.sort(new[self.constraints], axis=1) if len(self.constraints) else self.constraints
        return DecodedMap(self.points[order], self.n_original, tri, self.triangle_face, edges,
                          is_map, cons, self.features, self.grid, self.profile)

    # ------------------------------------------------------------------ polygons
    def feature_rings(self) -> list[list[list[int]]]:
        """Per feature, its boundary rings as lists of original vertex indices.

        Counter-clockwise rings bound the feature from outside, clockwise ones
        are holes.  Steiner points are removed (chains straightened).
        """
        rings: list[list[list[int]]] = [[] for _ in self.features]
        for f, ring in _trace_rings(self.triangles, self.triangle_face, len(self.points)):
            kept = [v for v in ring if not self.is_steiner[v]]
            rings[f].extend(r for r in _split_at_repeats(kept) if len(r) >= 3)
        return rings

    def feature_polygons(self) -> list[list[tuple[list[int], list[list[int]]]]]:
        """Per feature, its polygons as (shell, holes) of original vertex indices."""
        out = []
        for rings in self.feature_rings():
            shells, holes = [], []
            for r in rings:
                (shells if _twice_area(self.points, r) > 0 else holes).append(r)
            out.append(_assign_holes(self.points, shells, holes))
        return out

    def to_geojson(self) -> dict[str, Any]:
        """A GeoJSON FeatureCollection in the grid's CRS coordinates."""
        feats = []
        for info, polys in zip(self.features, self.feature_polygons()):
            coords = [[self._ring_coords(s)] + [self._ring_coords(h) for h in hs]
                      for s, hs in polys]
            geom = ({"type": "Polygon", "coordinates": coords[0]} if len(coords) == 1 else
                    {"type": "MultiPolygon", "coordinates": coords})
            feats.append({"type": "Feature", "id": info.get("id"),
                          "properties": info.get("properties", {}), "geometry": geom})
        return {"type": "FeatureCollection", "features": feats}

    def to_geodataframe(self):
        """A geopandas GeoDataFrame (requires geopandas), with the CRS when known."""
        import geopandas as gpd
        import shapely

        rows = []
        for info, polys in zip(self.features, self.feature_polygons()):
            parts = [shapely.Polygon(self._ring_coords(s), [self._ring_coords(h) for h in hs])
                     for s, hs in polys]
            geom = parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)
            rows.append({"id": info.get("id"), **info.get("properties", {}), "geometry": geom})
        return gpd.GeoDataFrame(rows, geometry="geometry", crs=self.grid.crs)

    def _ring_coords(self, ring: list[int]) -> list[list[float]]:
        xy = self.grid.to_crs_coords(self.points[ring + ring[:1]])
        return xy.tolist()


def _trace_rings(tri: NDArray, face: NDArray, n: int):
    """Yield (feature, ring of vertex indices) for every boundary ring of every feature.

    A boundary half-edge has a feature on its left and another face (or the
    hull) on its right.  From the end vertex of one boundary half-edge the next
    is found by rotating through the feature's triangles around that vertex,
    which keeps rings that touch at a vertex apart.
    """
    tri = np.asarray(tri, dtype=np.int64)
    m = len(tri)
    he_from = tri.reshape(-1)
    he_to = tri[:, [1, 2, 0]].reshape(-1)
    keys = (he_from << 32) | he_to
    order = np.argsort(keys)
    rev = (he_to << 32) | he_from
    pos = np.searchsorted(keys[order], rev)
    pos = np.minimum(pos, len(keys) - 1)
    opp = np.where(keys[order][pos] == rev, order[pos], -1)
    he_face = np.repeat(np.asarray(face, dtype=np.int64), 3)
    boundary = (he_face >= 0) & ((opp < 0) | (he_face[np.maximum(opp, 0)] != he_face))
    nxt = np.arange(3 * m).reshape(-1, 3)[:, [1, 2, 0]].reshape(-1)
    opp_l, nxt_l, bnd = opp.tolist(), nxt.tolist(), boundary.tolist()
    succ = {}
    for h in np.flatnonzero(boundary).tolist():
        e = nxt_l[h]
        while not bnd[e]:
            e = nxt_l[opp_l[e]]
        succ[h] = e
    seen = set()
    from_l = he_from.tolist()
    for h in succ:
        if h in seen:
            continue
        ring = []
        e = h
        while e not in seen:
            seen.add(e)
            ring.append(from_l[e])
            e = succ[e]
        yield int(he_face[h]), ring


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


def _twice_area(points: NDArray, ring: list[int]) -> int:
    p = points[ring].astype(object)
    q = np.roll(p, -1, axis=0)
    return int((p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]).sum())


def _assign_holes(points, shells, holes):
    """Give each hole to the smallest shell that contains it."""
    if len(shells) <= 1:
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
