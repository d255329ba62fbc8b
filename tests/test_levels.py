"""Multi-scale levels: every level a valid planar map within its tolerance of the exact one."""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples
from test_planarmap import MAPS, load

from pmcdt.levels import (
    build_levels,
    check_level,
    default_tolerances,
    exact_faces,
    far_vertices,
    hausdorff_errors,
)
from pmcdt.levels.chains import find_chains
from pmcdt.levels.hierarchy import Level
from pmcdt.levels.simplify import simplify_chains
from pmcdt.planarmap import build_from_polygons


def assert_hierarchy(pm, levels, hausdorff=True):
    """Every level valid, within its tolerance, nested in the next, the exact map last."""
    assert levels[-1].map is pm and levels[-1].tolerance == 0
    tol = [lv.tolerance for lv in levels]
    assert tol == sorted(tol, reverse=True)
    faces = exact_faces(pm) if hausdorff else None
    for lv in levels:
        check_level(lv, pm, faces, hausdorff=hausdorff)
    for coarse, fine in zip(levels, levels[1:], strict=False):
        kc = coarse.map.points[:, 0] * (1 << 31) + coarse.map.points[:, 1]
        kf = fine.map.points[:, 0] * (1 << 31) + fine.map.points[:, 1]
        assert np.isin(kc, kf).all(), "a coarse vertex is not a vertex of the finer level"
        assert np.isin(coarse.feature_index, fine.feature_index).all()


_LEVELS: dict[str, list] = {}


def default_levels(name: str) -> list:
    """The default hierarchy of a shared map, built once per session."""
    if name not in _LEVELS:
        _LEVELS[name] = build_levels(load(name))
    return _LEVELS[name]


@pytest.mark.parametrize("name", list(MAPS))
def test_every_level_of_every_map_is_valid_and_within_its_tolerance(name):
    pm = load(name)
    levels = default_levels(name)
    assert len(levels) == len(default_tolerances(pm)) + 1
    # shapely's Hausdorff distance is quadratic in a feature's vertices: the R-tree check only.
    assert_hierarchy(pm, levels, hausdorff=len(pm.points) < 5000)
    sizes = [len(lv.map.points) for lv in levels]
    assert sizes == sorted(sizes)


def test_counties_coarsest_level_is_a_first_picture_under_10_kb():
    from pmcdt.codec.progressive import level_info
    from pmcdt.levels.stream import encode_progressive

    pm = load("counties")
    levels = default_levels("counties")
    coarse = levels[0]
    assert coarse.tolerance > 64
    assert len(coarse.map.points) < 0.15 * len(pm.points)
    # Counties under a pixel of the thumbnail merge; most stay.
    assert 0.4 * pm.n_features < coarse.map.n_features < 0.9 * pm.n_features
    assert level_info(encode_progressive(pm, hierarchy=levels))[0]["bytes"] < 10_000


# --------------------------------------------------------------- random maps
@st.composite
def raster_maps(draw):
    """Partitions of a random raster of labels: staircases, collinear runs, enclaves, islands."""
    seed = draw(st.integers(0, 2**32 - 1))
    w, h = draw(st.integers(3, 14)), draw(st.integers(3, 14))
    k = draw(st.integers(2, 6))
    rng = np.random.default_rng(seed)
    sites = rng.random((k + 2, 2)) * (w, h)
    lab = rng.integers(0, k, k + 2)
    yy, xx = np.mgrid[0:h, 0:w] + 0.5
    d = np.hypot(xx[..., None] - sites[:, 0], yy[..., None] - sites[:, 1])
    labels = lab[np.argmin(d, axis=-1)]
    noise = rng.random((h, w)) < draw(st.sampled_from([0.0, 0.05, 0.2]))
    labels = np.where(noise, rng.integers(-1, k, (h, w)), labels)  # -1: a gap
    s = draw(st.sampled_from([1, 3, 1000]))
    polys, ids = [], []
    for f in range(k):
        cells = [shapely.box(x * s, y * s, (x + 1) * s, (y + 1) * s)
                 for y, x in zip(*np.nonzero(labels == f), strict=True)]
        if cells:
            polys.append(shapely.union_all(cells))
            ids.append(f"f{f}")
    if not polys:
        polys, ids = [shapely.box(0, 0, s, s)], ["f0"]
    tolerances = sorted({s * draw(st.sampled_from([0.5, 1, 2, 5, 40])) for _ in range(3)},
                        reverse=True)
    return build_from_polygons(polys, ids=ids), tolerances


@settings(max_examples=examples(60), deadline=None)
@given(raster_maps())
def test_random_maps_every_level_valid_and_within_tolerance(case):
    pm, tolerances = case
    pm.check()
    assert_hierarchy(pm, build_levels(pm, tolerances=tolerances))


