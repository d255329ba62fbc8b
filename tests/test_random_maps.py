"""Maps nobody has seen: random polygon partitions through `pmcdt.encode` and back.

Voronoi partitions of random sites (with near-coincident sites, so some cells are thin and
many borders are not Delaunay edges), with random holes punched out (gaps: unassigned faces)
and islands, on grids of several sizes.  Every stream, in both profiles and with the default
budget (the compact one with explicit constraints), must decode to exactly the planar map's
features, and the browser-independent checks of `pmcdt.verify` must pass.
"""

from __future__ import annotations

import numpy as np
import pytest
import shapely
from hypothesis import given, settings
from hypothesis import strategies as st
from strategies import examples

import pmcdt
from pmcdt.verify import verify

gpd = pytest.importorskip("geopandas")


@st.composite
def partitions(draw):
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(3, 40))
    rng = np.random.default_rng(seed)
    sites = rng.random((n, 2)) * 100
    # Near-coincident pairs of sites make thin cells, whose borders need constraints.
    k = draw(st.integers(0, n // 3))
    sites[:k] = sites[n - k:] + rng.normal(0, 0.3, (k, 2)) if k else sites[:k]
    box = shapely.box(0, 0, 100, 100)
    cells = shapely.voronoi_polygons(shapely.MultiPoint(sites), extend_to=box)
    polys = [shapely.intersection(c, box) for c in shapely.get_parts(cells)]
    polys = [p for p in polys if not p.is_empty and p.area > 1e-3]
    if draw(st.booleans()) and polys:  # a hole in the first cell: a gap in the map
        c = polys[0].representative_point()
        polys[0] = polys[0].difference(c.buffer(0.5))
    if draw(st.booleans()):  # an island off the coast
        polys.append(shapely.box(110, 10, 112, 11))
    cell = draw(st.sampled_from([0.5, 0.05, 0.001]))
    gdf = gpd.GeoDataFrame({"name": [f"cell {i}" for i in range(len(polys))],
                            "area": [round(p.area, 3) for p in polys]}, geometry=polys)
    return gdf, cell


@settings(max_examples=examples(25), deadline=None)
@given(partitions())
def test_random_partitions_round_trip_exactly(case):
    gdf, cell = case
    pm = pmcdt.read(gdf, precision=cell, on_error="warn")
    for profile in ("compact", "paper"):
        data = pmcdt.encode(pm, profile=profile)
        result = verify(pm, data)
        assert result["ok"], (profile, result["problems"][:3])
        assert result["features_equal"] == len(pm.features.ids)
        d = pmcdt.decode(data)
        if profile == "compact":
            assert d.n_original == len(d.points)  # no Steiner point: constraints instead
            n_constraints = len(d.constraints)
        else:  # conformed, but for segments the grid cannot conform (hair-thin wedges)
            assert len(d.constraints) <= n_constraints
