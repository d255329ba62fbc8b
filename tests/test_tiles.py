"""Tiles: a map cut on grid lines, each tile a complete stream, stitched back exactly.

The reference is always the whole map's own stream decoded: every feature stitched from its
tiles must equal it exactly (same point set, same vertices, nothing added or lost).
"""

from __future__ import annotations

import glob
import json

import numpy as np
import pytest
import shapely
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import examples

import pmcdt
from pmcdt.codec import StreamError
from pmcdt.codec.decoded import _shapely_polygons
from pmcdt.embed import embed
from pmcdt.pipeline import triangulate
from pmcdt.planarmap import build_from_polygons
from pmcdt.tiles import CutError, Stitcher, StitchError, Tiling, cut_to_box, stitch, tiles


def whole_features(data: bytes) -> dict:
    """Every feature of a stream decoded whole, in grid coordinates, by id."""
    dm = pmcdt.decode(data)
    geoms = _shapely_polygons(dm.points.astype(np.float64), dm.feature_polygons())
    return {f["id"]: g for f, g in zip(dm.features, geoms)}


def assert_same(stitched: dict, whole: dict) -> None:
    assert set(stitched) == set(whole)
    for fid, g in stitched.items():
        w = whole[fid]
        assert shapely.equals_exact(shapely.normalize(g), shapely.normalize(w), 0), (
            f"feature {fid!r}: stitched {g.wkt[:300]} != whole {w.wkt[:300]}")


def tile_streams(pm, tiling: Tiling) -> list[bytes]:
    """Every tile of a planar map cut from it directly (what each tile's build gives)."""
    out = []
    for x in range(tiling.count):
        for y in range(tiling.count):
            tc = cut_to_box(pm, tiling.box(x, y))
            if tc.planar_map is None:
                continue
            tm = embed(tc.planar_map, triangulate(tc.planar_map, budget=0))
            tm.tile = {"z": tiling.zoom, "x": x, "y": y, "box": tiling.box(x, y),
                       "cuts": tc.cuts, "border": tc.border}
            out.append(pmcdt.codec.encode(tm))
    return out


def stitched(streams) -> dict:
    st_ = Stitcher()
    for s in streams:
        st_.add(pmcdt.decode(s))
    return st_.features()


def extent(pm):
    return pm.points.min(axis=0), pm.points.max(axis=0)


@st.composite
def sloppy_maps(draw):
    """Voronoi cells of random sites rounded onto a coarse grid (repairs, slivers, snap
    rounding), a donut with a feature or a gap in its hole, and an island."""
    seed = draw(st.integers(0, 2**32 - 1))
    n = draw(st.integers(2, 14))
    side = draw(st.integers(12, 40))
    rng = np.random.default_rng(seed)
    sites = rng.random((n, 2)) * side
    box = shapely.box(0, 0, side, side)
    cells = shapely.voronoi_polygons(shapely.MultiPoint(sites), extend_to=box)
    polys = [shapely.intersection(c, box) for c in shapely.get_parts(cells)]
    polys = [p for p in polys if p.area > 1]
    if draw(st.booleans()):  # a feature with a hole, the hole a gap or another feature
        c = draw(st.integers(4, side - 4))
        polys = [p.difference(shapely.box(c - 3, c - 3, c + 3, c + 3)) for p in polys]
        polys.append(shapely.box(c - 3, c - 3, c + 3, c + 3).difference(
            shapely.box(c - 1, c - 1, c + 1, c + 1)))
        if draw(st.booleans()):
            polys.append(shapely.box(c - 1, c - 1, c + 1, c + 1))
    polys = [p for p in polys if not p.is_empty and p.area > 1]
    return polys, draw(st.integers(2, side))


@settings(max_examples=examples(60))
@given(sloppy_maps())
def test_seams_exact_on_random_tilings(case):
    """Tile sizes down to 2 cells, features crossing many tiles, holes around tile corners:
    the stitched features are exactly the whole map's."""
    polys, size = case
    pm = build_from_polygons(polys, precision=1.0, on_error="warn")
    lo, hi = extent(pm)
    tiling = Tiling.of_extent(lo, hi, tile_size=size)
    try:
        streams = tile_streams(pm, tiling)
    except CutError:
        assume(False)  # too many crossings between two grid points: refused, never wrong
    assert_same(stitched(streams), whole_features(pmcdt.encode(pm)))


