"""pmcdt.read on every map of tests/data: exact planar maps that keep the input."""

from __future__ import annotations

import json
import warnings
from pathlib import Path

import numpy as np
import pytest
import shapely

import pmcdt

DATA = Path(__file__).resolve().parent / "data"

# (path, layer, on_error, clean): clean maps have shared borders that coincide.
MAPS = {
    "counties": ("real/counties-10m.json", "counties", "warn", False),
    "states": ("real/states-10m.json", "states", "raise", False),
    "countries-110m": ("real/countries-110m.json", "countries", "raise", False),
    "countries-50m": ("real/countries-50m.json", "countries", "raise", False),
    "nl-gemeenten": ("real/nl-gemeenten.topo.json", "gm_features", "raise", False),
    "nybb": ("real/nybb.topojson", None, "raise", True),
    "sids2": ("real/sids2/sids2.shp", None, "raise", True),
    "columbus": ("real/columbus/columbus.shp", None, "raise", True),
    "mexicojoin": ("real/mexicojoin/mexicojoin.shp", None, "raise", True),
    "virginia": ("real/virginia/virginia.shp", None, "raise", True),
    **{n: (f"synthetic/{n}.geojson", None, "raise", n != "sloppy-sids2") for n in
       ("cadastre", "comb", "koch", "nested", "rings", "sharp", "sloppy-sids2", "voronoi")},
}

_CACHE: dict[str, pmcdt.PlanarMap] = {}


def load(name: str) -> pmcdt.PlanarMap:
    """Each map read once per session (counties and countries-50m are the big ones)."""
    if name not in _CACHE:
        path, layer, on_error, _ = MAPS[name]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _CACHE[name] = pmcdt.read(DATA / path, layer=layer, on_error=on_error)
    return _CACHE[name]


@pytest.mark.parametrize("name", list(MAPS))
def test_map_is_exact_and_valid(name):
    m = load(name)
    m.check()
    assert len(m.points) > 0 and len(m.segments) >= len(m.points) - 1
    assert m.points.dtype == np.int64 and ((m.points >= 0) & (m.points < 2**30)).all()
    assert len(m.features.ids) == len(set(m.features.ids)) == m.n_features
    # Every attribute column kept, one value per kept feature.
    for v in m.features.columns.values():
        assert len(v) == m.n_features


def _expected_first_rule(q: np.ndarray) -> np.ndarray:
    """Quantized input polygons minus every earlier overlapping feature (rule 'first')."""
    tree = shapely.STRtree(q)
    out = q.copy()
    a, b = tree.query(q, predicate="intersects")
    for k in range(len(q)):
        earlier = b[(a == k) & (b < k)]
        if len(earlier):
            out[k] = shapely.difference(q[k], shapely.union_all(q[earlier]))
    return out


@pytest.mark.parametrize("name", [n for n in MAPS if n not in ("counties", "countries-50m")])
def test_feature_polygons_equal_quantized_input_after_rule(name):
    m = load(name)
    got = m.feature_polygons()
    want = _expected_first_rule(np.asarray(m.features.input_polygons))
    sym = shapely.area(shapely.symmetric_difference(got, want))
    clean = MAPS[name][3]
    if clean:
        # Clean maps: exactly the input, nothing moved (areas of integer polygons).
        assert sym.max() == 0.0, (name, float(sym.max()))
    else:
        # Snap rounding moves an edge by at most half a cell diagonal (where
        # it passes near another vertex or a crossing): every difference is a
        # strip that an erosion by 0.72 cells removes.
        diff = shapely.symmetric_difference(got, want)
        eroded = shapely.buffer(diff[sym > 0], -0.72)
        assert shapely.is_empty(eroded).all(), (name, float(sym.sum()))
    # Feature polygons of the map never overlap one another.
    tree = shapely.STRtree(got)
    a, b = tree.query(got, predicate="intersects")
    keep = a < b
    inter = shapely.area(shapely.intersection(got[a[keep]], got[b[keep]]))
    assert inter.max(initial=0.0) == 0.0


@pytest.mark.parametrize("name", ["counties", "countries-50m"])
def test_big_maps_keep_their_area(name):
    m = load(name)
    got = shapely.area(m.feature_polygons())
    inp = shapely.area(np.asarray(m.features.input_polygons))
    # Features only lose area to overlaps, so never gain more than snap rounding moves.
    assert (got <= inp + 2.0 * len(m.points)).all()
    assert np.isclose(got.sum() + m.report.overlap_area / m.grid.cell_area, inp.sum(),
                      rtol=1e-3)


def _input_adjacency(q: np.ndarray) -> set[tuple[int, int]]:
    tree = shapely.STRtree(q)
    a, b = tree.query(q, predicate="intersects")
    keep = a < b
    a, b = a[keep], b[keep]
    shared = shapely.length(shapely.intersection(shapely.boundary(q[a]), shapely.boundary(q[b])))
    return {(int(i), int(j)) for i, j, s in zip(a, b, shared, strict=True) if s > 0}


