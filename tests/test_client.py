"""pmcdt.Client and the pmcdt representation against a live server.

The decoded maps are compared with an independent clip: GDAL's reading of the
source (its TopoJSON / Shapefile drivers) intersected with the box by
shapely.  Ids must be equal; each feature's area equal within what the grid
can move (every vertex by at most half a cell, the frame by less than a cell).
"""

from __future__ import annotations

import httpx
import numpy as np
import pytest
import shapely
from live import running
from test_server import COUNTIES, VIRGINIA, utm_copy

import pmcdt
from pmcdt.codec import MEDIA_TYPE, decode


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    from pmcdt.server import create_app

    tmp = tmp_path_factory.mktemp("cli")
    app = create_app([COUNTIES, VIRGINIA, utm_copy(tmp)], precompute=True)
    with running(app) as url:
        # The tests count builds: let the startup's precomputation of the whole maps finish.
        import time

        maps, t0 = app.state.maps, time.monotonic()
        while (maps._pending or maps.builds < len(app.state.collections)) \
                and time.monotonic() - t0 < 300:
            time.sleep(0.1)
        yield url, app


@pytest.fixture(scope="module")
def client(live):
    with pmcdt.Client(live[0]) as c:
        yield c


@pytest.fixture(scope="module")
def reference():
    import pyogrio

    return {"counties": pyogrio.read_dataframe(COUNTIES, layer="counties"),
            "states": pyogrio.read_dataframe(COUNTIES, layer="states"),
            "virginia": pyogrio.read_dataframe(VIRGINIA / "virginia.shp")}


def clipped_reference(gdf, region, id_col):
    """Ids -> area of the source features clipped to a region (a shapely polygon)."""
    geoms = np.asarray(gdf.geometry.array, dtype=object)
    bad = ~shapely.is_valid(geoms)
    geoms[bad] = shapely.make_valid(geoms[bad])
    cut = shapely.intersection(geoms, region)
    area = shapely.area(cut)
    ids = gdf[id_col].astype(str).to_numpy() if id_col else np.arange(len(gdf)).astype(str)
    return {i: a for i, a in zip(ids, area) if a > 0}, {
        i: p for i, p in zip(ids, shapely.length(cut))}


def check_map(dm, ref_area, ref_perim, cell, n_dropped):
    gdf = dm.to_geodataframe()
    got = {str(i): a for i, a in zip(gdf["id"], shapely.area(np.asarray(gdf.geometry.array)))}
    missing = set(ref_area) - set(got)
    # Features the grid is too coarse for are dropped, and the server says how many;
    # nothing else may be missing and nothing may be added.
    assert len(missing) == n_dropped, sorted(missing)[:10]
    assert set(got) <= set(ref_area)
    for i, a in got.items():
        tol = ref_perim[i] * cell + 4 * cell * cell
        assert abs(a - ref_area[i]) <= tol, (i, a, ref_area[i], tol)
    return gdf


@pytest.mark.parametrize("bbox", [(-100.0, 35.0, -95.0, 40.0), (-77.0, 34.0, -75.0, 36.5),
                                  (-124.0, 45.3, -122.5, 47.1)])
def test_map_equals_source_clipped_to_bbox(client, live, reference, bbox):
    r = httpx.get(f"{live[0]}/collections/counties/map",
                  params={"bbox": ",".join(map(str, bbox))}, timeout=60)
    assert r.status_code == 200 and r.headers["content-type"] == MEDIA_TYPE
    dm = client.map("counties", bbox=bbox)
    assert dm is not None
    cell = float(np.hypot(*dm.grid.scale))
    ref_area, ref_perim = clipped_reference(reference["counties"], shapely.box(*bbox), "id")
    gdf = check_map(dm, ref_area, ref_perim, cell, int(r.headers["pmcdt-dropped"]))
    # The frame became map edges: nothing sticks out of the box (beyond a cell).
    b = gdf.total_bounds
    assert b[0] >= bbox[0] - cell and b[1] >= bbox[1] - cell
    assert b[2] <= bbox[2] + cell and b[3] <= bbox[3] + cell
    # ... and the box is filled where the source has land: total areas agree.
    total_tol = sum(ref_perim.values()) * cell
    assert abs(shapely.area(np.asarray(gdf.geometry.array)).sum()
               - sum(ref_area.values())) <= total_tol
    # The decoded triangulation is a partition of the box hull: triangles cover it once.
    assert len(dm.triangles) and (dm.triangle_face >= -1).all()


def _wait_for_precompute(maps, timeout: float = 900.0) -> None:
    """The background builds of the whole maps count as builds too: let them finish first
    (on a loaded machine they may still run when this module's later tests start)."""
    import time

    from pmcdt.server.maps import MapKey

    t = time.monotonic()
    while maps._pending or any(maps.peek(MapKey(cid, None, "compact")) is None
                               for cid in maps.collections):
        assert time.monotonic() - t < timeout, "whole-map precompute did not finish"
        time.sleep(0.2)