def test_a_hole_around_a_tile_corner():
    """A donut whose hole holds the corner shared by four tiles, with and without an island
    in the hole (fixture of the case the seams must handle without any map vertex)."""
    donut = shapely.box(2, 2, 18, 18).difference(shapely.box(7, 7, 13, 13))
    for polys in ([donut], [donut, shapely.box(8, 8, 12, 12)],
                  [donut, shapely.box(0, 0, 40, 20).difference(shapely.box(2, 2, 18, 18))]):
        pm = build_from_polygons(polys)
        lo, _hi = extent(pm)
        # Tiles of 12 cells from 2 cells left of and below the map: the corner (10, 10) of
        # the map's coordinates is in the hole.
        tiling = Tiling((int(lo[0]) - 2, int(lo[1]) - 2), 12, 2)
        assert tiling.box(1, 1)[:2] == (int(lo[0]) + 10, int(lo[1]) + 10)
        streams = tile_streams(pm, tiling)
        assert len(streams) >= 4
        assert_same(stitched(streams), whole_features(pmcdt.encode(pm)))


def test_segments_crossing_near_a_vertex_get_distinct_cut_nodes():
    """Two borders leave a vertex one cell from a tile line and cross it within one cell of
    each other: their cut nodes are two different grid points, in the crossings' order."""
    polys = [shapely.Polygon([(0, 0), (30, 0), (30, 13), (9, 10)]),
             shapely.Polygon([(9, 10), (30, 13), (30, 15)]),
             shapely.Polygon([(0, 0), (9, 10), (30, 13), (30, 30), (0, 30)])]
    pm = build_from_polygons(polys)
    o = pm.points.min(axis=0)
    box = (int(o[0]) + 10, int(o[1]), int(o[0]) + 30, int(o[1]) + 30)
    tc = cut_to_box(pm, box)
    on_line = tc.cuts[tc.cuts[:, 0] == box[0]]
    assert len(on_line) >= 2 and len(np.unique(on_line[:, 1])) == len(on_line)
    tiling = Tiling((int(o[0]), int(o[1])), 10, 2)
    assert_same(stitched(tile_streams(pm, tiling)), whole_features(pmcdt.encode(pm)))


def test_too_many_crossings_between_two_grid_points_is_refused():
    """Three borders cross a 2-cell tile side between its corners: there is one free grid
    point only, and the cut says so instead of changing the map."""
    polys = [shapely.Polygon([(0, 0), (20, 1), (20, 0)]),
             shapely.Polygon([(0, 0), (20, 2), (20, 1)]),
             shapely.Polygon([(0, 0), (20, 3), (20, 2)]),
             shapely.Polygon([(0, 0), (20, 20), (20, 3)])]
    pm = build_from_polygons(polys)
    o = pm.points.min(axis=0)
    with pytest.raises(CutError, match="too close to give each a cut node"):
        cut_to_box(pm, (int(o[0]) + 10, int(o[1]), int(o[0]) + 12, int(o[1]) + 2))


def test_tile_member_round_trip_and_rejection():
    pm = build_from_polygons([shapely.box(0, 0, 10, 10), shapely.box(10, 0, 20, 10)])
    o = pm.points.min(axis=0)
    box = (int(o[0]) + 5, int(o[1]), int(o[0]) + 15, int(o[1]) + 10)
    tc = cut_to_box(pm, box)
    tm = embed(tc.planar_map, triangulate(tc.planar_map, budget=0))
    tm.tile = {"z": 1, "x": 0, "y": 0, "box": box, "cuts": tc.cuts}
    dm = pmcdt.decode(pmcdt.codec.encode(tm))
    assert dm.tile["box"] == box and dm.tile["z"] == 1
    assert sorted(map(tuple, dm.tile["cuts"].tolist())) == sorted(map(tuple, tc.cuts.tolist()))
    assert pmcdt.decode(pmcdt.encode(pm)).tile is None
    tm.tile = {"z": 1, "x": 0, "y": 0, "box": box, "cuts": [[box[0] + 1, box[1] + 1]]}
    with pytest.raises(StreamError, match="ATTR.*border"):
        pmcdt.decode(pmcdt.codec.encode(tm, verify=False))


