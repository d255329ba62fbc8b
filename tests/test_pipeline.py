"""End to end on every shared map: GIS file -> planar map -> conforming triangulation -> stream
-> decoded map, exactly the planar map's features again, in both profiles."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

from pmcdt.codec import decode, encode
from pmcdt.embed import embed
from pmcdt.pipeline import planar_map_of, resolve_budget, triangulate
from pmcdt.verify import verify

DATA = Path(__file__).resolve().parent / "data"

MAPS = [
    ("real/counties-10m.json", {"layer": "counties"}),
    ("real/states-10m.json", {"layer": "states"}),
    ("real/countries-110m.json", {"layer": "countries"}),
    ("real/countries-50m.json", {"layer": "countries"}),
    ("real/nl-gemeenten.topo.json", {"layer": "gm_features"}),
    ("real/nybb.topojson", {}),
    ("real/sids2/sids2.shp", {}),
    ("real/columbus/columbus.shp", {}),
    ("real/mexicojoin/mexicojoin.shp", {}),
    ("real/virginia/virginia.shp", {}),
    ("synthetic/cadastre.geojson", {}),
    ("synthetic/koch.geojson", {}),
    ("synthetic/nested.geojson", {}),
    ("synthetic/rings.geojson", {}),
    ("synthetic/sloppy-sids2.geojson", {}),
    ("synthetic/voronoi.geojson", {}),
]

# Thin corridors: conforming everything would take millions of Steiner points; with a budget
# the expensive segments travel as explicit constraints (a constrained stream).
BUDGET_MAPS = [
    ("synthetic/comb.geojson", {}),
    ("synthetic/sharp.geojson", {}),
]
BUDGET = 8



@pytest.fixture(scope="module", params=MAPS + BUDGET_MAPS, ids=lambda m: Path(m[0]).stem)
def encoded(request):
    path, opts = request.param
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # collapsed features are reported, not lost silently
        pm = planar_map_of(DATA / path, on_error="warn", **opts)
    cf = triangulate(pm, budget=BUDGET if (path, opts) in BUDGET_MAPS else None)
    if (path, opts) in BUDGET_MAPS:
        assert len(cf.constrained) > 0 and len(cf.points) - len(pm.points) < 5 * len(pm.points)
    tm = embed(pm, cf)
    streams = {p: encode(tm, profile=p) for p in ("compact", "paper")}
    # What `pmcdt.encode` sends by default (budget "auto"): no Steiner point, every
    # segment that is not a Delaunay edge an explicit constraint.
    hybrid = triangulate(pm, budget=resolve_budget("auto", "compact"))
    assert len(hybrid.points) == len(pm.points)
    streams["hybrid"] = encode(embed(pm, hybrid), profile="compact")
    return pm, cf, streams


def test_decoded_features_are_exactly_the_planar_map(encoded):
    pm, _, streams = encoded
    for data in streams.values():
        result = verify(pm, data)
        assert result["ok"], result["problems"][:5]
        assert result["features_equal"] == len(pm.features.ids)


def test_profiles_decode_to_the_same_map(encoded):
    _, _, streams = encoded
    a, b = (decode(streams[p]) for p in ("compact", "paper"))

    def by_coords(d):
        pts = [tuple(p) for p in d.points.tolist()]
        ids = [f["id"] for f in d.features]
        return {tuple(sorted(pts[v] for v in t)): (ids[f] if f >= 0 else None)
                for t, f in zip(d.triangles.tolist(), d.triangle_face.tolist())}

    assert by_coords(a) == by_coords(b)
    # Feature numbering follows first appearance in each profile's node order; ids stay.
    assert {f["id"]: f["properties"] for f in a.features} == \
        {f["id"]: f["properties"] for f in b.features}


def test_feature_polygons_are_valid_and_tile_the_faces(encoded):
    pm, _, streams = encoded
    for profile in ("compact", "hybrid"):
        _check_polygons(decode(streams[profile]))


def _check_polygons(d) -> None:
    pts = d.points
    t = pts[d.triangles]
    twice = ((t[:, 1, 0] - t[:, 0, 0]) * (t[:, 2, 1] - t[:, 0, 1])
             - (t[:, 1, 1] - t[:, 0, 1]) * (t[:, 2, 0] - t[:, 0, 0]))
    assert (twice > 0).all()
    e = d.edges[d.edge_is_map]
    at_steiner = e[d.is_steiner[e[:, 0]] | d.is_steiner[e[:, 1]]]
    wiggle = np.sqrt(2) * np.hypot(*(pts[at_steiner[:, 0]] - pts[at_steiner[:, 1]]).T).sum()
    per_feature = np.bincount(d.triangle_face[d.triangle_face >= 0],
                              weights=twice[d.triangle_face >= 0], minlength=len(d.features))
    for k, polys in enumerate(d.feature_polygons()):
        parts = [shapely.Polygon(pts[s], [pts[h] for h in hs]) for s, hs in polys]
        geom = shapely.MultiPolygon(parts) if len(parts) > 1 else parts[0]
        assert geom.is_valid, (d.features[k]["id"], shapely.is_valid_reason(geom))
        # Straightening removed Steiner points only: each lies within a cell (at most
        # sqrt(2) units) of its segment, so twice the area moves by at most sqrt(2) times
        # the length of the map edges at Steiner points, summed.
        assert abs(2 * geom.area - per_feature[k]) <= wiggle + 1e-6 * per_feature[k]


def test_adjacency_is_kept(encoded):
    pm, _, streams = encoded
    want = {frozenset((pm.features.ids[a], pm.features.ids[b]))
            for a, b in np.asarray(pm.segment_faces).tolist() if a >= 0 and b >= 0}
    for profile in ("compact", "hybrid"):
        assert _adjacent_pairs(decode(streams[profile])) == \
            {frozenset(map(_json_id, p)) for p in want}


def _adjacent_pairs(d) -> set:
    # Two features are adjacent when a map edge has one on each side.
    tri = d.triangles
    face = d.triangle_face
    half = np.stack([tri.reshape(-1), tri[:, [1, 2, 0]].reshape(-1)], axis=1).astype(np.int64)
    hface = np.repeat(face, 3)
    keys = np.minimum(half[:, 0], half[:, 1]) * (1 << 32) + np.maximum(half[:, 0], half[:, 1])
    order = np.argsort(keys, kind="stable")
    k, f = keys[order], hface[order]
    pair = np.flatnonzero(k[1:] == k[:-1])
    ids = [x["id"] for x in d.features]
    got = {frozenset((ids[a], ids[b])) for a, b in zip(f[pair], f[pair + 1])
           if a >= 0 and b >= 0 and a != b}
    return got


def _json_id(v):
    return v.item() if isinstance(v, np.generic) else v


def test_inconsistent_face_sides_are_rejected_not_encoded():
    """A planar map whose segment sides disagree (here: one segment's left and right swapped)
    must not produce a stream: the faces of the triangulation would be ambiguous."""
    import dataclasses

    pm = planar_map_of(DATA / "real/nl-gemeenten.topo.json", layer="gm_features")
    cf = triangulate(pm)
    faces = np.array(pm.segment_faces, copy=True)
    k = int(np.flatnonzero((faces >= 0).all(axis=1))[0])
    faces[k] = faces[k, ::-1]
    bad = dataclasses.replace(pm, segment_faces=faces)
    with pytest.raises(ValueError, match="inconsistent planar map"):
        embed(bad, cf)


def test_pipeline_object_runs_the_same_stages_as_the_functions():
    """`Pipeline.encode` gives the bytes of the stage functions, with its counts and timings;
    `pmcdt.encode` is the same pipeline."""
    import pmcdt
    from pmcdt.pipeline import Pipeline

    pm = planar_map_of(DATA / "real/nybb.topojson")
    for profile, budget in (("compact", "auto"), ("paper", None), ("compact", 2)):
        job = Pipeline(profile=profile, budget=budget)
        res = job.encode(pm)
        cf = triangulate(pm, budget=resolve_budget(budget, profile))
        assert res.data == encode(embed(pm, cf), profile=profile)
        assert res.data == pmcdt.encode(pm, profile=profile, budget=budget)
        assert res.planar_map is pm
        assert res.steiner == len(cf.points) - len(pm.points)
        assert res.constraints == len(cf.constrained)
        assert list(res.seconds) == ["read", "triangulate", "encode"]
        assert all(v >= 0 for v in res.seconds.values())


def test_pipeline_options_are_checked_when_made_and_frozen():
    import dataclasses

    from pmcdt.pipeline import Pipeline

    with pytest.raises(ValueError, match="profile must be one of"):
        Pipeline(profile="tiny")
    with pytest.raises(ValueError, match="budget must be 'auto'"):
        Pipeline(budget="lots")
    job = Pipeline(read_options={"layer": "gm_features"})
    with pytest.raises(dataclasses.FrozenInstanceError):
        job.profile = "paper"
    with pytest.raises(TypeError):
        job.read_options["layer"] = "other"
    pm = job.read(DATA / "real/nl-gemeenten.topo.json")
    with pytest.raises(ValueError, match="read options .*layer.* given with a PlanarMap"):
        job.encode(pm)