@st.composite
def wiggly_maps(draw):
    """Voronoi cells whose borders are noisy polylines (the same for both neighbours)."""
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    n = draw(st.integers(2, 12))
    box = shapely.box(0, 0, 10000, 10000)
    sites = shapely.MultiPoint(rng.random((n, 2)) * 10000)
    cells = [shapely.intersection(c, box) for c in
             shapely.get_parts(shapely.voronoi_polygons(sites, extend_to=box))]
    edges = shapely.union_all([c.boundary for c in cells])
    amp = draw(st.sampled_from([5, 60, 400]))
    dense = shapely.segmentize(edges, 150)
    xy = shapely.get_coordinates(dense)
    on_box = (np.isclose(xy, 0) | np.isclose(xy, 10000)).any(axis=1)
    xy = np.where(on_box[:, None], xy, xy + rng.normal(0, amp, xy.shape))
    noisy = shapely.set_coordinates(dense, np.rint(xy))
    faces = [f for f in shapely.get_parts(shapely.polygonize(
        shapely.get_parts(shapely.union_all(shapely.get_parts(noisy))))) if f.area > 0]
    return build_from_polygons(faces), [800.0, 200.0, 50.0, 10.0, 2.0]


@settings(max_examples=examples(25), deadline=None)
@given(wiggly_maps())
def test_wiggly_borders_simplify_once_for_both_sides(case):
    pm, tolerances = case
    levels = build_levels(pm, tolerances=tolerances)
    assert_hierarchy(pm, levels)
    # Shared borders are simplified once: the features' level shapes tile without
    # overlaps (the coarse features' areas sum to the exact total area).
    for lv in levels:
        area = shapely.area(lv.map.feature_polygons()).sum()
        total = shapely.area(shapely.union_all(lv.map.feature_polygons()))
        assert abs(area - total) <= 1e-6 * total


# ------------------------------------------------------- regression fixtures
def _notch_map(hole):
    """A square with a bump v = (50, 110) on top; `hole`: a feature inside the bump's triangle."""
    outer = shapely.Polygon([(0, 0), (100, 0), (100, 100), (50, 110), (0, 100)])
    if hole is None:
        return build_from_polygons([outer], ids=["square"])
    return build_from_polygons([outer.difference(hole), hole], ids=["square", "hole"])


def _vertex(pm, xy) -> int:
    """The index of the vertex at CRS coordinates xy, -1 when absent."""
    hit = np.flatnonzero((pm.points == pm.grid.from_crs_coords([xy])[0]).all(axis=1))
    return int(hit[0]) if len(hit) else -1


def _has_vertex(pm, xy) -> bool:
    return _vertex(pm, xy) >= 0


@pytest.mark.parametrize("hole", [shapely.box(10, 50, 60, 101),   # corner strictly inside
                                  shapely.box(10, 50, 60, 100)])  # corner on the new segment
def test_removal_that_would_swallow_a_vertex_is_refused(hole):
    pm = _notch_map(hole)
    coarse = build_levels(pm, tolerances=[20.0])[0]
    assert _has_vertex(coarse.map, (50, 110))
    assert_hierarchy(pm, build_levels(pm, tolerances=[20.0]))
    # Without the hole the same bump goes: the rule, not the tolerance, kept it.
    assert not _has_vertex(build_levels(_notch_map(None), tolerances=[20.0])[0].map, (50, 110))


def test_check_level_rejects_a_level_that_swallowed_a_vertex():
    pm = _notch_map(shapely.box(10, 50, 60, 101))
    level = build_levels(pm, tolerances=[20.0])[0]
    m = level.map
    v, left, right = _vertex(m, (50, 110)), _vertex(m, (0, 100)), _vertex(m, (100, 100))
    assert min(v, left, right) >= 0
    at = np.flatnonzero((m.segments == v).any(axis=1))
    first = np.flatnonzero((m.segments == (left, v)).all(axis=1))[0]  # walks left to right
    keep = np.setdiff1d(np.arange(len(m.segments)), at)
    m.segments = np.vstack([m.segments[keep], [[left, right]]])
    m.segment_faces = np.vstack([m.segment_faces[keep], m.segment_faces[[first]]])
    m.segment_face_ids = np.vstack([m.segment_face_ids[keep], m.segment_face_ids[[first]]])
    order = np.lexsort((m.segments[:, 1], m.segments[:, 0]))
    m.segments, m.segment_faces = m.segments[order], m.segment_faces[order]
    m.segment_face_ids = m.segment_face_ids[order]
    keep_pts = np.ones(len(m.points), dtype=bool)
    keep_pts[v] = False
    m.points = m.points[keep_pts]
    m.segments = m.segments - (m.segments > v)
    with pytest.raises(ValueError, match="tolerance 20: invalid planar map"):
        check_level(level, pm)