def test_missing_tile_is_an_error_when_stitching():
    pm = build_from_polygons([shapely.box(0, 0, 20, 20)])
    lo, hi = extent(pm)
    streams = tile_streams(pm, Tiling.of_extent(lo, hi, zoom=1))
    assert len(streams) == 4
    with pytest.raises(StitchError, match="goes on into tile 1/1/1, which is not given"):
        stitched(streams[:-1])
    wedge = shapely.Polygon([(0, 0), (20, 0), (20, 7)])
    pm = build_from_polygons([shapely.box(0, 0, 20, 20).difference(wedge), wedge])
    lo, hi = extent(pm)
    streams = tile_streams(pm, Tiling.of_extent(lo, hi, zoom=1))
    assert_same(stitched(streams), whole_features(pmcdt.encode(pm)))
    with pytest.raises(StitchError):
        stitched(streams[1:])


def test_a_feature_crossing_a_tile_line_at_its_own_vertices_only():
    """A diamond whose corners lie on the tile line: no cut node, yet the tile's border splits
    it; without the neighbour the stitch must say so (regression: it gave half a diamond)."""
    diamond = shapely.Polygon([(10, 0), (20, 10), (10, 20), (0, 10)])
    pm = build_from_polygons([diamond, shapely.box(0, 0, 20, 20).difference(diamond)])
    o = pm.points.min(axis=0)
    tiling = Tiling((int(o[0]), int(o[1])), 10, 1)  # the line x = 10 through two corners
    streams = tile_streams(pm, tiling)
    assert_same(stitched(streams), whole_features(pmcdt.encode(pm)))
    left = [s for s in streams if pmcdt.decode(s).tile["x"] == 0]
    with pytest.raises(StitchError, match="which is not given"):
        stitched(left)


def test_tiles_of_the_bundled_map_stitch_to_the_whole_map(tmp_path):
    """`pmcdt.tiles` end to end (partition by batches, per-tile builds, folder layout)."""
    from importlib import resources

    src = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    res = tiles(src, tmp_path / "nl", zoom=2, layer="gm_features", scheduler="inline",
                batch_size=100)
    meta = json.loads((tmp_path / "nl" / "tiles.json").read_text())
    files = sorted(glob.glob(str(tmp_path / "nl" / "2" / "*" / "*.pmcdt")))
    assert len(files) == len(res.tiles) == len(meta["tiles"]) > 4
    for z, x, y in meta["tiles"]:
        dm = pmcdt.decode((tmp_path / "nl" / str(z) / str(x) / f"{y}.pmcdt").read_bytes())
        assert (dm.tile["z"], dm.tile["x"], dm.tile["y"]) == (z, x, y)
    grid_stitched = stitched([open(f, "rb").read() for f in files])
    assert_same(grid_stitched, whole_features(pmcdt.encode(src, layer="gm_features")))
    ids, geoms, props = stitch([open(f, "rb").read() for f in files])
    whole = pmcdt.decode(pmcdt.encode(src, layer="gm_features")).to_geodataframe()
    by_id = dict(zip(whole["id"], whole.geometry))
    assert all(shapely.equals(by_id[i], g) for i, g in zip(ids, geoms))
    assert props[0] and set(props[0]) <= set(whole.columns)


def test_tiles_of_a_sloppy_map_match_its_whole_build(tmp_path, data_dir):
    """Snap rounding reaches beyond a tile: each tile builds with every feature near the
    features it holds, and every tile is noded as the whole map is."""
    src = data_dir / "synthetic" / "sloppy-sids2.geojson"
    tiles(src, tmp_path / "t", zoom=3, scheduler="inline")
    files = glob.glob(str(tmp_path / "t" / "3" / "*" / "*.pmcdt"))
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(src)))