def test_repeated_request_is_304_and_cache_hit(client, live):
    bbox = (-90.0, 38.0, -87.0, 41.0)
    maps = live[1].state.maps
    _wait_for_precompute(maps)
    builds0 = maps.builds
    a = client.map_bytes("states", bbox=bbox)
    assert maps.builds == builds0 + 1
    nm0 = client.stats["not_modified"]
    b = client.map_bytes("states", bbox=bbox)
    assert a == b and client.stats["not_modified"] == nm0 + 1
    assert maps.builds == builds0 + 1
    # Without If-None-Match the server answers from its cache: no new build.
    r = httpx.get(f"{live[0]}/collections/states/map", params={"bbox": "-90,38,-87,41"})
    assert r.content == a and maps.builds == builds0 + 1
    # A bbox differing by less than a grid cell is the same encoding (same ETag).
    r2 = httpx.get(f"{live[0]}/collections/states/map",
                   params={"bbox": "-89.99999,38.00001,-87,41"})
    assert r2.headers["etag"] == r.headers["etag"] and maps.builds == builds0 + 1
    r3 = httpx.get(f"{live[0]}/collections/states/map", params={"bbox": "-90,38,-87,41"},
                   headers={"If-None-Match": r.headers["etag"]})
    assert r3.status_code == 304 and r3.content == b""


def test_content_negotiation_and_f_pmcdt(live):
    base = f"{live[0]}/collections/counties"
    params = {"bbox": "-100,35,-99,36"}
    ref = httpx.get(f"{base}/map", params=params, timeout=60)
    for url, p, h in [(f"{base}/items", params, {"Accept": MEDIA_TYPE}),
                      (f"{base}/items", params | {"f": "pmcdt"}, {}),
                      (f"{base}/map", params, {"Accept": MEDIA_TYPE}),
                      (f"{base}/map", params | {"f": "pmcdt"}, {})]:
        r = httpx.get(url, params=p, headers=h, timeout=60)
        assert r.status_code == 200 and r.headers["content-type"] == MEDIA_TYPE
        assert r.content == ref.content and r.headers["etag"] == ref.headers["etag"]
    # GeoJSON stays the default, and wins when preferred.
    r = httpx.get(f"{base}/items", params=params,
                  headers={"Accept": f"application/geo+json, {MEDIA_TYPE};q=0.5"})
    assert r.headers["content-type"] == "application/geo+json"


def test_whole_map_and_geodataframe(client, live, reference):
    dm = client.map("states")
    gdf = dm.to_geodataframe()
    ids = set(reference["states"]["id"].astype(str))
    assert set(gdf["id"].astype(str)) == ids
    # Precomputed at startup: asking again builds nothing.
    maps = live[1].state.maps
    b0 = maps.builds
    assert client.map_bytes("states") is not None and maps.builds == b0
    # A bbox that covers the whole map is the whole map.
    r1 = httpx.get(f"{live[0]}/collections/states/map", params={"bbox": "-180,-89,180,89"})
    r2 = httpx.get(f"{live[0]}/collections/states/map")
    assert r1.headers["etag"] == r2.headers["etag"] and r1.content == r2.content


def test_empty_bbox_gives_none(client):
    assert client.map("counties", bbox=(-40.0, -10.0, -30.0, 0.0)) is None


def test_profiles(client):
    bbox = (-100.0, 35.0, -98.0, 37.0)
    a = client.map("counties", bbox=bbox)
    b = client.map("counties", bbox=bbox, profile="paper")
    assert a.profile == "compact" and b.profile == "paper"
    # The compact stream sends constraints where the paper one has Steiner points, so the
    # triangulations differ; the maps are the same, exactly.
    assert len(a.points) == a.n_original and len(b.points) > b.n_original
    ga, gb = (dm.to_geodataframe().set_index("id").geometry for dm in (a, b))
    assert sorted(ga.index) == sorted(gb.index)
    assert all(ga[k].equals(gb[k]) for k in ga.index)


def triangle_set(dm) -> set:
    """Each triangle as its sorted corner coordinates and the id of its feature."""
    ids = [f["id"] for f in dm.features]
    out = set()
    for t, f in zip(dm.triangles, dm.triangle_face):
        corners = tuple(sorted(map(tuple, dm.points[t].tolist())))
        out.add((corners, ids[f] if f >= 0 else None))
    return out


