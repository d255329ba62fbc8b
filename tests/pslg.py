"""Test helpers: turn the maps of ``tests/data`` into noded segment graphs.

A planar map is read as its linework (TopoJSON arcs delta-decoded on their own
quantized grid, shapefile / GeoJSON polygon boundaries scaled onto an integer
grid), noded on the grid with GEOS (``shapely.union_all(..., grid_size=1)``)
and split into unique segments between unique points: the input of
``pmcdt.conforming_delaunay``.
"""

from __future__ import annotations

import json
from functools import cache
from pathlib import Path

import numpy as np

DATA = Path(__file__).resolve().parent / "data"

#: TopoJSON files of ``data/real`` and the object read from each.
TOPOJSON = {
    "counties-10m.json": "counties",
    "states-10m.json": "states",
    "countries-50m.json": "countries",
    "countries-110m.json": "countries",
    "nl-gemeenten.topo.json": "gm_features",
    "nybb.topojson": "data",
}
SHAPEFILES = ["sids2", "columbus", "mexicojoin", "virginia"]
SYNTHETIC = ["cadastre", "comb", "koch", "nested", "rings", "sharp", "sloppy-sids2", "voronoi"]

#: Cells along the larger side of the bounding box for float-coordinate maps.
FLOAT_GRID = 1 << 22


def _arc_ids(geometry: dict, out: set[int]) -> None:
    arcs = geometry.get("arcs")
    if geometry.get("type") == "GeometryCollection":
        for g in geometry["geometries"]:
            _arc_ids(g, out)
        return

    def walk(a):
        if isinstance(a, int):
            out.add(a if a >= 0 else ~a)
        else:
            for x in a:
                walk(x)

    if arcs is not None:
        walk(arcs)


def topojson_lines(path: Path, obj: str) -> list[np.ndarray]:
    """The arcs of one TopoJSON object as integer polylines (delta-decoded).

    Unquantized files (no ``transform``) are scaled onto a grid of
    `FLOAT_GRID` cells.
    """
    doc = json.loads(path.read_text())
    ids: set[int] = set()
    _arc_ids(doc["objects"][obj], ids)
    arcs = [np.asarray(doc["arcs"][i], dtype=np.float64)[:, :2] for i in sorted(ids)]
    if "transform" in doc:
        return [np.cumsum(a.astype(np.int64), axis=0) for a in arcs]
    return _to_grid(arcs)


def _to_grid(lines: list[np.ndarray]) -> list[np.ndarray]:
    allc = np.concatenate(lines)
    lo = allc.min(axis=0)
    scale = (FLOAT_GRID - 1) / max(float((allc.max(axis=0) - lo).max()), 1e-300)
    return [np.rint((a - lo) * scale).astype(np.int64) for a in lines]


def polygon_lines(geoms) -> list[np.ndarray]:
    """Boundary rings of shapely (multi)polygons; on the integer grid as they are
    when every coordinate is an integer, else scaled onto `FLOAT_GRID` cells."""
    import shapely

    rings = []
    for g in shapely.get_parts(np.asarray(geoms)):
        b = shapely.boundary(g)
        for part in shapely.get_parts(b):
            rings.append(shapely.get_coordinates(part))
    if all(np.array_equal(r, np.rint(r)) and r.min() >= 0 for r in rings):
        return [r.astype(np.int64) for r in rings]
    return _to_grid(rings)


def noded_graph(lines: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """Node integer polylines on the grid: ``(points (N, 2) int64, segments (S, 2))``."""
    import shapely

    geoms = [shapely.linestrings(ln) for ln in lines if len(ln) >= 2]
    noded = shapely.union_all(geoms, grid_size=1)
    return graph_of_lines(shapely.get_parts(noded))


def graph_of_lines(parts) -> tuple[np.ndarray, np.ndarray]:
    """Unique points and unique non-degenerate segments of shapely linestrings."""
    import shapely

    coords, index = shapely.get_coordinates(parts, return_index=True)
    coords = np.rint(coords).astype(np.int64)
    same = index[1:] == index[:-1]
    a = np.flatnonzero(same)
    pts, inv = np.unique(coords, axis=0, return_inverse=True)
    inv = inv.reshape(-1)
    seg = np.stack([inv[a], inv[a + 1]], axis=1)
    seg = seg[seg[:, 0] != seg[:, 1]]
    seg = np.unique(np.sort(seg, axis=1), axis=0)
    return pts, seg


def read_geometries(path: Path):
    """Polygons of a shapefile (pyogrio) or GeoJSON file (json)."""
    import shapely

    if path.suffix == ".shp":
        import pyogrio.raw

        _, _, wkb, _ = pyogrio.raw.read(path)
        return shapely.from_wkb(wkb)
    doc = json.loads(path.read_text())
    return np.asarray([shapely.geometry.shape(f["geometry"]) for f in doc["features"]])


@cache
def map_graph(name: str) -> tuple[np.ndarray, np.ndarray]:
    """The noded segment graph of a map of ``data`` by short name
    (``counties-10m.json``, ``sids2``, ``synthetic/comb``...)."""
    if name in TOPOJSON:
        return noded_graph(topojson_lines(DATA / "real" / name, TOPOJSON[name]))
    if name in SHAPEFILES:
        return noded_graph(polygon_lines(read_geometries(DATA / "real" / name / f"{name}.shp")))
    if name.startswith("synthetic/"):
        path = DATA / "synthetic" / (name.split("/", 1)[1] + ".geojson")
        return noded_graph(polygon_lines(read_geometries(path)))
    raise KeyError(name)


REAL_MAPS = list(TOPOJSON) + SHAPEFILES
SYNTHETIC_MAPS = [f"synthetic/{n}" for n in SYNTHETIC]