def test_tiling_boxes_and_options():
    t = Tiling.of_extent((0, 0), (1000, 10), tile_size=100)
    assert t.zoom == 4 and t.count * t.size >= 1000
    assert t.box(1, 0)[0] == t.box(0, 0)[2]  # neighbours share their line
    k, x, y = t.touching(np.array([[100.0, 0.0, 100.0, 5.0]]), margin=0)
    assert sorted(zip(x.tolist(), y.tolist())) == [(0, 0), (1, 0)]
    with pytest.raises(ValueError, match="one of zoom and tile_size"):
        Tiling.of_extent((0, 0), (10, 10))
    with pytest.raises(ValueError, match="at least 2 cells"):
        Tiling.of_extent((0, 0), (10, 10), tile_size=1)


def test_cli_tiles_writes_the_folder_and_refuses_a_foreign_one(tmp_path, capsys):
    from importlib import resources

    from pmcdt.cli import main

    src = str(resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json")
    out = tmp_path / "t"
    assert main(["tiles", src, "--object", "gm_features", "-o", str(out), "--zoom", "1",
                 "--scheduler", "inline"]) == 0
    assert "352 features in 4 tiles of zoom 1" in capsys.readouterr().out
    assert len(glob.glob(str(out / "1" / "*" / "*.pmcdt"))) == 4
    # Written again at another zoom: the old tiles are replaced, not mixed in.
    assert main(["tiles", src, "--object", "gm_features", "-o", str(out), "--zoom", "0",
                 "--scheduler", "inline"]) == 0
    assert not (out / "1").exists() and (out / "0" / "0" / "0.pmcdt").is_file()
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    assert main(["tiles", src, "--object", "gm_features", "-o", str(tmp_path / "other"),
                 "--zoom", "1", "--scheduler", "inline"]) == 2
    assert "not empty" in capsys.readouterr().err
    assert main(["tiles", src, "--object", "gm_features", "-o", str(out), "--zoom", "1",
                 "--snap", "1"]) == 2
    assert "--snap is not available for tiles" in capsys.readouterr().err


def test_archive_holds_the_same_tiles_with_random_access(tmp_path):
    from importlib import resources

    from pmcdt.codec.archive import Archive, ArchiveError
    from pmcdt.tiles.store import TileStore

    src = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    tiles(src, tmp_path / "f", zoom=2, layer="gm_features", scheduler="inline")
    res = tiles(src, tmp_path / "nl.pmtiles", zoom=2, layer="gm_features", scheduler="inline",
                archive=True)
    folder, arch = TileStore(tmp_path / "f"), TileStore(tmp_path / "nl.pmtiles")
    assert sorted(folder.tiles()) == sorted(arch.tiles()) and len(arch.tiles()) == len(res.tiles)
    for t in folder.tiles():
        assert folder.tile(*t) == arch.tile(*t)
    assert arch.tile(2, 99, 99) is None and (2, 99, 99) not in arch
    assert arch.metadata["tiling"] == folder.metadata["tiling"]
    assert_same(stitched([arch.tile(*t) for t in arch.tiles()]),
                whole_features(pmcdt.encode(src, layer="gm_features")))
    data = bytearray((tmp_path / "nl.pmtiles").read_bytes())
    data[40] ^= 1  # inside the metadata: the header CRC no longer matches
    (tmp_path / "bad.pmtiles").write_bytes(bytes(data))
    with pytest.raises(ArchiveError, match="CRC"):
        Archive(tmp_path / "bad.pmtiles")
    (tmp_path / "short.pmtiles").write_bytes(bytes(data[:60]))
    with pytest.raises(ArchiveError, match="runs past the end"):
        Archive(tmp_path / "short.pmtiles")


def test_serve_tiles_and_client_stitches_a_bbox(tmp_path):
    """`pmcdt serve` on an archive: tile routes, bbox answered by the tiles it touches, and
    `Client.tiled_map` fetching the tiles (and the neighbours its features need)."""
    from importlib import resources

    from starlette.testclient import TestClient

    from pmcdt.server.app import create_app

    src = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    tiles(src, tmp_path / "nl.pmtiles", zoom=2, layer="gm_features", scheduler="inline",
          archive=True)
    app = create_app([tmp_path / "nl.pmtiles"], precompute=False)
    with TestClient(app) as http:
        meta = http.get("/collections/nl/tiles").json()
        assert meta["numberOfTiles"] == len(meta["tiles"]) > 4
        t = meta["tiles"][0]
        r = http.get(f"/collections/nl/tiles/{t['z']}/{t['x']}/{t['y']}")
        assert r.status_code == 200 and r.headers["content-type"] == pmcdt.codec.MEDIA_TYPE
        assert http.get(f"/collections/nl/tiles/{t['z']}/{t['x']}/{t['y']}",
                        headers={"If-None-Match": r.headers["etag"]}).status_code == 304
        assert http.get("/collections/nl/tiles/2/99/99").status_code == 404
        assert http.get("/collections/nope/tiles").status_code == 404
        from starlette.routing import Route

        doc = http.get("/api").json()
        assert set(doc["paths"]) == {
            rt.path.replace("{cid}", "{collectionId}").replace("{fid}", "{featureId}")
            for rt in app.routes if isinstance(rt, Route)}
        small = http.get("/collections/nl/tiles", params={"bbox": "5.0,52.0,5.1,52.1"}).json()
        assert 1 <= len(small["tiles"]) < len(meta["tiles"])

    import pmcdt.client as client_mod

    class Local(client_mod.Client):  # the same client over the in-process app
        def __init__(self):
            super().__init__("http://testserver")
            self._http = TestClient(app)

    with Local() as c:
        gdf = c.tiled_map("nl", bbox=(5.0, 52.0, 5.1, 52.1))
    whole = pmcdt.decode(pmcdt.encode(src, layer="gm_features")).to_geodataframe()
    by_id = dict(zip(whole["id"], whole.geometry))
    assert len(gdf) >= 1
    for fid, g in zip(gdf["id"], gdf.geometry):
        assert shapely.equals(g, by_id[fid]), fid


def test_a_tiled_map_is_a_collection_answering_items_and_map_from_its_tiles(tmp_path):
    """A tiled map is listed in /collections; items?bbox= gives the features of the tiles the
    bbox touches, whole and exact (stitched, the neighbours they need fetched), and
    map?bbox= a stream of them clipped to the bbox, on the tiled map's grid."""
    from importlib import resources

    from starlette.testclient import TestClient

    from pmcdt.server.app import create_app

    src = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    tiles(src, tmp_path / "nl.pmtiles", zoom=2, layer="gm_features", scheduler="inline",
          archive=True)
    whole = pmcdt.decode(pmcdt.encode(src, layer="gm_features")).to_geodataframe()
    by_id = dict(zip(whole["id"].astype(str), whole.geometry))
    bbox = "5.0,52.0,5.1,52.1"
    app = create_app([src, tmp_path / "nl.pmtiles"], precompute=False)
    with TestClient(app) as http:
        ids = [c["id"] for c in http.get("/collections").json()["collections"]]
        assert "nl" in ids and "gm_features" in ids
        doc = http.get("/collections/nl").json()
        assert {"items", "tiles"} <= {k["rel"] for k in doc["links"]}
        items = http.get("/collections/nl/items", params={"bbox": bbox, "limit": 1000}).json()
        plain = http.get("/collections/gm_features/items",
                         params={"bbox": bbox, "limit": 1000}).json()
        assert items["numberMatched"] == plain["numberMatched"] >= 1
        props = {f["id"]: f["properties"] for f in plain["features"]}
        assert {f["id"] for f in items["features"]} == set(props)
        for f in items["features"]:
            g = shapely.geometry.shape(f["geometry"])
            assert shapely.equals(g, by_id[str(f["id"])]), f["id"]
            assert f["properties"] == props[f["id"]] and f["properties"]
        one = items["features"][0]["id"]
        assert http.get(f"/collections/nl/items/{one}").json()["id"] == one
        r = http.get("/collections/nl/map", params={"bbox": bbox})
        assert r.status_code == 200 and r.headers["content-type"] == pmcdt.codec.MEDIA_TYPE
        clipped = pmcdt.decode(r.content)
        ref = pmcdt.decode(http.get("/collections/gm_features/map",
                                    params={"bbox": bbox}).content)
        assert clipped.grid.origin == ref.grid.origin and clipped.grid.scale == ref.grid.scale
        assert sorted(f["id"] for f in clipped.features) == sorted(
            f["id"] for f in ref.features)
        assert_same(whole_features(r.content), whole_features(
            http.get("/collections/gm_features/map", params={"bbox": bbox}).content))
        assert http.get("/collections/nl/items", params={"bbox": "1,2,3"}).status_code == 400


def test_geoparquet_is_read_by_row_groups(tmp_path, data_dir):
    """A GeoParquet file goes in by row groups (each a batch) and gives the same tiles."""
    import geopandas as gpd

    from pmcdt.io.gdal import crs_string
    from pmcdt.tiles.partition import batches

    src = data_dir / "synthetic" / "voronoi.geojson"
    gdf = gpd.read_file(src)
    gdf.to_parquet(tmp_path / "v.parquet", row_group_size=700)
    refs = batches(tmp_path / "v.parquet")
    assert len(refs) == -(-len(gdf) // 700) and refs[1].start == 700
    lay = refs[1].read()
    assert len(lay) == 700 and lay.crs == crs_string(gdf.crs) == "EPSG:4326"
    tiles(tmp_path / "v.parquet", tmp_path / "t", zoom=2, scheduler="inline")
    files = glob.glob(str(tmp_path / "t" / "2" / "*" / "*.pmcdt"))
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(src)))