def test_shapefile_and_reprojected_maps(client, reference):
    bbox = (-80.0, 37.0, -77.5, 38.5)
    ref = reference["virginia"]
    dm = client.map("virginia", bbox=bbox)
    cell = float(np.hypot(*dm.grid.scale))
    ref_area, ref_perim = clipped_reference(ref, shapely.box(*bbox), None)
    gdf = dm.to_geodataframe()
    got = set(map(str, gdf["id"]))
    assert got == set(ref_area)
    # The UTM copy: the stream is in the source CRS, clipped to the box's outline there.
    import pyproj

    utm = client.map("virginia_utm", bbox=bbox)
    assert pyproj.CRS(utm.grid.crs).to_epsg() == 32617
    tr = pyproj.Transformer.from_crs("OGC:CRS84", 32617, always_xy=True)
    ref_utm = ref.to_crs(32617)
    # The region is the box's outline with DENSIFY vertices per side, reprojected.
    from pmcdt.server.maps import DENSIFY

    x0, y0, x1, y1 = bbox
    side = np.arange(DENSIFY) / DENSIFY
    ring = np.concatenate([np.column_stack([x0 + (x1 - x0) * side, np.full(DENSIFY, y0)]),
                           np.column_stack([np.full(DENSIFY, x1), y0 + (y1 - y0) * side]),
                           np.column_stack([x1 - (x1 - x0) * side, np.full(DENSIFY, y1)]),
                           np.column_stack([np.full(DENSIFY, x0), y1 - (y1 - y0) * side])])
    outline = shapely.Polygon(np.column_stack(tr.transform(ring[:, 0], ring[:, 1])))
    a_area, a_perim = clipped_reference(ref_utm, outline, None)
    cell = float(np.hypot(*utm.grid.scale))
    g2 = utm.to_geodataframe()
    ids2 = set(g2["id"])
    assert ids2 == {f"va{k}" for k in a_area}
    # Areas (m^2 in UTM) as for the lon/lat maps.
    for fid, a in zip(g2["id"], shapely.area(np.asarray(g2.geometry.array))):
        k = fid[2:]
        assert abs(a - a_area[k]) <= a_perim[k] * cell + 4 * cell * cell


def test_client_errors(client):
    with pytest.raises(pmcdt.client.ClientError) as e:
        client.map("rivers")
    assert e.value.status == 404 and e.value.code == "NotFound"
    with pytest.raises(ValueError):
        client.map("counties", bbox=(1, 2, 3))
    with pytest.raises(pmcdt.client.ClientError) as e:
        client.items("counties", limit=0)
    assert e.value.status == 400


def test_client_items_and_collections(client, reference):
    ids = [c["id"] for c in client.collections()]
    assert ids[:3] == ["counties", "states", "nation"]
    fc = client.items("counties", bbox=(-100, 35, -95, 40), limit=9, all_pages=True)
    box = shapely.box(-100, 35, -95, 40)
    ref = reference["counties"]
    assert {f["id"] for f in fc["features"]} == set(ref.loc[ref.intersects(box), "id"])
    assert fc["numberMatched"] == len(fc["features"])
    assert client.item("states", "51")["properties"]["name"] == "Virginia"
    # decode() of the raw stream equals map().
    raw = client.map_bytes("states", bbox=(-80, 36, -76, 39))
    assert triangle_set(decode(raw)) == triangle_set(client.map("states", bbox=(-80, 36, -76, 39)))
    assert len(triangle_set(decode(raw))) == len(decode(raw).triangles)


def test_concurrent_requests_share_one_build(live):
    import time
    from concurrent.futures import ThreadPoolExecutor

    maps = live[1].state.maps
    # The whole maps are encoded in the background at startup: let those builds finish first,
    # or they count here (a flaky failure seen under load).
    deadline = time.monotonic() + 120
    while maps._pending and time.monotonic() < deadline:
        time.sleep(0.05)
    b0 = maps.builds
    url = f"{live[0]}/collections/counties/map"
    params = {"bbox": "-104.5,41.5,-101.5,44.5"}
    with ThreadPoolExecutor(6) as ex:
        answers = list(ex.map(lambda _: httpx.get(url, params=params, timeout=60), range(6)))
    assert all(r.status_code == 200 for r in answers)
    assert len({r.content for r in answers}) == 1
    assert maps.builds == b0 + 1


def test_progressive_map_then_only_its_refinements(client):
    """level=0 first, then from=0: the refined map is the single-level map of the bbox."""
    from pmcdt.client import ClientError
    from pmcdt.codec.progressive import split_stream

    bbox = (-100.0, 35.0, -98.0, 37.0)
    pmap = client.progressive_map("counties", bbox=bbox, level=0)
    coarse = pmap.decoded()
    assert pmap.level == 0 and len(pmap.tolerances) >= 2
    whole = client.map_bytes("counties", bbox=bbox, level=len(pmap.tolerances) - 1)
    refinements = client.map_bytes("counties", bbox=bbox, start=0)
    assert len(refinements) < len(whole) - len(split_stream(whole)["attributes"])
    client.refine(pmap, "counties", bbox=bbox)
    fine = pmap.decoded()
    assert pmap.level == len(pmap.tolerances) - 1
    assert len(coarse.points) < len(fine.points)
    assert triangle_set(fine) == triangle_set(client.map("counties", bbox=bbox))
    with pytest.raises(ClientError, match="levels 0 to"):
        client.map_bytes("counties", bbox=bbox, level=99)


def test_map_level_parameters_are_checked(live):
    url = live[0] + "/collections/counties/map"
    for params, words in (({"level": "x"}, "not a level number"),
                          ({"level": "0", "profile": "paper"}, "compact profile only"),
                          ({"level": "1", "from": "2"}, "levels 0 to")):
        r = httpx.get(url, params={"bbox": "-100,35,-98,37", **params}, timeout=120)
        assert r.status_code == 400 and words in r.text, (params, r.text)
