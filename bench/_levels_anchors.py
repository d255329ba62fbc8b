"""Anchors of bench/levels.py: shapely.coverage_simplify as TopoJSON, and an MVT tile pyramid.

Both on the map's own grid (coordinates in grid cells), so that tolerances mean the same as a
level's. Gaps and overlaps are counted between the exact map's neighbours (features that share a
segment): an *overlap* is a pair whose simplified shapes share more than half a cell of area; a
*gap* a hole of more than half a cell in the union of the simplified shapes that overlaps no
hole of the exact union (a sliver between neighbours, not a lake whose shore moved).
"""

from __future__ import annotations

import numpy as np
import shapely
from _sizes_formats import compressed_sizes, minified_json, topology_from_map

#: MVT tile extent (coordinates per tile side) and the zooms of the pyramid.
MVT_EXTENT = 4096
ZOOMS = range(9)
#: Area (grid cells squared) below which an overlap or gap piece is rounding, not a defect.
MIN_AREA = 0.5


def neighbour_pairs(pm) -> np.ndarray:
    """Distinct (f, g), f < g, of features that share a segment of the exact map."""
    sf = pm.segment_faces.astype(np.int64)
    sf = sf[(sf[:, 0] >= 0) & (sf[:, 1] >= 0)]
    return np.unique(np.sort(sf, axis=1), axis=0)


def holes_of(union) -> np.ndarray:
    """The holes of a (multi)polygon as polygons."""
    rings = [r for p in shapely.get_parts(union) for r in p.interiors]
    return shapely.polygons(rings) if rings else np.empty(0, dtype=object)


def gaps_overlaps(exact_union, shapes: np.ndarray, pairs: np.ndarray) -> tuple[int, int]:
    """(gaps, overlaps) of simplified feature shapes against the exact coverage."""
    a, b = shapes[pairs[:, 0]], shapes[pairs[:, 1]]
    ok = ~(shapely.is_empty(a) | shapely.is_empty(b))
    inter = shapely.area(shapely.intersection(a[ok], b[ok]))
    overlaps = int((inter > MIN_AREA).sum())
    holes = holes_of(shapely.union_all(shapes[~shapely.is_empty(shapes)]))
    holes = holes[shapely.area(holes) > MIN_AREA]
    lakes = shapely.union_all(holes_of(exact_union))
    shared = shapely.area(shapely.intersection(holes, lakes)) if len(holes) else np.empty(0)
    return int((shared <= MIN_AREA).sum()), overlaps


def coverage_anchor(polys: np.ndarray, tolerance: float, exact_union, pairs) -> dict:
    """coverage_simplify at `tolerance`: vertices, TopoJSON + brotli bytes, gaps, overlaps."""
    from pmcdt.planarmap import build_from_polygons

    out = shapely.coverage_simplify(polys, tolerance) if tolerance > 0 else polys
    keep = ~shapely.is_empty(out)
    gaps, overlaps = gaps_overlaps(exact_union, out, pairs)
    try:  # its vertices are input vertices: integers on the grid
        pm = build_from_polygons(list(shapely.set_precision(out[keep], 1.0)))
        topo, _ = topology_from_map(pm, pm.feature_polygons())
        brotli = compressed_sizes(minified_json(topo))[2]
    except ValueError:
        brotli = None
    return {"vertices": len(np.unique(shapely.get_coordinates(out), axis=0)), "brotli": brotli,
            "gaps": gaps, "overlaps": overlaps}


def mvt_pyramid(polys: np.ndarray, exact_union, pairs, view_px: int = 1024) -> list[dict]:
    """Per zoom: tiles, bytes of all tiles, bytes of a fixed view's tiles, gaps, overlaps.

    Zoom z cuts the map's square extent into 2^z x 2^z tiles; every feature is simplified on
    its own by one tile pixel (``shapely.simplify``, as tile builders do), clipped to each tile
    and encoded with `mapbox_vector_tile` (extent 4096, raw protobuf, not gzipped). The view
    is `view_px` pixels (256 per tile) around the map's centre at that zoom.
    """
    import mapbox_vector_tile

    x0, y0, x1, y1 = shapely.total_bounds(polys)
    side = max(x1 - x0, y1 - y0)
    # The view: around the median of the features' points (where the data is, not the box's
    # middle, which may be sea).
    cx, cy = np.median(shapely.get_coordinates(shapely.point_on_surface(polys)), axis=0)
    out = []
    for z in ZOOMS:
        size = side / 2**z
        simple = shapely.simplify(polys, size / MVT_EXTENT)
        tree = shapely.STRtree(simple)
        n = 2**z
        half = view_px / 256 / 2 * size
        total = view = tiles = 0
        for i in range(n):
            for j in range(n):
                bx0, by0 = x0 + i * size, y0 + j * size
                box = (bx0, by0, bx0 + size, by0 + size)
                hit = tree.query(shapely.box(*box))
                if not len(hit):
                    continue
                clipped = shapely.clip_by_rect(simple[hit], *box)
                feats = [{"geometry": g, "properties": {}} for g in clipped
                         if not g.is_empty and g.area > 0]
                if not feats:
                    continue
                data = mapbox_vector_tile.encode([{"name": "features", "features": feats}],
                                                 quantize_bounds=box, extents=MVT_EXTENT)
                tiles += 1
                total += len(data)
                if bx0 < cx + half and bx0 + size > cx - half and by0 < cy + half and \
                        by0 + size > cy - half:
                    view += len(data)
        gaps, overlaps = gaps_overlaps(exact_union, simple, pairs)
        out.append({"zoom": z, "tolerance": size / MVT_EXTENT, "tiles": tiles, "bytes": total,
                    "view": view, "gaps": gaps, "overlaps": overlaps})
    return out
