"""The compiled planar-map build equals the former GEOS build (tests/reference_build.py).

Feature by feature (polygons after the overlap rule), and every figure the report takes from
the arrangement (noding method and counts, overlaps with their features and winner, gaps with
their neighbours, slivers), on every map of tests/data and on random sloppy maps.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from reference_build import node_polygons, reference_build
from strategies import examples
from test_planarmap import DATA, MAPS, load

from pmcdt import _core
from pmcdt.io import read_layer
from pmcdt.planarmap import build_from_polygons
from pmcdt.planarmap.arrangement import arrange, face_polygons, rings_of, shape_stats
from pmcdt.planarmap.quantize import choose_grid, to_grid
from pmcdt.planarmap.repair import geos_repair, repair_on_grid, repair_with_rings, winds_any_area


def _rounded(a: float) -> float:
    return round(a, 6)


def compiled(q, rule):
    """What the compiled build makes of quantized polygons, in the reference's terms."""
    arr = arrange(q, rule)
    faces = face_polygons(arr.points, arr.segments, arr.segment_faces, len(arr.face_feature))
    polys = []
    for k in range(len(q)):
        parts = list(faces[arr.face_feature == k])
        polys.append(shapely.union_all(parts) if parts else shapely.Polygon())
    fine_sliver, _ = shape_stats(arr.fine_area, arr.fine_perimeter)
    overlaps = sorted(
        (float(arr.fine_area[f]), tuple(arr.cover_feature[arr.cover_off[f]:arr.cover_off[f + 1]]
                                         .tolist()), int(arr.fine_winner[f]), bool(fine_sliver[f]))
        for f in np.flatnonzero(arr.n_cover > 1))
    sl, _ = shape_stats(arr.face_area, arr.face_perimeter)
    gaps = []
    for f in np.flatnonzero(arr.face_feature == -1):
        nb = set()
        for col, other in ((0, 1), (1, 0)):
            m = arr.segment_faces[:, col] == f
            nb.update(int(x) for x in arr.segment_features[m, other] if x >= 0)
        gaps.append((float(arr.face_area[f]), tuple(sorted(nb)), bool(sl[f])))
    return arr, polys, overlaps, sorted(gaps)


def assert_same_as_reference(q, rule="first"):
    """Noding (method, vertices, segments), every feature's polygon, the overlaps with their
    features and winner and the gaps with their neighbours (areas, slivers): all equal."""
    ref = reference_build(q, rule)
    arr, polys, overlaps, gaps = compiled(q, rule)
    assert arr.method == ref.method
    assert (arr.noded_vertices, arr.noded_segments) == (ref.noded_vertices, ref.noded_segments)
    for k, (got, want) in enumerate(zip(polys, ref.feature_polygons, strict=True)):
        assert (got.is_empty and want.is_empty) or shapely.equals(got, want), (
            k, float(shapely.symmetric_difference(got, want).area))

    def norm(rows):
        return [(_rounded(r[0]), *r[1:]) for r in rows]
    assert norm(overlaps) == norm(ref.overlaps)
    assert norm(gaps) == norm(ref.gaps)


@pytest.mark.parametrize("name", list(MAPS))
def test_compiled_build_equals_reference_on_every_map(name):
    assert_same_as_reference(np.asarray(load(name).features.input_polygons))


def test_counties_snap_rounding_nodes_as_geos_does():
    """counties-10m is the one map of tests/data that needs snap rounding: the noded graph is
    GEOS's, segment for segment."""
    q = np.asarray(load("counties").features.input_polygons)
    pts, segs, method = node_polygons(q)
    xy, off, feat, hole = rings_of(q)
    h = _core.planar_arrangement(xy, off, feat, hole, len(q))
    got_pts, got_segs, _ids = h.noded()
    assert method == "snap rounding" and h.snapped
    assert np.array_equal(got_pts, pts) and np.array_equal(got_segs, segs)


def _ragged_rings(q):
    """The rings as shapely's ragged arrays give them: the reference of `rings_of`."""
    kind, xy, offsets = shapely.to_ragged_array(q)
    if kind == shapely.GeometryType.POLYGON:
        (ring_off, part_off), feat_off = offsets, np.arange(len(q) + 1)
    else:
        ring_off, part_off, feat_off = offsets
    ring_part = np.repeat(np.arange(len(part_off) - 1), np.diff(part_off))
    part_feat = np.repeat(np.arange(len(feat_off) - 1), np.diff(feat_off))
    hole = np.ones(len(ring_off) - 1, dtype=np.uint8)
    hole[part_off[:-1][np.diff(part_off) > 0]] = 0
    return xy.astype(np.int32), ring_off, part_feat[ring_part], hole