@settings(max_examples=examples(60))
@given(st.integers(0, 2**32 - 1), st.integers(3, 40), st.floats(0.2, 1.0))
def test_face_sides_equal_geos_polygonize_on_random_noded_graphs(seed, n, keep):
    """The compiled faces of a segment graph (a random subset of Delaunay edges: noded, with
    dangles, cut edges, holes and faces open to the outside) are the faces GEOS polygonize
    finds: the same sides up to the faces' numbering, and the same areas."""
    from reference_build import polygonize_segments

    from pmcdt.tiles.faces import face_sides

    rng = np.random.default_rng(seed)
    pts = np.unique(rng.integers(0, 30, size=(n, 2)), axis=0)
    edges = pmcdt.delaunay_edges(pts).astype(np.int64)
    seg = edges[rng.random(len(edges)) < keep]
    area2, side = face_sides(pts, seg)
    faces, ref = polygonize_segments(pts, seg)
    assert len(area2) == len(faces)
    assert np.array_equal(side < 0, ref < 0)
    pairs = np.unique(np.stack([side[side >= 0], ref[ref >= 0]], axis=1), axis=0)
    assert len(np.unique(pairs[:, 0])) == len(pairs) == len(np.unique(pairs[:, 1]))
    assert np.array_equal(area2[pairs[:, 0]] / 2, shapely.area(faces[pairs[:, 1]]))


