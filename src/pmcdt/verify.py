"""Check that a stream decodes to exactly the planar map of a GIS file."""

from __future__ import annotations

from typing import Any

from .codec import decode
from .pipeline import planar_map_of


def verify(source: Any, data: bytes, **read_options: Any) -> dict[str, Any]:
    """Compare the decoded features with the planar map read from `source`.

    Each decoded feature must have the same id and attributes and, in grid
    coordinates, be topologically equal to the feature's polygon after the
    overlap rule.  Returns a JSON-ready dict: ``ok``, ``features``,
    ``features_equal`` and a list of ``problems``.
    """
    import shapely

    from .codec.attributes import column_types, json_property, json_value

    pm = planar_map_of(source, **read_options)
    dm = decode(data)
    want_geoms = pm.feature_polygons()
    types = column_types(pm.features.columns)
    want = {json_value(fid): (want_geoms[k], {c: json_property(pm.features.columns[c][k],
                                                               types.get(c))
                                              for c in pm.features.columns})
            for k, fid in enumerate(pm.features.ids)}
    problems: list[str] = []
    equal = 0
    got_ids = set()
    for info, polys in zip(dm.features, dm.feature_polygons()):
        fid = info.get("id")
        got_ids.add(fid)
        if fid not in want:
            problems.append(f"feature {fid!r} is not in the source")
            continue
        geom_want, props_want = want[fid]
        parts = [shapely.Polygon(dm.points[s], [dm.points[h] for h in hs]) for s, hs in polys]
        geom = shapely.union_all(parts) if parts else shapely.Polygon()
        ok_geom = shapely.equals(geom, geom_want) or (geom.is_empty and geom_want.is_empty)
        ok_props = info.get("properties", {}) == props_want
        if not ok_geom:
            diff = shapely.symmetric_difference(geom, geom_want).area
            problems.append(f"feature {fid!r}: geometry differs (symmetric difference "
                            f"{diff:g} cells)")
        if not ok_props:
            problems.append(f"feature {fid!r}: attributes differ")
        equal += ok_geom and ok_props
    for fid in set(want) - got_ids:
        problems.append(f"feature {fid!r} is missing from the stream")
    return {"ok": not problems, "features": len(want), "features_equal": int(equal),
            "problems": problems}
