"""The viewer refining on zoom (``#collection&levels``, web/src/refine.js) in chromium.

The page asks for the whole map's coarsest level, then only the refinements its view needs
(``map?from=K&level=L``, no bbox, nothing held fetched again); zoomed in, what it draws must
be the finest level: at points of the view away from every map edge the canvas shows the
colour of the feature the Python decoder finds there.  ``zoom=`` on ``/map`` names a level.
"""

from __future__ import annotations

import re
from urllib.parse import parse_qs, urlparse

import httpx
import numpy as np
import pytest
import shapely
from test_progressive import same_map
from test_viewer import COLLECTION, Page, chromium_context

from pmcdt.cli import demo_map_path
from pmcdt.codec import decode
from pmcdt.codec.progressive import open_progressive

PIXEL = """([x, y]) => { const c = document.getElementById('map'), r = devicePixelRatio,
    b = c.getBoundingClientRect();
    return Array.from(c.getContext('2d').getImageData(Math.round((x - b.left) * r),
        Math.round((y - b.top) * r), 1, 1).data.slice(0, 3)); }"""
# A CSS colour as the canvas paints it.
RGB = """(css) => { const c = document.createElement('canvas'), g = c.getContext('2d');
    c.width = c.height = 1; g.fillStyle = css; g.fillRect(0, 0, 1, 1);
    return Array.from(g.getImageData(0, 0, 1, 1).data.slice(0, 3)); }"""


@pytest.fixture(scope="module")
def live():
    from live import running

    from pmcdt.server import create_app
    from pmcdt.server.viewer import viewer_options

    app = create_app([demo_map_path()], precompute=False, **viewer_options())
    with running(app) as url:
        yield url, app


@pytest.fixture(scope="module")
def browser_context(tmp_path_factory):
    yield from chromium_context(tmp_path_factory.mktemp("chromium-levels"))


def feature_colour(feature_id) -> str:
    """The viewer's colour of a feature id (web/viewer.js featureColour: FNV-1a of the id)."""
    h = 0x811C9DC5
    for ch in str(feature_id):
        h = ((h ^ ord(ch)) * 0x01000193) & 0xFFFFFFFF
    return f"hsl({h % 360} {42 + (h >> 9) % 24}% {68 + (h >> 17) % 14}%)"


def features_at(dm, xy: np.ndarray) -> list:
    """The feature id at each grid point (None: no feature), from the decoded triangles."""
    P = dm.points.astype(np.float64)
    T = dm.triangles.astype(np.int64)
    a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    def side(p, q, x, y):
        return (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0])

    out = []
    for x, y in xy:
        inside = np.flatnonzero((side(a, b, x, y) >= 0) & (side(b, c, x, y) >= 0)
                                & (side(c, a, x, y) >= 0))
        f = int(dm.triangle_face[inside[0]]) if len(inside) else -1
        out.append(None if f < 0 else dm.features[f]["id"])
    return out


def level_requests(p: Page) -> list[dict]:
    return [{k: v[0] for k, v in parse_qs(urlparse(u).query).items()} for u in p.map_requests]


def test_zoom_names_a_level(live):
    base, app = live
    with httpx.Client(base_url=base, timeout=120) as http:
        url = f"/collections/{COLLECTION}/map"
        whole = http.get(url, params={"level": "99"})
        assert whole.status_code == 400 and "levels 0 to" in whole.text
        n = int(http.get(url, params={"level": "0"}).headers["Pmcdt-Levels"])
        tol = open_progressive(http.get(url, params={"level": str(n - 1)}).content).tolerances
        c = app.state.collections[COLLECTION]
        ext = max(c.extent_grid[2] - c.extent_grid[0], c.extent_grid[3] - c.extent_grid[1])
        for zoom in (0, 1, 3, 6, 20):
            r = http.get(url, params={"zoom": str(zoom)})
            assert r.status_code == 200
            got = open_progressive(r.content)
            pixel = ext / (256 * 2**zoom)
            want = next((k for k, t in enumerate(tol) if t <= 1.5 * pixel), n - 1)
            assert got.level == want, zoom
        assert http.get(url, params={"zoom": "20", "level": "1"}).status_code == 400
        assert http.get(url, params={"zoom": "x"}).status_code == 400
        r = http.get(url, params={"zoom": "20", "from": "0"})
        assert re.search(b"BASE", r.content[:20])  # refinements only