def _archive_parts(data: bytes):
    """An archive's header fields, metadata, directory entries and tile bytes."""
    import struct

    head = struct.unpack_from("<8sHHIQI", data)
    n, meta_len = head[3], head[5]
    meta = data[28:28 + meta_len]
    entries = [list(struct.unpack_from("<QQI", data, 28 + meta_len + 20 * i)) for i in range(n)]
    return list(head), meta, entries, data[head[4]:]


def _archive(head, meta, entries, body) -> bytes:
    """Archive bytes from parts, the CRC recomputed (so only the lie itself is wrong)."""
    import struct
    import zlib

    front = struct.pack("<8sHHIQI", *head) + meta + b"".join(
        struct.pack("<QQI", *e) for e in entries)
    return front + struct.pack("<I", zlib.crc32(front)) + body


def test_hostile_tile_archives_are_rejected_naming_the_byte(tmp_path):
    """Archives with valid CRCs whose fields lie: each is refused with one line naming the
    byte (or the tile and its byte), before anything of a lied size is allocated."""
    from importlib import resources

    from pmcdt.tiles.store import TileStore

    src = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    tiles(src, tmp_path / "nl.pmtiles", zoom=1, layer="gm_features", scheduler="inline",
          archive=True)
    good = (tmp_path / "nl.pmtiles").read_bytes()
    head, meta, entries, body = _archive_parts(good)
    assert _archive(head, meta, entries, body) == good
    D = head[4]

    def moved(delta):  # entries shifted by a change of the front's length
        return [[k, off + delta, n] for k, off, n in entries]

    def with_meta(m: bytes):
        h = list(head)
        h[5], h[4] = len(m), D + len(m) - len(meta)
        return _archive(h, m, moved(len(m) - len(meta)), body)

    meta_obj = json.loads(meta)
    cases = {
        "magic": (b"\x89PMX" + good[4:], "bytes 0-7"),
        "version": (_archive(head[:1] + [2] + head[2:], meta, entries, body), "byte 8"),
        "flags": (_archive(head[:2] + [1] + head[3:], meta, entries, body), "byte 10"),
        "tiles": (_archive(head[:3] + [2**32 - 1] + head[4:], meta, entries, body),
                  "bytes 12-27"),
        "offset": (_archive(head[:4] + [D + 1] + head[5:], meta, entries, body), "byte 16"),
        "json": (with_meta(b"{not json}"), "byte 28"),
        "nan": (with_meta(b'{"format": NaN}'), "byte 28"),
        "list": (with_meta(b"[1, 2]"), "byte 28"),
        "tiling": (with_meta(json.dumps({**meta_obj, "tiling": {"size": 1}}).encode()),
                   "byte 28"),
        "grid": (with_meta(json.dumps({**meta_obj, "grid": {**meta_obj["grid"],
                                                             "scale": [0, 1]}}).encode()),
                 "byte 28"),
        "zoom": (with_meta(json.dumps({**meta_obj, "tiling": {**meta_obj["tiling"],
                                                               "zoom": 0}}).encode()),
                 "byte 28"),
        "key": (_archive(head, meta, [[(30 << 58), *entries[0][1:]], *entries[1:]], body),
                f"directory entry 0 (byte {28 + len(meta)})"),
        "order": (_archive(head, meta, [[entries[1][0], *entries[0][1:]],
                                        [entries[0][0], *entries[1][1:]], *entries[2:]], body),
                  f"directory entry 1 (byte {28 + len(meta) + 20})"),
        "gap": (_archive(head, meta, [entries[0], [entries[1][0], entries[1][1] + 1,
                                                   entries[1][2]], *entries[2:]], body),
                "directory entry 1"),
        "after": (good + b"\0", f"byte {len(good)}"),
    }
    for name, (data, where) in cases.items():
        (tmp_path / f"{name}.pmtiles").write_bytes(data)
        with pytest.raises(ValueError) as e:
            TileStore(tmp_path / f"{name}.pmtiles")
        msg = str(e.value)
        assert where in msg and "\n" not in msg, (name, msg)

    # Two tiles' streams swapped in place: each is a valid stream, of another tile.
    (k0, o0, n0), (k1, _o1, n1) = entries[0], entries[1]
    swapped = body[n0:n0 + n1] + body[:n0] + body[n0 + n1:]
    (tmp_path / "swap.pmtiles").write_bytes(_archive(
        head, meta, [[k0, o0, n1], [k1, o0 + n1, n0], *entries[2:]], swapped))
    store = TileStore(tmp_path / "swap.pmtiles")
    z, x, y = store.tiles()[0]
    with pytest.raises(ValueError, match=f"tile {z}/{x}/{y} \\(byte {o0}\\) is not that tile"):
        store.decoded(z, x, y)
    # A tile whose stream is corrupt: the decoder's error, with the tile and its byte.
    broken = bytearray(good)
    broken[D + 20] ^= 0xFF
    (tmp_path / "broken.pmtiles").write_bytes(bytes(broken))
    store = TileStore(tmp_path / "broken.pmtiles")
    with pytest.raises(ValueError, match=f"tile {z}/{x}/{y} \\(byte {D}\\): "):
        store.decoded(z, x, y)


