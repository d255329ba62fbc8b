"""Cross-check against CGAL's Delaunay_triangulation_2, an independent implementation of the rule.

CGAL breaks cocircular ties by the same lexicographic symbolic perturbation
(docs/design.md), so on every point set the two must produce identical
triangles, and the degenerate sets are where a wrong tie-break would show.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import strategies as S
from hypothesis import given
from reference import check_delaunay, triangle_set

import pmcdt

pytest.importorskip("CGAL")
from CGAL.CGAL_Kernel import Point_2  # noqa: E402
from CGAL.CGAL_Triangulation_2 import Delaunay_triangulation_2  # noqa: E402

Points = list[tuple[int, int]]


def cgal_triangles(points: Points) -> list[tuple[int, int, int]]:
    """CGAL's finite faces as index triples (counter-clockwise), mapped back by coordinates."""
    dt = Delaunay_triangulation_2()
    # Grid coordinates are below 2^30, so the doubles are exact.
    dt.insert([Point_2(float(x), float(y)) for x, y in points])
    assert dt.number_of_vertices() == len(points)
    index = {p: i for i, p in enumerate(points)}
    out = []
    for f in dt.finite_faces():
        tri = []
        for k in range(3):
            q = f.vertex(k).point()
            tri.append(index[(int(q.x()), int(q.y()))])
        out.append(tuple(tri))
    return out


def assert_same_as_cgal(points: Points, *, reference: bool = True) -> int:
    """pmcdt and CGAL agree exactly; returns the number of triangles."""
    ours = pmcdt.delaunay(np.array(points, dtype=np.int64).reshape(-1, 2))
    theirs = cgal_triangles(points)
    if reference:
        # If they ever disagree, the reference says which one is wrong.
        check_delaunay(points, theirs)
    assert triangle_set(ours) == triangle_set(theirs)
    return len(theirs)


def topojson_vertices(path: Path) -> Points:
    """Distinct vertices of a quantized TopoJSON's arcs (delta-decoded), in order of appearance."""
    topo = json.loads(path.read_text())
    assert "transform" in topo, f"{path.name} is not quantized"
    out: dict[tuple[int, int], None] = {}
    for arc in topo["arcs"]:
        x = y = 0
        for dx, dy in arc:
            x += dx
            y += dy
            out[(x, y)] = None
    return list(out)


def geojson_vertices(path: Path) -> Points:
    """Distinct vertices of a GeoJSON polygon file with integer-valued coordinates."""
    out: dict[tuple[int, int], None] = {}

    def walk(c):
        if isinstance(c[0], (int, float)):
            x, y = c[:2]
            assert float(x).is_integer() and float(y).is_integer()
            out[(int(x), int(y))] = None
        else:
            for sub in c:
                walk(sub)

    for feature in json.loads(path.read_text())["features"]:
        walk(feature["geometry"]["coordinates"])
    return list(out)


# --------------------------------------------------------------------------


DEGENERATE_SETS = {
    "grid-40": S.grid(40, 40),
    "grid-spaced-offset": S.grid(30, 20, 7, 3, S.MAX - 7 * 29, 12),
    "grid-sheared": S.grid(25, 25, 3, 2, 0, 0, shear=1),
    "circle-1105": S.circle(1105, 1105, 1105),
    "concentric-5-to-1105": S.dedupe(p for r in S.PYTHAGOREAN_RADII
                                     for p in S.circle(r, 2000, 2000)),
    "circles-on-a-lattice": S.dedupe(p for cx in range(0, 600, 130) for cy in range(0, 600, 130)
                                     for p in S.circle(65, 100 + cx, 100 + cy)),
    "cadastre-like": S.cadastre_like(20, 15, [10, 10, 20, 5, 15], [8, 8, 16, 4], 3, 5),
    "top-corner": S.grid(12, 12, ox=S.MAX - 11, oy=S.MAX - 11) + [(0, 0)],
}


@pytest.mark.parametrize("name", sorted(DEGENERATE_SETS))
def test_degenerate_sets_match_cgal(name):
    assert assert_same_as_cgal(DEGENERATE_SETS[name]) > 0


@given(S.point_sets())
def test_degenerate_families_match_cgal(points):
    assert_same_as_cgal(points)


def test_synthetic_cadastre_vertices_match_cgal(data_dir):
    pts = geojson_vertices(data_dir / "synthetic" / "cadastre.geojson")
    assert len(pts) > 3000
    assert assert_same_as_cgal(pts) > 0


@pytest.mark.parametrize("name", ["rings", "voronoi", "comb"])
def test_other_synthetic_maps_match_cgal(data_dir, name):
    path = data_dir / "synthetic" / f"{name}.geojson"
    pts = geojson_vertices(path)
    # Some synthetic maps reach below 0: translate onto the grid (the triangulation is
    # translation invariant, and both sides get the same points).
    mx, my = min(x for x, _ in pts), min(y for _, y in pts)
    assert_same_as_cgal([(x - mx, y - my) for x, y in pts])


@pytest.fixture(scope="module")
def real_map_vertices_100k(data_dir) -> Points:
    """100,000 vertices of real maps on the us/world-atlas 10^5 grid.

    No single map here has 100k vertices, so this is all of counties-10m's
    (33,416) followed by countries-50m's, cut at 100k.  Quantized TopoJSON is
    full of collinear runs and exactly cocircular quads.
    """
    pts = S.dedupe(topojson_vertices(data_dir / "real" / "counties-10m.json")
                   + topojson_vertices(data_dir / "real" / "countries-50m.json"))
    assert len(pts) >= 100_000
    return pts[:100_000]


def test_real_map_vertices_match_cgal(real_map_vertices_100k):
    pts = real_map_vertices_100k
    # The reference check runs once below; here only the comparison.
    assert assert_same_as_cgal(pts, reference=False) > 190_000


def test_real_map_vertices_pass_the_reference(real_map_vertices_100k):
    pts = real_map_vertices_100k
    report = check_delaunay(pts, pmcdt.delaunay(np.array(pts)))
    assert report["cocircular_edges"] > 0  # the perturbation matters on real data