@pytest.mark.parametrize("name", ["counties", "nested", "rings", "sids2"])
def test_rings_from_wkb_are_shapelys_ragged_arrays(name):
    q = np.asarray(load(name).features.input_polygons)
    got, want = rings_of(q), _ragged_rings(q)
    assert all(np.array_equal(g, w) for g, w in zip(got, want, strict=True))
    # Big-endian records read alike.
    wkb = shapely.to_wkb(q, byte_order=0)
    off = np.r_[0, np.cumsum([len(w) for w in wkb])].astype(np.int64)
    big = _core.wkb_rings(np.frombuffer(b"".join(wkb), np.uint8), off, 2.0 ** 30)
    assert all(np.array_equal(g, w) for g, w in zip(big, want, strict=True))


@pytest.mark.parametrize("geom, why", [
    (shapely.box(0.5, 0, 2, 2), "feature 1: ring coordinates outside the grid"),
    (shapely.box(-1, 0, 2, 2), "feature 1: ring coordinates outside the grid"),
    (shapely.LineString([(0, 0), (1, 1)]), "feature 1: WKB type 2 is not a 2D Polygon"),
])
def test_rings_from_wkb_name_the_feature_at_fault(geom, why):
    with pytest.raises(ValueError, match=why):
        rings_of(np.array([shapely.box(0, 0, 1, 1), geom], dtype=object))
    wkb = shapely.to_wkb(shapely.box(0, 0, 1, 1))
    with pytest.raises(ValueError, match="feature 0: truncated WKB"):
        _core.wkb_rings(np.frombuffer(wkb[:-3], np.uint8), np.array([0, len(wkb) - 3]), 2.0**30)


def assert_repair_as_geos(g):
    """The compiled repair is valid and equals GEOS's, or differs only within 1.5 cells of the
    input's rings (the two snap roundings may route a border through different hot pixels:
    GEOS drops collapsed bits before rounding, the build keeps their vertices as hot pixels)."""
    got, want = repair_on_grid(g), geos_repair(g)
    assert shapely.is_valid(got) and shapely.get_type_id(got) in (3, 6)
    if got.is_empty and want.is_empty:
        return
    diff = shapely.symmetric_difference(got, want)
    zone = shapely.buffer(shapely.boundary(g), 1.5)
    assert diff.is_empty or shapely.covered_by(diff, zone), float(diff.area)
    assert abs(got.area - want.area) <= shapely.area(zone)


def invalid_on_grid(name):
    """The polygons of a test map that are invalid once rounded onto its grid."""
    path, layer, _on_error, _clean = MAPS[name]
    lay = read_layer(DATA / path, layer)
    g = lay.geometries[np.isin(shapely.get_type_id(lay.geometries), (3, 6))]
    grid = choose_grid(shapely.get_coordinates(g), lay.topo_grid)
    rounded = shapely.transform(to_grid(g, grid, lay.topo_grid is not None), np.rint)
    return rounded[~shapely.is_valid(rounded)]


@pytest.mark.parametrize("name", list(MAPS))
def test_compiled_repair_is_geos_make_valid_on_every_map(name):
    for g in invalid_on_grid(name):
        assert_repair_as_geos(g)


@st.composite
def invalid_polygons(draw):
    """Polygons of random integer rings: self-crossing shells and holes, holes outside or across
    their shell, overlapping or touching parts, rings collapsed to lines."""
    def ring():
        pts = draw(st.lists(st.tuples(st.integers(0, 12), st.integers(0, 12)), min_size=3,
                            max_size=7))
        return pts + [pts[0]]
    parts = []
    for _ in range(draw(st.integers(1, 3))):
        holes = [ring() for _ in range(draw(st.integers(0, 2)))]
        parts.append(shapely.Polygon(ring(), holes))
    return parts[0] if len(parts) == 1 else shapely.MultiPolygon(parts)


@settings(max_examples=examples(200), deadline=None)
@given(invalid_polygons())
def test_compiled_repair_is_geos_make_valid_on_random_polygons(g):
    assert_repair_as_geos(g)


