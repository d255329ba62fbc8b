"""The map server against real OGC API Features clients on a live localhost server.

A uvicorn server runs in a thread on a free port, serving the us-atlas
counties (TopoJSON: collections counties, states, nation), the Virginia
shapefile and a reprojected copy of it (UTM GeoPackage).  OWSLib and GDAL's
OAPIF driver list the collections and read items with a bbox; the answers are
checked against GDAL's own reading of the source files (its TopoJSON and
Shapefile drivers), which shares no code with the server.
"""

from __future__ import annotations

import contextlib
import json
import socket
import time
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import httpx
import numpy as np
import pytest
import shapely
from live import free_port, running

DATA = Path(__file__).resolve().parent / "data"
COUNTIES = DATA / "real" / "counties-10m.json"
VIRGINIA = DATA / "real" / "virginia"


#: Boxes (lon/lat) used throughout: inland, coastal with islands, tiny.
BOXES = [(-100.0, 35.0, -95.0, 40.0), (-77.0, 34.0, -75.0, 36.5), (-90.01, 30.0, -89.99, 30.02)]


def utm_copy(tmp: Path) -> Path:
    """Virginia reprojected to UTM 17N in a GeoPackage: a source that needs reprojection."""
    import geopandas as gpd

    path = tmp / "virginia_utm.gpkg"
    if not path.exists():
        gdf = gpd.read_file(VIRGINIA / "virginia.shp").to_crs(32617)
        gdf["id"] = [f"va{k}" for k in range(len(gdf))]  # the ids: row k of the shapefile
        gdf.to_file(path, layer="virginia_utm", driver="GPKG")
    return path


@pytest.fixture(scope="module")
def live(tmp_path_factory):
    """(base URL, app) of a live server; whole maps not precomputed (saves CPU here)."""
    from pmcdt.server import create_app

    tmp = tmp_path_factory.mktemp("srv")
    app = create_app([COUNTIES, VIRGINIA, utm_copy(tmp)], precompute=False)
    with running(app) as url:
        yield url, app


@pytest.fixture(scope="module")
def http(live):
    with httpx.Client(base_url=live[0], timeout=60) as c:
        yield c


@pytest.fixture(scope="module")
def reference():
    """The sources as GDAL reads them (its TopoJSON and Shapefile drivers)."""
    import pyogrio

    out = {name: pyogrio.read_dataframe(COUNTIES, layer=name)
           for name in ("counties", "states", "nation")}
    out["virginia"] = pyogrio.read_dataframe(VIRGINIA / "virginia.shp")
    return out


def ref_ids(gdf, bbox, id_col="id") -> set:
    hit = gdf.geometry.intersects(shapely.box(*bbox))
    return set(gdf.loc[hit, id_col].astype(str)) if id_col else set(np.flatnonzero(hit))


# ------------------------------------------------------------------ documents

def test_landing_page_links(http):
    r = http.get("/")
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/json")
    rels = {lk["rel"]: lk for lk in r.json()["links"]}
    assert {"self", "service-desc", "conformance", "data"} <= set(rels)
    assert rels["service-desc"]["type"].startswith("application/vnd.oai.openapi+json")
    for rel in ("service-desc", "conformance", "data"):
        assert http.get(rels[rel]["href"]).status_code == 200
    # A browser asking for HTML gets JSON while no viewer is hooked in.
    r = http.get("/", headers={"Accept": "text/html"})
    assert r.headers["content-type"].startswith("application/json")
    assert http.get("/?f=html").status_code == 400


def test_conformance_classes(http):
    classes = set(http.get("/conformance").json()["conformsTo"])
    base = "http://www.opengis.net/spec/ogcapi-features-1/1.0/conf/"
    assert classes == {base + "core", base + "geojson", base + "oas30"}


def _refs(node):
    if isinstance(node, dict):
        for k, v in node.items():
            if k == "$ref":
                yield v
            else:
                yield from _refs(v)
    elif isinstance(node, list):
        for v in node:
            yield from _refs(v)


def test_openapi_document_describes_the_routes(http, live):
    r = http.get("/api")
    assert r.status_code == 200
    assert r.headers["content-type"].startswith("application/vnd.oai.openapi+json")
    doc = r.json()
    assert doc["openapi"].startswith("3.0")
    # Every $ref resolves.
    for ref in set(_refs(doc)):
        node = doc
        for part in ref.removeprefix("#/").split("/"):
            node = node[part]
    # The document's paths are exactly the app's routes.
    from starlette.routing import Route

    app_paths = {rt.path.replace("{cid}", "{collectionId}").replace("{fid}", "{featureId}")
                 for rt in live[1].routes if isinstance(rt, Route)}
    assert set(doc["paths"]) == app_paths
    enum = doc["components"]["parameters"]["collectionId"]["schema"]["enum"]
    assert set(enum) == {c["id"] for c in http.get("/collections").json()["collections"]}


