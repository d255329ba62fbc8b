"""The viewer on a tiled map (a tile folder of `pmcdt tiles`, served by `pmcdt serve`).

The bundled Dutch municipalities cut into 4 x 4 tiles: the viewer must fetch the tiles that
cover the view (never the stitched /map), draw every municipality in its colour, show no seam
along the lines the tiles were cut on (a pixel on a cut line inside a municipality has the
colour of the face around it), find the municipality under the cursor in whichever tile holds
it, and fetch only the new tiles after a pan.
"""

from __future__ import annotations

import pytest
import test_viewer
from test_viewer import Page, _interior_point, chromium_context

from pmcdt.cli import demo_map_path


@pytest.fixture(scope="module")
def tiled(tmp_path_factory):
    """(base URL, collection id, tileset JSON, features): the tiled map served with the viewer."""
    from live import running

    from pmcdt.server import create_app
    from pmcdt.server.collections import load_collections
    from pmcdt.server.viewer import viewer_options
    from pmcdt.tiles import tiles

    out = tmp_path_factory.mktemp("tiles") / "nltiles"
    tiles(demo_map_path(), out, zoom=2, layer="gm_features", scheduler="inline", progress=False)
    app = create_app([out], precompute=False, **viewer_options())
    munis = load_collections([demo_map_path()])[test_viewer.COLLECTION]
    with running(app) as base:
        import httpx

        ts = httpx.get(f"{base}/collections/nltiles/tiles", timeout=30).json()
        yield base, "nltiles", ts, munis


@pytest.fixture(scope="module")
def context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory.mktemp("chromium-tiles"))


def _pixel(p, x: float, y: float) -> list[int]:
    return p.evaluate("""([x, y]) => { const c = document.getElementById('map'),
        r = devicePixelRatio, b = c.getBoundingClientRect();
        return Array.from(c.getContext('2d').getImageData(Math.round((x - b.left) * r),
            Math.round((y - b.top) * r), 1, 1).data.slice(0, 3)); }""", [x, y])