@pytest.mark.parametrize("name", [n for n in MAPS if MAPS[n][3]] + ["nl-gemeenten", "states"])
def test_adjacency_kept(name):
    m = load(name)
    want = _input_adjacency(np.asarray(m.features.input_polygons))
    sf = np.sort(m.segment_faces, axis=1)
    got = {(int(i), int(j)) for i, j in sf[sf[:, 0] >= 0]}
    assert want, name
    if MAPS[name][3]:
        assert want <= got, sorted(want - got)[:5]
    else:
        # A shared border can vanish only inside an overlap given to a third feature.
        assert len(want - got) <= 0.01 * len(want), sorted(want - got)[:5]


def test_grid_choices():
    assert load("counties").grid.method == "topojson" and load("counties").grid.lossless
    topo = json.loads((DATA / "real/counties-10m.json").read_text())
    assert load("counties").grid.scale == tuple(topo["transform"]["scale"])
    assert load("counties").grid.origin == tuple(topo["transform"]["translate"])
    assert load("cadastre").grid.method == "integer" and load("cadastre").grid.scale == (1, 1)
    # float32 shapefiles sit on a binary step: read losslessly.
    assert load("sids2").grid.method == "binary" and load("sids2").grid.lossless
    assert load("sloppy-sids2").grid.method == "finest"
    assert not load("sloppy-sids2").grid.lossless
    assert load("virginia").grid.crs == "EPSG:4326"
    assert load("cadastre").grid.crs is None  # integer plane, not lon/lat
    # Grid points reproduce the input coordinates when lossless.
    g = load("nybb").grid
    assert g.method == "finest" and g.max_error <= g.scale[0] / 2


def test_counties_known_defects():
    m = load("counties")
    r = m.report
    assert r.noded_vertices == 33411  # vertices after noding
    assert r.noding == "snap rounding"
    assert [d.feature for d in r.dropped] == ["51610"]  # Falls Church collapses on the grid
    assert sum(c.rings for c in r.collapsed) >= 10
    assert m.features.id_source == "TopoJSON id"
    assert "name" in m.features.columns


def test_sloppy_sids2_reports_gaps_and_overlaps():
    m = load("sloppy-sids2")
    r = m.report
    assert 500 <= len(r.gaps) <= 700  # SOURCES.md: 589 gaps
    total = shapely.area(np.asarray(m.features.input_polygons)).sum() * m.grid.cell_area
    assert 0.005 <= r.overlap_area / total <= 0.02  # about 1 % of the area
    assert r.slivers > 100 and r.suggested_snap is not None
    text = str(r)
    assert "gaps: " in text and "overlaps: " in text and "snap=" in text
    names = set(m.features.columns["NAME"])
    some = r.overlaps[0]
    assert len(some.features) >= 2 and some.winner in some.features
    assert all(i in set(m.features.ids) for i in some.features) and "Ashe" in names


def test_snapping_reduces_slivers():
    base = load("sloppy-sids2")
    m = pmcdt.read(DATA / MAPS["sloppy-sids2"][0], snap=base.report.suggested_snap)
    m.check()
    s = m.report.snapping
    assert s is not None and s.tolerance == base.report.suggested_snap
    assert s.slivers_before == base.report.slivers
    assert s.slivers_after < 0.5 * s.slivers_before
    assert s.vertices_moved > 0 and s.features_changed > 0
    assert m.report.gap_area + m.report.overlap_area < \
        0.7 * (base.report.gap_area + base.report.overlap_area)
    assert "snapping" in str(m.report)


def test_repairs_and_dropped_z_are_reported_not_silent():
    # Found using it: a bowtie with Z coordinates was repaired and flattened without a word.
    gpd = pytest.importorskip("geopandas")
    bowtie = shapely.Polygon([(0, 0, 5), (2, 2, 5), (2, 0, 5), (0, 2, 5)])
    # Valid as given, invalid once rounded: a notch whose tip rounds onto the bottom edge.
    spike = shapely.Polygon([(10, 0), (14, 0), (14, 4), (12.6, 4), (12.4, 0.3), (12.2, 4),
                             (10, 4)])
    assert spike.is_valid
    gdf = gpd.GeoDataFrame({"k": ["bow", "spike"]}, geometry=[bowtie, spike])
    m = pmcdt.read(gdf, id_field="k", precision=1.0)
    r = m.report
    assert r.z_dropped == 1
    got = {x.feature: x for x in r.repaired}
    assert got["bow"].stage == "input" and "at (1, 1)" in got["bow"].reason
    assert got["bow"].area_before == 0 and got["bow"].area_after == 2
    assert got["spike"].stage == "grid"
    text = str(r)
    assert "repaired: 2 invalid features" in text and "'bow' in the input" in text
    assert "Z coordinates dropped on 1 features" in text
    assert r.to_dict()["repaired"][0]["feature"] in ("bow", "spike")


def test_counties_input_defects_are_named():
    r = load("counties").report
    assert len(r.repaired) >= 10 and all(x.stage in ("input", "grid") for x in r.repaired)
    assert any("self-intersection" in x.reason for x in r.repaired)