def test_collections_and_crs(http, reference):
    cols = {c["id"]: c for c in http.get("/collections").json()["collections"]}
    assert set(cols) == {"counties", "states", "nation", "virginia", "virginia_utm"}
    crs84 = "http://www.opengis.net/def/crs/OGC/1.3/CRS84"
    for c in cols.values():
        assert c["crs"] == [crs84]
        assert c["itemType"] == "feature"
        assert {"self", "items"} <= {lk["rel"] for lk in c["links"]}
    assert cols["virginia_utm"]["storageCrs"] == crs84
    assert cols["virginia_utm"]["pmcdt:sourceCrs"].endswith("/EPSG/0/32617")
    # The extent is the data's, in lon/lat, for the reprojected copy too.
    vb = reference["virginia"].total_bounds
    np.testing.assert_allclose(cols["virginia_utm"]["extent"]["spatial"]["bbox"][0], vb,
                               atol=1e-6)
    np.testing.assert_allclose(cols["counties"]["extent"]["spatial"]["bbox"][0],
                               reference["counties"].total_bounds, atol=1e-9)
    one = http.get("/collections/states").json()
    assert one["id"] == "states" and one == cols["states"]


# ------------------------------------------------------------------ real clients

def test_owslib_lists_collections_and_reads_bbox(live, reference):
    from owslib.ogcapi.features import Features

    w = Features(live[0])
    ids = {c["id"] for c in w.collections()["collections"]}
    assert {"counties", "states", "virginia"} <= ids
    assert "http://www.opengis.net/spec/ogcapi-features-1/1.0/conf/core" in w.conformance()[
        "conformsTo"]
    for bbox in BOXES[:2]:
        fc = w.collection_items("counties", bbox=list(bbox), limit=1000)
        got = {str(f["id"]) for f in fc["features"]}
        assert got == ref_ids(reference["counties"], bbox)
        assert fc["numberMatched"] == fc["numberReturned"] == len(got)
    # A feature's geometry equals GDAL's reading of the source.
    f = w.collection_item("counties", "20091")
    ref = reference["counties"].set_index("id").loc["20091"]
    assert shapely.equals_exact(shapely.geometry.shape(f["geometry"]), ref.geometry, 1e-9)
    assert f["properties"]["name"] == ref["name"]


_GDAL_SCRIPT = """
import pickle, sys
import pyogrio
url, out = sys.argv[1], sys.argv[2]
src = "OAPIF:" + url
res = {"layers": [str(n) for n in pyogrio.list_layers(src)[:, 0]],
       "counties": pyogrio.read_dataframe(src, layer="counties", bbox=(%s)),
       "virginia": pyogrio.read_dataframe(src, layer="virginia"),
       "virginia_utm": pyogrio.read_dataframe(src, layer="virginia_utm")}
with open(out, "wb") as f:
    pickle.dump(res, f)
"""


def test_gdal_oapif_driver_reads_the_server(live, reference, tmp_path):
    # GDAL runs in a subprocess: pyogrio holds the GIL during a read, which
    # would starve the server thread of this process.
    import pickle
    import subprocess
    import sys

    bbox = BOXES[0]
    out = tmp_path / "gdal.pickle"
    subprocess.run([sys.executable, "-c", _GDAL_SCRIPT % ",".join(map(str, bbox)), live[0],
                    str(out)], check=True, timeout=120)
    res = pickle.loads(out.read_bytes())
    layers = set(res["layers"])
    assert {"counties", "states", "nation", "virginia", "virginia_utm"} <= layers
    df = res["counties"]
    assert set(df["id"].astype(str)) == ref_ids(reference["counties"], bbox)
    # GDAL pages through the whole layer with its own limit.
    va = res["virginia"]
    assert len(va) == len(reference["virginia"])
    ref = reference["virginia"]
    assert shapely.equals_exact(va.geometry.iloc[5], ref.geometry.iloc[5], 1e-9)
    # The reprojected copy comes back in lon/lat, where the original is.
    utm = res["virginia_utm"]
    assert len(utm) == len(ref)
    dist = shapely.hausdorff_distance(np.asarray(utm.geometry.array),
                                      np.asarray(ref.geometry.array))
    assert dist.max() < 1e-6


# ------------------------------------------------------------------ paging

def _walk(http, url, params):
    pages, seen = [], []
    r = http.get(url, params=params)
    while True:
        assert r.status_code == 200
        body = r.json()
        pages.append(body)
        seen += [str(f["id"]) for f in body["features"]]
        nxt = [lk["href"] for lk in body["links"] if lk["rel"] == "next"]
        if not nxt:
            break
        assert len(nxt) == 1
        r = http.get(nxt[0])
    return pages, seen