def test_a_feature_spanning_every_tile_does_not_pull_the_map_into_each_build(tmp_path):
    """A frame around the whole map (one feature touching every tile, its outline of many
    short segments) and a lattice of parcels inside: each tile's build takes the features
    near the segments that touch it, not every feature near any part of the frame, and the
    stitched tiles are still exactly the whole map."""
    import geopandas as gpd

    n, cell = 16, 10
    parcels = [shapely.box(x * cell, y * cell, (x + 1) * cell, (y + 1) * cell)
               for x in range(n) for y in range(n)]
    side = n * cell
    t = np.linspace(0, 1, 4 * n, endpoint=False)
    outline = np.concatenate([np.column_stack([t * (side + 20) - 10, np.full_like(t, -10)]),
                              np.column_stack([np.full_like(t, side + 10), t * (side + 20) - 10]),
                              np.column_stack([side + 10 - t * (side + 20),
                                               np.full_like(t, side + 10)]),
                              np.column_stack([np.full_like(t, -10),
                                               side + 10 - t * (side + 20)])])
    frame = shapely.Polygon(outline, [shapely.box(0, 0, side, side).exterior.coords])
    gdf = gpd.GeoDataFrame({"pid": np.arange(len(parcels) + 1)}, geometry=[frame, *parcels])
    res = tiles(gdf, tmp_path / "t", zoom=2, id_field="pid", scheduler="inline")
    assert len(res.tiles) == 16
    assert max(r["rows"] for r in res.tiles) < 0.5 * len(gdf), [r["rows"] for r in res.tiles]
    files = glob.glob(str(tmp_path / "t" / "2" / "*" / "*.pmcdt"))
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(gdf, id_field="pid")))


