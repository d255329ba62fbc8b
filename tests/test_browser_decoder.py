"""The browser decoder (web/pmcdt.js, run in node) against the Python decoder.

Streams of the synthetic triangulated maps of test_codec.make_map, in both
profiles, random and grid-like (many exactly cocircular quads) point sets,
small and 30-bit coordinates, are decoded by both; the JavaScript decoder must
produce the same nodes (stream order), the same triangles (as a set), the same
face per triangle, the same edges and map-edge bits and the same features.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from test_codec import make_map

from pmcdt.codec import StreamError, decode, encode

WEB = Path(__file__).resolve().parents[1] / "web"

# (seed, n, span, density, n_steiner): random sets, dense grids (exactly
# cocircular quads everywhere), a nearly full 8 x 8 grid, 30-bit coordinates.
MAPS = [
    (0, 300, 200, 0.3, 0),
    (1, 2000, 5000, 0.3, 0),
    (2, 800, 30, 0.3, 0),
    (3, 1500, 40, 0.05, 0),
    (4, 400, 2**30, 0.3, 0),
    (5, 200, 8, 0.8, 0),
    (6, 600, 25, 0.3, 40),
]


def _run(cmd: list[str], timeout: float) -> subprocess.CompletedProcess:
    return subprocess.run(cmd, cwd=WEB, capture_output=True, text=True, timeout=timeout)


@pytest.fixture(scope="module")
def web() -> Path:
    """web/ with its node_modules and vendored copies in place."""
    if shutil.which("node") is None or shutil.which("npm") is None:
        pytest.skip("node and npm are required for the browser decoder tests")
    if not (WEB / "node_modules").is_dir():
        r = _run(["npm", "ci", "--no-audit", "--no-fund"], timeout=600)
        assert r.returncode == 0, f"npm ci failed:\n{r.stdout}\n{r.stderr}"
    if not (WEB / "vendor" / "robust-predicates" / "incircle.js").is_file():
        r = _run(["npm", "run", "vendor"], timeout=120)
        assert r.returncode == 0, f"npm run vendor failed:\n{r.stderr}"
    return WEB


def js_decode(paths: list[Path], errors_only: bool = False) -> list[dict]:
    cmd = ["node", str(WEB / "tools" / "decode_json.js"), *map(str, paths)]
    if errors_only:
        cmd.append("--errors-only")
    r = _run(cmd, timeout=300)
    assert r.returncode == 0, f"node failed:\n{r.stderr}"
    return [json.loads(line) for line in r.stdout.splitlines()]


def triangle_faces(triangles, faces) -> dict:
    tri = np.asarray(triangles).reshape(-1, 3)
    return {tuple(sorted(t)): int(f) for t, f in zip(tri.tolist(), np.asarray(faces).tolist())}


@pytest.fixture(scope="module")
def streams(web, tmp_path_factory) -> list[tuple[str, bytes, Path]]:
    out = tmp_path_factory.mktemp("streams")
    cases = []
    for seed, n, span, density, n_steiner in MAPS:
        tm = make_map(seed, n=n, span=span, density=density, n_steiner=n_steiner)
        for profile in ("compact", "paper"):
            data = encode(tm, profile)
            path = out / f"map{seed}-{profile}.pmcdt"
            path.write_bytes(data)
            cases.append((f"seed {seed} {profile}", data, path))
    return cases


@pytest.fixture(scope="module")
def map_streams(web, tmp_path_factory) -> list[tuple[str, bytes, Path]]:
    """Streams of every shared map, both profiles (the thin-corridor ones with a budget, so
    with explicit constraints)."""
    import warnings

    from test_pipeline import BUDGET, BUDGET_MAPS, DATA, MAPS

    from pmcdt.embed import embed
    from pmcdt.pipeline import planar_map_of, resolve_budget, triangulate

    out = tmp_path_factory.mktemp("map-streams")
    cases = []
    for path, opts in MAPS + BUDGET_MAPS:  # thin corridors: constrained streams
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            pm = planar_map_of(DATA / path, on_error="warn", **opts)
        budget = BUDGET if (path, opts) in BUDGET_MAPS else None
        tm = embed(pm, triangulate(pm, budget=budget))
        # The default compact stream: every non-Delaunay segment a constraint.
        hybrid = embed(pm, triangulate(pm, budget=resolve_budget("auto", "compact")))
        for name, t, profile in (("compact", tm, "compact"), ("paper", tm, "paper"),
                                 ("hybrid", hybrid, "compact")):
            data = encode(t, profile)
            p = out / f"{Path(path).stem}-{name}.pmcdt"
            p.write_bytes(data)
            cases.append((f"{path} {name}", data, p))
    return cases


def test_browser_decoder_equals_python_decoder_on_every_shared_map(map_streams):
    check_against_python(map_streams)


def test_browser_decoder_equals_python_decoder(streams):
    check_against_python(streams)


def check_against_python(streams):
    results = js_decode([p for _, _, p in streams])
    assert len(results) == len(streams)
    for (name, data, _), got in zip(streams, results):
        assert got["ok"], f"{name}: {got}"
        ref = decode(data, _stream_order=True)
        assert got["points"] == ref.points.reshape(-1).tolist(), name
        assert got["nOriginal"] == ref.n_original, name
        want = triangle_faces(ref.triangles, ref.triangle_face)
        have = triangle_faces(got["triangles"], got["triangleFace"])
        assert len(have) == len(got["triangles"]) // 3, f"{name}: repeated triangles"
        assert have == want, name
        assert got["edges"] == ref.edges.reshape(-1).tolist(), name
        assert got["edgeIsMap"] == ref.edge_is_map.astype(int).tolist(), name
        assert got["features"] == ref.features, name
        # Triangles are counter-clockwise.
        P = ref.points.astype(np.int64)
        t = np.asarray(got["triangles"], dtype=np.int64).reshape(-1, 3)
        a, b, c = P[t[:, 0]], P[t[:, 1]], P[t[:, 2]]
        o = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
        assert (o > 0).all(), name


def random_partition(seed: int):
    """A map nobody has seen: Voronoi cells of random sites (near-coincident pairs: thin cells
    whose borders are constraints), or sheared parcels on a lattice (many cocircular
    vertices: the canonical tie-break and the constraints together), on a coarse grid."""
    import geopandas as gpd
    import shapely

    rng = np.random.default_rng(seed)
    box = shapely.box(0, 0, 100, 100)
    if seed % 2:
        sites = rng.random((60, 2)) * 100
        sites[:15] = sites[45:] + rng.normal(0, 0.4, (15, 2))
        cells = shapely.voronoi_polygons(shapely.MultiPoint(sites), extend_to=box)
        polys = [shapely.intersection(c, box) for c in shapely.get_parts(cells)]
    else:
        # Parcels of a lattice sheared by a random integer slope: every vertex is a lattice
        # point, so many quadruples are cocircular.
        k = int(rng.integers(1, 9))  # steep shears: thin parcels, non-Delaunay sides
        polys = [shapely.Polygon([(i * 6 + k * j, j * 4), (i * 6 + 6 + k * j, j * 4),
                                  (i * 6 + 6 + k * (j + 1), j * 4 + 4),
                                  (i * 6 + k * (j + 1), j * 4 + 4)])
                 for i in range(12) for j in range(12) if rng.random() < 0.9]
    polys = [p for p in polys if not p.is_empty and p.area > 1e-3]
    return gpd.GeoDataFrame({"name": [f"p{i}" for i in range(len(polys))]}, geometry=polys)


def test_browser_decoder_equals_python_decoder_on_random_partitions(web, tmp_path):
    import pmcdt

    cases = []
    for seed in range(10):
        pm = pmcdt.read(random_partition(seed), precision=0.25, on_error="warn")
        for profile in ("compact", "paper"):
            data = pmcdt.encode(pm, profile=profile)
            path = tmp_path / f"random{seed}-{profile}.pmcdt"
            path.write_bytes(data)
            cases.append((f"random partition {seed} {profile}", data, path))
    n_constrained = sum(decode(d).constraints.shape[0] > 0 for _, d, _ in cases)
    assert n_constrained >= 5  # the hybrid path is exercised, not only plain Delaunay
    check_against_python(cases)


def test_browser_decoder_reads_the_same_awkward_attributes(web, tmp_path):
    """Infinities, integers beyond 2^53, dates and bytes: valid JSON, identical values."""
    from test_attributes import awkward_frame

    import pmcdt

    data = pmcdt.encode(awkward_frame(), precision=0.5)
    path = tmp_path / "awkward.pmcdt"
    path.write_bytes(data)
    (got,) = js_decode([path])
    assert got["ok"], got
    ref = decode(data)
    assert got["features"] == ref.features
    assert got["columnTypes"] == ref.column_types and "int" in ref.column_types.values()


def test_grid_streams_really_are_degenerate():
    """The grid maps above exercise the perturbation: many exactly cocircular quads."""
    tm = make_map(5, n=200, span=8)
    P = tm.points.astype(object)
    tri = np.asarray(tm.triangles)
    cocircular = 0
    for t in tri.tolist():
        (ax, ay), (bx, by), (cx, cy) = (P[v] for v in t)
        for dx, dy in P.tolist():
            if (dx, dy) in ((ax, ay), (bx, by), (cx, cy)):
                continue
            rows = [(x - dx, y - dy) for x, y in ((ax, ay), (bx, by), (cx, cy))]
            m = [(u, v, u * u + v * v) for u, v in rows]
            det = (m[0][0] * (m[1][1] * m[2][2] - m[2][1] * m[1][2])
                   - m[0][1] * (m[1][0] * m[2][2] - m[2][0] * m[1][2])
                   + m[0][2] * (m[1][0] * m[2][1] - m[2][0] * m[1][1]))
            cocircular += det == 0
    assert cocircular > 20


@pytest.mark.parametrize("profile", ["compact", "paper"])
def test_every_flipped_byte_makes_the_browser_decoder_throw(web, tmp_path, profile):
    data = encode(make_map(9, n=30, span=50), profile)
    paths, sections = [], []
    for i in range(len(data)):
        bad = bytearray(data)
        bad[i] ^= 0xFF
        with pytest.raises(StreamError) as err:  # the reference rejects it too
            decode(bytes(bad))
        sections.append(err.value.section)
        p = tmp_path / f"flip{i}.pmcdt"
        p.write_bytes(bytes(bad))
        paths.append(p)
    results = js_decode(paths, errors_only=True)
    assert len(results) == len(data)
    for i, r in enumerate(results):
        assert not r["ok"], f"byte {i} flipped: decoded anyway"
        assert r["name"] == "StreamError" and r["section"], f"byte {i}: {r}"
        assert r["message"].startswith(f"pmcdt stream, section {r['section']}:"), r
        assert r["section"] == sections[i], f"byte {i}: {r}, Python names {sections[i]}"


def test_truncated_and_foreign_streams_name_the_section(web, tmp_path):
    data = encode(make_map(9, n=30, span=50), "compact")
    cases = {"empty": b"", "geojson": b'{"type": "FeatureCollection", "features": []}',
             "half": data[: len(data) // 2], "tail": data + b"\0"}
    paths = []
    for name, payload in cases.items():
        (tmp_path / f"{name}.pmcdt").write_bytes(payload)
        paths.append(tmp_path / f"{name}.pmcdt")
    got = {Path(r["file"]).stem: r["section"] for r in js_decode(paths, errors_only=True)}
    want = {}
    for name, payload in cases.items():
        with pytest.raises(StreamError) as err:
            decode(payload)
        want[name] = err.value.section
    assert got == want
    assert got["empty"] == "container" and got["geojson"] == "container" and got["tail"] == "END"