@pytest.mark.parametrize("limit", [7, 100])
def test_paging_walks_every_match_once(http, reference, limit):
    bbox = BOXES[0]
    pages, seen = _walk(http, "/collections/counties/items",
                        {"bbox": ",".join(map(str, bbox)), "limit": limit})
    expected = ref_ids(reference["counties"], bbox)
    assert len(seen) == len(set(seen)) and set(seen) == expected
    assert len(pages) == -(-len(expected) // limit)
    for k, p in enumerate(pages):
        assert p["numberMatched"] == len(expected)
        assert p["numberReturned"] == len(p["features"]) == min(limit, len(expected) - k * limit)
        rels = {lk["rel"] for lk in p["links"]}
        assert ("prev" in rels) == (k > 0)
        assert ("next" in rels) == (k < len(pages) - 1)
        self_link = next(lk["href"] for lk in p["links"] if lk["rel"] == "self")
        q = parse_qs(urlparse(self_link).query)
        assert q["limit"] == [str(limit)] and q["bbox"] == [",".join(map(str, bbox))]
        assert "timeStamp" in p


def test_limit_is_clamped_and_defaults(http):
    r = http.get("/collections/counties/items", params={"limit": 50000})
    body = r.json()
    assert r.status_code == 200
    assert body["numberMatched"] == 3231 and body["numberReturned"] == 3231
    nxt = [lk for lk in body["links"] if lk["rel"] == "next"]
    assert not nxt
    self_q = parse_qs(urlparse(body["links"][0]["href"]).query)
    assert self_q["limit"] == ["10000"]
    body = http.get("/collections/counties/items").json()
    assert body["numberReturned"] == 10 and body["numberMatched"] == 3231
    body = http.get("/collections/counties/items", params={"offset": 3230}).json()
    assert body["numberReturned"] == 1
    body = http.get("/collections/counties/items", params={"offset": 5000}).json()
    assert body["numberReturned"] == 0 and body["features"] == []


def test_property_filter(http, reference):
    body = http.get("/collections/counties/items", params={"name": "Fairfax", "limit": 100}).json()
    ref = reference["counties"]
    assert {f["id"] for f in body["features"]} == set(ref.loc[ref["name"] == "Fairfax", "id"])


def test_feature_by_id(http, reference):
    r = http.get("/collections/states/items/51")
    assert r.status_code == 200 and r.headers["content-type"] == "application/geo+json"
    f = r.json()
    assert f["id"] == "51" and f["properties"]["name"] == "Virginia"
    ref = reference["states"].set_index("id").loc["51"].geometry
    assert shapely.equals_exact(shapely.geometry.shape(f["geometry"]), ref, 1e-9)
    assert {lk["rel"] for lk in f["links"]} == {"self", "collection"}


def test_head_requests(http):
    r = http.head("/collections/counties/items")
    assert r.status_code == 200 and r.content == b""


# ------------------------------------------------------------------ errors

@pytest.mark.parametrize("path,params,status", [
    ("/collections/counties/items", {"bbox": "1,2,3"}, 400),
    ("/collections/counties/items", {"bbox": "a,b,c,d"}, 400),
    ("/collections/counties/items", {"bbox": "0,0,nan,1"}, 400),
    ("/collections/counties/items", {"bbox": "0,10,1,5"}, 400),
    ("/collections/counties/items", {"bbox": "0,-95,1,5"}, 400),
    ("/collections/counties/items", {"limit": "0"}, 400),
    ("/collections/counties/items", {"limit": "-3"}, 400),
    ("/collections/counties/items", {"limit": "ten"}, 400),
    ("/collections/counties/items", {"limit": "2.5"}, 400),
    ("/collections/counties/items", {"offset": "-1"}, 400),
    ("/collections/counties/items", {"f": "xml"}, 400),
    ("/collections/counties/items", {"color": "red"}, 400),
    ("/collections/counties/items", {"f": "pmcdt", "profile": "huge"}, 400),
    ("/collections/counties/map", {"bbox": "-100,35,-95"}, 400),
    ("/collections/counties/map", {"f": "json"}, 400),
    ("/collections/counties/map", {"limit": "5"}, 400),
    ("/collections", {"f": "csv"}, 400),
    ("/collections/rivers", {}, 404),
    ("/collections/rivers/items", {}, 404),
    ("/collections/rivers/map", {}, 404),
    ("/collections/counties/items/00000", {}, 404),
    ("/no/such/thing", {}, 404),
])
def test_bad_requests_get_json_errors(http, path, params, status):
    r = http.get(path, params=params)
    assert r.status_code == status
    assert r.headers["content-type"].startswith("application/json")
    body = r.json()
    assert set(body) == {"code", "description"} and body["description"]


def test_method_not_allowed(http):
    r = http.post("/collections")
    assert r.status_code == 405 and r.json()["code"] == "MethodNotAllowed"


def test_unexpected_exception_is_a_json_500_and_server_survives(http, live, monkeypatch, caplog):
    srv = live[1].state.server

    async def broken(*a, **k):
        raise RuntimeError("injected fault")

    monkeypatch.setattr(srv.maps, "get", broken)
    with caplog.at_level("ERROR", logger="pmcdt.server"):
        r = http.get("/collections/states/map", params={"bbox": "-80,35,-79,36"})
    assert r.status_code == 500
    assert r.json()["code"] == "ServerError"
    assert any("injected fault" in (rec.exc_text or str(rec.exc_info)) for rec in caplog.records)
    monkeypatch.undo()
    assert http.get("/collections").status_code == 200


def test_garbage_requests_do_not_kill_the_server(live, http):
    host, port = "127.0.0.1", int(live[0].rsplit(":", 1)[1])
    for payload in (b"GARBAGE\r\n\r\n", b"GET /" + b"a" * 100000 + b" HTTP/1.1\r\n\r\n",
                    b"GET /collections/counties/items?bbox=%ff%fe HTTP/1.1\r\nHost: x\r\n\r\n"):
        with socket.create_connection((host, port), timeout=10) as s:
            s.sendall(payload)
            with contextlib.suppress(OSError):
                s.recv(1000)
    assert http.get("/conformance").status_code == 200
    r = http.get("/collections/counties/items", params={"bbox": "\u00e9,1,2,3"})
    assert r.status_code == 400 and json.loads(r.text)["code"]


# ------------------------------------------------------------------ the command line

def test_pmcdt_serve_command(tmp_path):
    import subprocess
    import sys

    port = free_port()
    log = open(tmp_path / "serve.log", "w")
    p = subprocess.Popen([sys.executable, "-m", "pmcdt", "serve", str(VIRGINIA), "--port",
                          str(port)], stdout=log, stderr=subprocess.STDOUT)
    try:
        t0 = time.monotonic()
        while True:
            try:
                r = httpx.get(f"http://127.0.0.1:{port}/collections", timeout=5)
                break
            except httpx.HTTPError:
                assert p.poll() is None and time.monotonic() - t0 < 60, "serve did not start"
                time.sleep(0.2)
        assert [c["id"] for c in r.json()["collections"]] == ["virginia"]
        r = httpx.get(f"http://127.0.0.1:{port}/collections/virginia/map", timeout=60)
        assert r.status_code == 200 and r.headers["content-type"] == "application/vnd.pmcdt"
    finally:
        p.terminate()
        p.wait(10)
        log.close()
    bad = subprocess.run([sys.executable, "-m", "pmcdt", "serve", str(tmp_path / "nope.gpkg")],
                         capture_output=True, text=True, timeout=60)
    assert bad.returncode == 2 and "no such file" in bad.stderr
    assert "Traceback" not in bad.stderr


def test_source_without_crs_is_served_in_its_own_coordinates():
    """nybb (TopoJSON in State Plane feet, no CRS named): no CRS84 claim, bbox in its units."""
    import pyogrio
    from starlette.testclient import TestClient

    from pmcdt.server import create_app

    path = DATA / "real" / "nybb.topojson"
    ref = pyogrio.read_dataframe(path)
    app = create_app([path], precompute=False)
    with TestClient(app) as tc:
        doc = tc.get("/collections/data").json()
        assert "crs" not in doc and "storageCrs" not in doc
        assert "not CRS84" in doc["description"]
        x0, y0, x1, y1 = ref.total_bounds
        bbox = (x0, y0, (x0 + x1) / 2, (y0 + y1) / 2)
        body = tc.get("/collections/data/items",
                      params={"bbox": ",".join(map(str, bbox)), "limit": 1000}).json()
        assert {str(f["id"]) for f in body["features"]} == ref_ids(ref, bbox)
        assert 0 < len(body["features"]) < len(ref)
        assert tc.get("/collections/data/items", params={"crs": CRS84_URI}).status_code == 400
        r = tc.get("/collections/data/map", params={"bbox": ",".join(map(str, bbox))})
        assert r.status_code == 200
        from pmcdt.codec import decode

        got = decode(r.content).to_geodataframe()
        assert set(got["id"].astype(str)) == ref_ids(ref, bbox)
        assert got.total_bounds[2] <= bbox[2] + 1 and got.total_bounds[3] <= bbox[3] + 1


CRS84_URI = "http://www.opengis.net/def/crs/OGC/1.3/CRS84"