def test_viewer_fetches_only_refinements_as_it_zooms_in(browser_context, live):
    p = Page(browser_context, live[0])
    page = p.page
    try:
        p.open(f"{COLLECTION}&levels", wait=False)
        p.wait_streams(2)
        p.wait_idle()
        first = level_requests(p)
        assert first[0] == {"level": "0"}, first
        assert all("bbox" not in q for q in first)
        held = page.evaluate("pmcdtViewer.state.levels.pm.level")
        n = len(page.evaluate("pmcdtViewer.state.levels.pm.tolerances"))
        assert 1 <= held < n - 1  # the whole-map view needs a finer level than the first picture
        assert first[1:] == [{"from": "0", "level": str(held)}]
        # Zoom in (the wheel, at the view's centre) until the finest level is drawn.
        w, h = page.viewport_size["width"], page.viewport_size["height"]
        page.mouse.move(w * 0.55, h * 0.6)
        for _ in range(40):
            if page.evaluate("pmcdtViewer.state.levels.pm.level") == n - 1:
                break
            page.mouse.wheel(0, -300)
            page.wait_for_timeout(150)
            p.wait_idle()
        p.wait_idle()
        assert page.evaluate("pmcdtViewer.state.levels.pm.level") == n - 1
        steps = level_requests(p)[len(first):]
        assert steps and all("from" in q and "bbox" not in q for q in steps), steps
        # Each refinement starts where the last one ended: nothing is fetched twice.
        chain = [held] + [int(q["level"]) for q in steps]
        assert [int(q["from"]) for q in steps] == chain[:-1] and chain == sorted(set(chain))
        page.wait_for_timeout(300)
        check_pixels(p, live)
        assert p.console_errors == []
    finally:
        page.close()


def check_pixels(p: Page, live) -> None:
    """At points away from every map edge the canvas shows the finest level's feature."""
    page = p.page
    base = live[0]
    if page.is_checked("#show-edges"):  # triangle edges drawn over the faces: off
        page.uncheck("#show-edges")
        page.wait_for_timeout(200)
    with httpx.Client(base_url=base, timeout=120) as http:
        data = http.get(f"/collections/{COLLECTION}/map", params={"from": "0"}).content
        zero = http.get(f"/collections/{COLLECTION}/map", params={"level": "0"}).content
    pm = open_progressive(zero)
    coarse = pm.decoded()
    pm.refine(data)
    fine = pm.decoded()
    assert fine.level == len(pm.tolerances) - 1
    g = fine.grid
    w, h = page.viewport_size["width"], page.viewport_size["height"]
    ox, oy = np.asarray(g.origin, dtype=float)
    sx, sy = np.asarray(g.scale, dtype=float)
    ev = page.evaluate
    xs, ys = np.meshgrid(np.linspace(0.08 * w, 0.92 * w, 24), np.linspace(0.1 * h, 0.9 * h, 16))
    client = np.stack([xs.ravel(), ys.ravel()], axis=1)
    crs = np.array([ev(f"pmcdtViewer.clientToCrs({x}, {y})") for x, y in client])
    grid_xy = np.stack([(crs[:, 0] - ox) / sx, (crs[:, 1] - oy) / sy], axis=1)
    # One pixel in grid cells, and the distance of each point to the finest level's map edges.
    px = abs(ev(f"pmcdtViewer.clientToCrs({w / 2 + 1}, {h / 2})")[0]
             - ev(f"pmcdtViewer.clientToCrs({w / 2}, {h / 2})")[0]) / abs(sx)
    e = fine.edges[fine.edge_is_map]
    lines = shapely.multilinestrings(fine.points[e].astype(float))
    far = shapely.distance(shapely.points(grid_xy), lines) > 4 * px
    ids, old = features_at(fine, grid_xy), features_at(coarse, grid_xy)
    checked = changed = 0
    for k in np.flatnonzero(far):
        if ids[k] is None:
            continue
        got = ev(PIXEL, client[k].tolist())
        want = ev(RGB, feature_colour(ids[k]))
        assert np.abs(np.subtract(got, want)).max() <= 3, (client[k], ids[k], got, want)
        checked += 1
        changed += old[k] != ids[k]
    assert checked >= 60, checked
    assert changed >= 1  # somewhere the first picture showed another feature


def test_first_picture_then_finer_levels_equal_the_single_level_map(live):
    """What the viewer ends with (level 0 + refinements) is the map of the single stream."""
    base, _ = live
    with httpx.Client(base_url=base, timeout=120) as http:
        url = f"/collections/{COLLECTION}/map"
        pm = open_progressive(http.get(url, params={"level": "0"}).content)
        pm.refine(http.get(url, params={"from": "0"}).content)
        single = decode(http.get(url).content)
    same_map(pm.decoded(), single)