def test_viewer_draws_a_tiled_map_from_its_tiles(context, tiled):
    base, cid, ts, munis = tiled
    page = Page(context, base)
    tile_requests: list[str] = []
    page.page.on("request", lambda r: f"/collections/{cid}/tiles/" in r.url
                 and tile_requests.append(r.url))
    try:
        page.open(cid)
        page.wait_idle()
        p = page.page
        assert page.map_requests == [], page.map_requests  # no stitched map: the tiles
        p.uncheck("#show-edges")  # faces and map edges only: pixels of a face have its colour
        p.wait_for_timeout(200)
        view_tiles = page.state("viewTiles")
        assert len(view_tiles) >= 4 and len(tile_requests) == len(view_tiles), \
            (view_tiles, tile_requests)
        stats = p.inner_text("#stats")
        assert f"{len(view_tiles)} ({len(view_tiles)} fetched)" in stats, stats

        # Every municipality big enough on screen is drawn in its colour and found by hover.
        colours = p.evaluate("""() => { const out = {};
            for (const m of pmcdtViewer.state.tileMaps.values())
                m.d.features.forEach((f, k) => { out[String(f.id)] = m.colours[k]; });
            return out; }""")
        checked = 0
        for k in range(0, len(munis), 17):
            x, y, r = _interior_point(munis.geoms84[k])
            fid = munis.ids[k]
            cx, cy = p.evaluate(f"pmcdtViewer.crsToClient({x}, {y})")
            ex, ey = p.evaluate(f"pmcdtViewer.crsToClient({x + r}, {y})")
            if abs(ex - cx) < 5:
                continue
            hit = p.evaluate(f"pmcdtViewer.featureAt({cx}, {cy})")
            assert hit["face"] >= 0 and str(hit["id"]) == str(fid), (fid, hit)
            want = p.evaluate("""(css) => {
                const c = document.createElement('canvas').getContext('2d');
                c.fillStyle = css; c.fillRect(0, 0, 1, 1);
                return Array.from(c.getImageData(0, 0, 1, 1).data.slice(0, 3)); }""",
                              colours[str(fid)])
            got = _pixel(p, cx, cy)
            assert max(abs(a - b) for a, b in zip(got, want)) <= 3, (fid, got, want)
            checked += 1
        assert checked >= 8

        # No seam: along every cut line between two tiles of the view, a pixel on the line
        # inside a municipality has the colour of the face around it.
        g, t = ts["grid"], ts["tiling"]
        keys = {tuple(map(int, k.split("/")[1:])) for k in view_tiles}
        on_line = 0
        for (tx, ty) in keys:
            if (tx + 1, ty) not in keys:
                continue
            gx = t["origin"][0] + (tx + 1) * t["size"]
            y0 = t["origin"][1] + ty * t["size"]
            for j in range(1, 40):
                X = g["origin"][0] + gx * g["scale"][0]
                Y = g["origin"][1] + (y0 + j * t["size"] / 40) * g["scale"][1]
                sx, sy = p.evaluate(f"pmcdtViewer.crsToClient({X}, {Y})")
                row = [_pixel(p, sx + dx, sy) for dx in range(-6, 7)]
                off = row[:4] + row[-4:]  # 3 px or more away from the line
                if any(max(abs(a - b) for a, b in zip(q, off[0])) > 3 for q in off):
                    continue  # not one face around the line: a border or the coast is near
                ids = p.evaluate("""([x, y]) => { const out = new Set();  // every 1/4 px
                    for (let dx = -6; dx <= 6; dx += 0.25) {
                        for (let dy = -3; dy <= 3; dy += 0.25) {
                            out.add(String(pmcdtViewer.featureAt(x + dx, y + dy).id));
                        }
                    }
                    return [...out]; }""", [sx, sy])
                if len(ids) != 1 or ids == ["null"]:
                    continue  # a border near the line
                # (a cut line drawn as a map edge would be dark; anti-aliasing of the two
                # tiles' triangles meeting on the line may leave a unit or two of difference)
                near = row[4:-4]
                assert max(abs(a - b) for q in near for a, b in zip(q, off[0])) <= 6, \
                    (X, Y, near, off[0])
                on_line += 1
        assert on_line >= 10, on_line

        # Zoomed in (the tiles forgotten first): only the tiles of the view are fetched; then
        # a pan fetches those of the new view that it does not hold yet, each once.
        p.evaluate("pmcdtViewer.state.tileMaps.clear()")
        before, n = len(tile_requests), page.streams()
        for _ in range(6):
            p.mouse.move(450, 350)
            p.mouse.wheel(0, -240)
        page.wait_streams(n + 1)
        page.wait_idle()
        zoomed = tile_requests[before:]
        assert 0 < len(zoomed) == len(page.state("viewTiles")) < len(ts["tiles"]), zoomed
        before = len(tile_requests)
        for _ in range(4):  # westwards until the view reaches tiles not held
            n = page.streams()
            p.mouse.move(50, 350)
            p.mouse.down()
            p.mouse.move(850, 350, steps=5)
            p.mouse.up()
            page.wait_streams(n + 1)
            page.wait_idle()
            if len(tile_requests) > before:
                break
        panned = tile_requests[before:]
        assert panned and len(set(panned)) == len(panned) and not set(panned) & set(zoomed)
        held = {u.split("/tiles/")[1] for u in zoomed + panned}
        assert set(page.state("viewTiles")) <= held
        assert page.map_requests == []
        assert page.console_errors == []
    finally:
        page.page.close()


def test_tiled_map_is_listed_with_its_tiles_link(tiled):
    base, cid, ts, _munis = tiled
    import httpx

    docs = httpx.get(f"{base}/collections", timeout=30).json()["collections"]
    doc = next(d for d in docs if d["id"] == cid)
    link = next(lk for lk in doc["links"] if lk["rel"] == "tiles")
    assert link["href"].endswith(f"/collections/{cid}/tiles")
    x0, y0, x1, y1 = doc["extent"]["spatial"]["bbox"][0]
    assert 2 < x0 < 3.4 and 7.2 < x1 < 9 and 50 < y0 < 50.8 and 53.5 < y1 < 55  # NL, lon/lat
    assert ts["tiling"]["zoom"] == 2 and len(ts["tiles"]) == ts["numberOfTiles"]