def test_a_tile_inside_one_feature_touched_by_none_of_its_segments_is_built(tmp_path):
    """The middle tiles of a large square lie inside it, away from every segment: their reach
    is their own box, and they hold the square's piece (stitched: the whole square)."""
    import geopandas as gpd

    small = shapely.box(2, 2, 6, 6)
    big = shapely.box(0, 0, 100, 100).difference(small)
    gdf = gpd.GeoDataFrame({"pid": [1, 2]}, geometry=[big, small])
    res = tiles(gdf, tmp_path / "t", zoom=2, id_field="pid", scheduler="inline")
    assert len(res.tiles) == 16
    files = glob.glob(str(tmp_path / "t" / "2" / "*" / "*.pmcdt"))
    assert_same(stitched([open(f, "rb").read() for f in files]),
                whole_features(pmcdt.encode(gdf, id_field="pid")))


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.integers(2, 5))
def test_merged_faces_are_the_faces_of_the_segments_left(seed, n):
    """Taking segments out of a noded graph merges the faces beside them: the cut's shortcut
    gives `face_sides` of the segments left, up to the faces' numbering."""
    from pmcdt.tiles.cut import _merged_faces
    from pmcdt.tiles.faces import face_sides

    rng = np.random.default_rng(seed)
    g = np.arange(n + 1)
    pts = np.array([(x, y) for x in g for y in g], dtype=np.int64) * 2
    idx = {tuple(p): k for k, p in enumerate((pts // 2).tolist())}
    seg = [(idx[x, y], idx[x + 1, y]) for x in range(n) for y in range(n + 1)]
    seg += [(idx[x, y], idx[x, y + 1]) for x in range(n + 1) for y in range(n)]
    seg = np.array(seg, dtype=np.int64)
    area2, side = face_sides(pts, seg)
    keep = rng.random(len(seg)) < 0.6
    got_area, got_side = _merged_faces(area2, side, keep)
    want_area, want_side = face_sides(pts, seg[keep])
    assert sorted(got_area.tolist()) == sorted(want_area.tolist())
    # The same partition of the kept segments' sides into faces.
    pairs = set(zip(got_side.ravel().tolist(), want_side.ravel().tolist()))
    assert len(pairs) == len({a for a, _ in pairs}) == len({b for _, b in pairs})
    assert all((a < 0) == (b < 0) for a, b in pairs)