def assert_ring_verdicts_are_each_rings_own(g):
    """The rings the one repair run finds keeping area (exact noding), and those
    `winds_any_area` finds so, are those a repair of each ring alone keeps non-empty."""
    _got, lives = repair_with_rings(g)
    rings = shapely.get_rings(shapely.get_parts(g))
    alone = [not repair_on_grid(shapely.polygons(r)).is_empty for r in rings]
    assert [winds_any_area(shapely.polygons(r)) for r in rings] == alone
    if lives is not None:
        assert lives.tolist() == alone
    return lives is not None


@settings(max_examples=examples(200), deadline=None)
@given(invalid_polygons())
def test_ring_verdicts_of_one_repair_run_are_each_rings_own_on_random_polygons(g):
    assert_ring_verdicts_are_each_rings_own(g)


def test_ring_verdicts_of_one_repair_run_are_each_rings_own_on_every_map():
    known = 0
    for name in MAPS:
        for g in invalid_on_grid(name):
            known += assert_ring_verdicts_are_each_rings_own(g)
    assert known  # exact noding decided some


@pytest.mark.parametrize("rule", ["last", "largest", "smallest"])
def test_compiled_build_equals_reference_under_every_rule(rule):
    assert_same_as_reference(np.asarray(load("sloppy-sids2").features.input_polygons), rule)


@st.composite
def sloppy_maps(draw, slanted: bool):
    """Integer boxes (and with `slanted`, triangles) thrown on a small grid: overlaps, gaps,
    holes, borders touching at vertices and along edges; triangles cross others at non-grid
    points (snap rounding)."""
    n = draw(st.integers(1, 9))
    polys = []
    for _ in range(n):
        x, y = draw(st.integers(0, 40)), draw(st.integers(5, 45))
        w, h = draw(st.integers(1, 25)), draw(st.integers(1, 25))
        if not slanted or draw(st.booleans()):
            p = shapely.box(x, y, x + w, y + h)
        else:
            p = shapely.Polygon([(x, y), (x + w, y + draw(st.integers(-5, 5))), (x, y + h)])
        if draw(st.booleans()) and p.area > 20:  # a hole
            c = shapely.set_precision(p.representative_point(), 1.0)
            p = p.difference(shapely.box(c.x - 1, c.y - 1, c.x + 1, c.y + 1))
        polys.append(shapely.set_precision(p, 1.0))
    polys = [p for p in polys if not p.is_empty and p.area > 0]
    q = np.empty(len(polys), dtype=object)
    q[:] = polys
    return q


@settings(max_examples=examples(60), deadline=None)
@given(sloppy_maps(slanted=False), st.sampled_from(["first", "last", "largest"]))
def test_compiled_build_equals_reference_on_random_sloppy_maps(q, rule):
    if len(q):
        assert_same_as_reference(q, rule)
        build_from_polygons(list(q), overlap_rule=rule, on_error="warn").check()


@settings(max_examples=examples(60), deadline=None)
@given(sloppy_maps(slanted=True), st.sampled_from(["first", "smallest"]))
def test_snap_rounded_random_maps_are_valid_and_differ_from_reference_only_in_the_snap_zone(
        q, rule):
    """GEOS's snap rounding and ours (hot pixels with the JTS convention, then exact
    splitting) agree on the real maps (counties above), but not in every degenerate corner:
    on tiny crossing triangles they may route a border through different grid points.  The
    map stays valid, and every difference lies within 1.5 cells of an input border."""
    if not len(q):
        return
    ref = reference_build(q, rule)
    _arr, polys, _o, _g = compiled(q, rule)
    zone = shapely.buffer(shapely.union_all(shapely.boundary(q)), 1.5)
    for k, (got, want) in enumerate(zip(polys, ref.feature_polygons, strict=True)):
        diff = shapely.symmetric_difference(got, want)
        assert diff.is_empty or shapely.covered_by(diff, zone), (k, float(diff.area))
    build_from_polygons(list(q), overlap_rule=rule, on_error="warn").check()


def test_face_polygons_tile_the_faces_exactly():
    m = build_from_polygons([shapely.box(0, 0, 10, 10).difference(shapely.box(2, 2, 4, 4)),
                             shapely.box(5, 5, 20, 20)])
    m.check()
    faces = m.face_polygons()
    assert shapely.is_valid(faces).all()
    assert np.allclose(shapely.area(faces), m.face_area)
    # The hole of the first feature is a gap face; the overlap went to the first feature.
    assert sorted(m.face_feature.tolist()) == [-1, 0, 1]
    assert m.report.overlaps[0].area == 25.0 and m.report.gaps[0].area == 4.0