def test_two_chains_between_the_same_junctions_never_collapse_onto_one_segment():
    # A lens between A (above) and B (below); both of its sides bulge by 10 cells.
    lens = shapely.Polygon([(0, 0), (50, -10), (100, 0), (50, 10)])
    a = shapely.box(-50, 0, 150, 50).difference(lens)
    b = shapely.box(-50, -50, 150, 0).difference(lens)
    pm = build_from_polygons([a, b, lens], ids=["A", "B", "lens"])
    coarse = build_levels(pm, tolerances=[15.0])[0]
    assert "lens" in list(coarse.map.features.ids)
    assert _has_vertex(coarse.map, (50, 10)) != _has_vertex(coarse.map, (50, -10))
    assert_hierarchy(pm, build_levels(pm, tolerances=[15.0]))


def test_a_closed_loop_keeps_three_nodes():
    # With no tolerance limit and nothing inside, a convex loop goes down to a triangle, never
    # further (two nodes would make the same segment twice).
    circle = shapely.set_precision(shapely.Point(500, 500).buffer(400, quad_segs=32), 1)
    pm = build_from_polygons([circle])
    chains = find_chains(len(pm.points), pm.segments)
    assert chains.loop.tolist() == [True]
    alive, slots = simplify_chains(pm.points, chains, np.ones(len(pm.points), dtype=bool), 1e9)
    assert alive.sum() == 3 and slots.sum() == 4  # the anchor at both ends of the loop
    assert alive[chains.seq[0]]


def test_merges_keep_ids_and_come_back_at_finer_levels():
    big = shapely.box(0, 0, 1000, 1000)
    other = shapely.box(1000, 0, 2000, 1000)
    tiny = shapely.box(990, 500, 1003, 504)  # mostly inside `big`: most boundary shared with it
    pm = build_from_polygons([big.difference(tiny), other.difference(tiny), tiny],
                             ids=["big", "other", "tiny"])
    levels = build_levels(pm, tolerances=[50.0, 5.0])
    assert_hierarchy(pm, levels)
    coarse, mid, exact = levels
    assert list(coarse.map.features.ids) == ["big", "other"]
    assert list(mid.map.features.ids) == list(exact.map.features.ids) == ["big", "other", "tiny"]
    t = pm.features.index_of("tiny")
    assert coarse.shown_as(pm, t) == pm.features.index_of("big")
    assert mid.shown_as(pm, t) == t
    # The coarse map has no sign of the tiny feature: no vertex of it is left.
    assert not _has_vertex(coarse.map, (1003, 500))


def test_find_chains_splits_at_junctions_and_anchors_loops():
    # A theta: two junctions (0 and 3) joined by three chains, and a separate triangle loop.
    seg = np.array([[0, 1], [1, 3], [0, 2], [2, 3], [0, 3], [4, 5], [5, 6], [4, 6]])
    c = find_chains(7, seg, anchor_ok=np.array([1, 1, 1, 1, 0, 1, 1], dtype=bool))
    runs = [c.seq[c.offsets[k]:c.offsets[k + 1]].tolist() for k in range(len(c))]
    assert runs == [[0, 1, 3], [0, 2, 3], [0, 3], [5, 4, 6, 5]]
    assert c.loop.tolist() == [False, False, False, True]
    for k, run in enumerate(runs):
        s = seg[c.first_segment[k]]
        assert sorted(s.tolist()) == sorted(run[:2])
        assert bool(c.forward[k]) == (s[0] == run[0])


def test_bad_tolerances_are_named():
    pm = _notch_map(None)
    with pytest.raises(ValueError, match="decrease strictly"):
        build_levels(pm, tolerances=[1.0, 2.0])
    with pytest.raises(ValueError, match="positive numbers"):
        build_levels(pm, tolerances=[float("nan")])
    with pytest.raises(ValueError, match="at least 1"):
        build_levels(pm, levels=0)
    with pytest.raises(ValueError, match="not both"):
        build_levels(pm, tolerances=[2.0], levels=3)
    assert len(build_levels(pm, levels=1)) == 1


def test_level_is_a_dataclass_of_the_exact_map():
    pm = _notch_map(None)
    lv = build_levels(pm, levels=1)[0]
    assert isinstance(lv, Level) and lv.map is pm and lv.tolerance == 0.0


def test_check_level_rejects_a_level_farther_than_its_tolerance():
    pm = _notch_map(None)
    lv = build_levels(pm, tolerances=[20.0])[0]
    assert not _has_vertex(lv.map, (50, 110))  # 10 cells off: fine at 20, not at 5
    claimed = Level(5.0, lv.map, lv.feature_index, lv.face_shown_as)
    fv, ff = far_vertices(claimed, pm)
    assert pm.points[fv].tolist() == [pm.grid.from_crs_coords([(50, 110)])[0].tolist()]
    assert pm.features.ids[ff].tolist() == ["square"]
    with pytest.raises(ValueError, match="feature 'square' is farther than the tolerance"):
        check_level(claimed, pm)
    assert hausdorff_errors(claimed, pm).tolist() == [10.0]  # shapely agrees
