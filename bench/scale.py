"""Benchmark of big maps: `pmcdt encode` end to end against mapshaper, and the scaling curve.

Run from the repository root with the test environment (``make build``); mapshaper and
world-atlas come from the npm registry (``npm`` on PATH), into ``bench/.cache``::

    .venv/bin/python bench/scale.py                  # everything (long), writes docs/
    .venv/bin/python bench/scale.py --quick          # 10k parcels only, prints only
    .venv/bin/python bench/scale.py --sizes 10000,100000 --skip-cadastre

Inputs, generated here with fixed seeds:

- *countries-10m*: world-atlas 2.0.2's TopoJSON (``npm pack``); mapshaper reads the GeoJSON of
  the same features (written once by pmcdt's reader, not timed).
- *Voronoi parcels*: shapely Voronoi cells of seeded random points in a 10 km square, on a
  0.01 m grid, written as GeoPackage (pmcdt) and GeoJSON (mapshaper).
- *Synthetic cadastre*: Voronoi parcels of a jittered lattice, with straight streets left as gaps
  and a few sloppy borders (one neighbour's copy of a border moved by a few centimetres), in
  blocks so that generating 2,000,000 parcels needs little memory.

Each command runs in its own process under ``/usr/bin/time -v``: wall time and peak RSS (maximum
resident set size) of the whole command, reading and writing included.  Bytes per input vertex =
peak RSS / ring vertices read.
"""

from __future__ import annotations

import argparse
import json
import re
import subprocess
import sys
import tarfile
import time
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
    ROOT,
    command_line,
    cpu_model,
    git_revision,
    load_average,
    markdown_table,
    package_version,
    shared_machine_note,
    total_memory,
    utc_now,
    write_doc_section,
)

CACHE = ROOT / "bench" / ".cache"
MAPSHAPER = "mapshaper@0.8.14"
WORLD_ATLAS = "world-atlas@2.0.2"
SIDE = 10_000.0  # metres
GRID = 0.01      # metres
TIMEOUT = 1200   # seconds per command


# ------------------------------------------------------------------------------ inputs
def _npm(spec: str) -> Path:
    """Unpack an npm package into the cache (``npm pack``, then tar)."""
    name = spec.split("@")[0]
    out = CACHE / name
    if not out.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        tgz = subprocess.run(["npm", "pack", spec, "--silent"], cwd=CACHE, check=True,
                             capture_output=True, text=True).stdout.strip().splitlines()[-1]
        with tarfile.open(CACHE / tgz) as t:
            t.extractall(CACHE / f"{name}-unpacked", filter="data")
        (CACHE / f"{name}-unpacked" / "package").rename(out)
    return out


def mapshaper_bin() -> Path:
    """mapshaper installed with its dependencies in the cache."""
    d = CACHE / "mapshaper-install"
    exe = d / "node_modules" / ".bin" / "mapshaper"
    if not exe.exists():
        d.mkdir(parents=True, exist_ok=True)
        subprocess.run(["npm", "install", "--silent", "--no-audit", "--no-fund", "--prefix",
                        str(d), MAPSHAPER], check=True)
    return exe


def countries_10m() -> tuple[Path, Path]:
    topo = _npm(WORLD_ATLAS) / "countries-10m.json"
    gj = CACHE / "countries-10m.geojson"
    if not gj.exists():
        _write_geojson_from(topo, gj, layer="countries")
    return topo, gj


def _write_geojson_from(src: Path, dst: Path, layer: str | None = None) -> None:
    """The features of a source as GeoJSON (via pmcdt's reader, in CRS coordinates)."""
    import geopandas as gpd

    from pmcdt.io import read_layer

    lay = read_layer(src, layer)
    geoms = lay.geometries
    if lay.topo_grid is not None:
        t, s = np.asarray(lay.topo_grid.translate), np.asarray(lay.topo_grid.scale)
        geoms = shapely.transform(geoms, lambda c: c * s + t)
    cols = {k: v for k, v in lay.columns.items()}
    gpd.GeoDataFrame(cols, geometry=list(geoms)).to_file(dst, driver="GeoJSON")


def voronoi_parcels(n: int, seed: int = 1) -> np.ndarray:
    """Voronoi cells of n random points in the square, on the 0.01 m grid."""
    rng = np.random.default_rng(seed)
    pts = rng.random((n, 2)) * SIDE
    box = shapely.box(0, 0, SIDE, SIDE)
    cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(pts), extend_to=box))
    cells = shapely.intersection(cells, box)
    return shapely.set_precision(cells, GRID)


def snap_to_grid(geoms: np.ndarray) -> np.ndarray:
    """Coordinates rounded to the 0.01 m grid (no repair: what a GIS export writes)."""
    return shapely.transform(geoms, lambda c: np.round(c / GRID) * GRID)


def cadastre(n: int, seed: int = 2, block: int = 200):
    """Yield blocks of parcels: a jittered lattice's Voronoi cells, streets as gaps, a few
    sloppy borders.  About n parcels in all."""
    side = int(np.ceil(np.sqrt(n)))
    cell = SIDE * 10 / side  # a 100 km square at 2M parcels: ~70 m parcels
    street_every, street_w = 25, 0.15 * cell
    for bx in range(0, side, block):
        for by in range(0, side, block):
            i = np.arange(bx - 3, min(side, bx + block) + 3)
            j = np.arange(by - 3, min(side, by + block) + 3)
            ii, jj = np.meshgrid(i, j, indexing="ij")
            local = np.random.default_rng([seed, bx, by])
            jit = local.uniform(-0.35, 0.35, ii.shape + (2,))
            sites = (np.stack([ii, jj], -1) + 0.5 + jit) * cell
            inner = ((ii >= bx) & (ii < min(side, bx + block)) & (jj >= by) &
                     (jj < min(side, by + block)))
            cells = shapely.get_parts(shapely.voronoi_polygons(
                shapely.multipoints(sites.reshape(-1, 2))))
            centre = shapely.points(sites.reshape(-1, 2))
            tree = shapely.STRtree(cells)
            site_of = tree.query(centre, predicate="within")
            order = np.empty(len(cells), dtype=np.int64)
            order[site_of[1]] = site_of[0]
            keep_site = inner.reshape(-1)
            parcels = cells[keep_site[order]]
            # streets: every street_every lattice lines, a gap street_w wide
            x0, y0 = bx * cell, by * cell
            x1, y1 = min(side, bx + block) * cell, min(side, by + block) * cell
            streets = [shapely.box(k * street_every * cell - street_w / 2, y0 - cell,
                                   k * street_every * cell + street_w / 2, y1 + cell)
                       for k in range(int(x0 // (street_every * cell)),
                                      int(x1 // (street_every * cell)) + 2)]
            streets += [shapely.box(x0 - cell, k * street_every * cell - street_w / 2,
                                    x1 + cell, k * street_every * cell + street_w / 2)
                        for k in range(int(y0 // (street_every * cell)),
                                       int(y1 // (street_every * cell)) + 2)]
            hit = np.unique(shapely.STRtree(parcels).query(streets, predicate="intersects")[1])
            parcels[hit] = shapely.difference(parcels[hit], shapely.union_all(streets))
            parcels = snap_to_grid(parcels)
            # a few sloppy borders: one parcel in 500 moved by 3 cm
            sloppy = local.random(len(parcels)) < 0.002
            parcels[sloppy] = snap_to_grid(shapely.transform(parcels[sloppy], lambda c: c + 0.03))
            yield parcels[~shapely.is_empty(parcels)]


def write_parcels(path_gpkg: Path, path_geojson: Path | None, blocks) -> int:
    """Write parcel blocks to a GeoPackage (appending) and optionally GeoJSON; vertex count."""
    import geopandas as gpd

    n_done, verts = 0, 0
    for k, parcels in enumerate(blocks):
        ids = np.arange(n_done, n_done + len(parcels))
        df = gpd.GeoDataFrame({"id": ids}, geometry=list(parcels), crs="EPSG:3857")
        df.to_file(path_gpkg, driver="GPKG", mode="a" if k else "w", engine="pyogrio")
        if path_geojson is not None:
            df.to_file(path_geojson, driver="GeoJSON", mode="a" if k else "w", engine="pyogrio")
        n_done += len(parcels)
        verts += len(shapely.get_coordinates(parcels))
    return verts


def voronoi_inputs(n: int, with_geojson: bool) -> tuple[Path, Path | None, int]:
    gpkg = CACHE / f"voronoi-{n}.gpkg"
    gj = CACHE / f"voronoi-{n}.geojson" if with_geojson else None
    meta = CACHE / f"voronoi-{n}.json"
    if not gpkg.exists() or (gj is not None and not gj.exists()) or not meta.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        verts = write_parcels(gpkg, gj, [voronoi_parcels(n)])
        meta.write_text(json.dumps({"vertices": verts}))
    return gpkg, gj, json.loads(meta.read_text())["vertices"]


def cadastre_input(n: int) -> tuple[Path, int]:
    gpkg = CACHE / f"cadastre-{n}.gpkg"
    meta = CACHE / f"cadastre-{n}.json"
    if not gpkg.exists() or not meta.exists():
        CACHE.mkdir(parents=True, exist_ok=True)
        verts = write_parcels(gpkg, None, cadastre(n))
        meta.write_text(json.dumps({"vertices": verts}))
    return gpkg, json.loads(meta.read_text())["vertices"]


# ------------------------------------------------------------------------------ runs
def timed(cmd: list[str]) -> dict:
    """Run a command under /usr/bin/time -v: wall seconds, peak RSS bytes, exit status."""
    t = time.perf_counter()
    try:
        p = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True,
                           timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return {"seconds": TIMEOUT, "peak": 0, "ok": False, "load": load_average()[0],
                "error": f"stopped after {TIMEOUT} s"}
    wall = time.perf_counter() - t
    m = re.search(r"Maximum resident set size \(kbytes\): (\d+)", p.stderr)
    load = load_average()[0]
    return {"seconds": wall, "peak": int(m[1]) * 1024 if m else 0, "ok": p.returncode == 0,
            "load": load, "error": "" if p.returncode == 0 else p.stderr.strip()[-400:]}


def pmcdt_encode(src: Path, extra: list[str] | None = None) -> dict:
    out = CACHE / (src.stem + ".pmcdt")
    exe = str(Path(sys.executable).with_name("pmcdt"))
    return timed([exe, "encode", str(src), "-o", str(out), *(extra or [])])


def mapshaper_run(src: Path) -> dict:
    out = CACHE / (src.stem + ".ms.topo.json")
    return timed([str(mapshaper_bin()), src.as_posix(), "-o", "format=topojson", out.as_posix()])


def fmt_row(name: str, verts: int, r: dict) -> list[str]:
    if not r["ok"]:
        return [name, f"{verts:,}", "failed", "", "", r["error"].splitlines()[-1][:80]]
    return [name, f"{verts:,}", f"{r['seconds']:.1f}", f"{r['peak'] / 2**20:,.0f}",
            f"{r['peak'] / max(verts, 1):,.0f}", f"{r['load']:.1f}"]


def plot_scaling(points: list[tuple[int, dict]], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = np.array([p[0] for p in points], dtype=float)
    t = np.array([p[1]["seconds"] for p in points])
    m = np.array([p[1]["peak"] / 2**30 for p in points])
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.loglog(n, t, "o-", label="time (s)")
    ax.loglog(n, m, "s-", label="peak RSS (GiB)")
    ax.loglog(n, t[0] * n / n[0], ":", color="grey", label="linear")
    ax.set_xlabel("parcels")
    ax.set_title("pmcdt encode, synthetic cadastre")
    ax.legend()
    ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="10k parcels only, print only")
    ap.add_argument("--sizes", default="10000,100000,1000000,2000000",
                    help="cadastre sizes of the scaling curve")
    ap.add_argument("--skip-cadastre", action="store_true")
    ap.add_argument("--tiles", type=int, default=None,
                    help="the cadastre size also run through `pmcdt tiles` on a 2-worker "
                         "LocalCluster and compared with the whole map (default: the largest)")
    ap.add_argument("--zoom", type=int, default=3, help="the zoom of the tiles run")
    args = ap.parse_args(argv)
    sizes = [10_000] if args.quick else [int(s) for s in args.sizes.split(",")]
    loads = [load_average()[0]]

    rows: list[list[str]] = []
    curve: list[tuple[int, dict]] = []
    tile_rows: list[list[str]] = []

    def add(name: str, verts: int, r: dict) -> None:
        rows.append(fmt_row(name, verts, r))
        loads.append(r["load"])
        print(" | ".join(rows[-1]), flush=True)
        if not args.quick:  # the section is rewritten after every row: nothing lost on a stop
            write_section(rows, curve, max(loads), tile_rows, args.zoom)

    if not args.quick:
        topo, gj = countries_10m()
        from pmcdt.io import read_layer

        lay = read_layer(topo, "countries")
        verts = len(shapely.get_coordinates(lay.geometries))
        add("countries-10m, pmcdt encode (TopoJSON)", verts,
            pmcdt_encode(topo, ["--object", "countries"]))
        add("countries-10m, mapshaper (GeoJSON)", verts, mapshaper_run(gj))
    n_vor = 10_000 if args.quick else 100_000
    gpkg, gjv, verts = voronoi_inputs(n_vor, with_geojson=True)
    add(f"{n_vor:,} Voronoi parcels, pmcdt encode (GPKG)", verts, pmcdt_encode(gpkg))
    add(f"{n_vor:,} Voronoi parcels, mapshaper (GeoJSON)", verts, mapshaper_run(gjv))
    if not args.skip_cadastre:
        for n in sizes:
            src, v = cadastre_input(n)
            r = pmcdt_encode(src)
            if r["ok"]:
                curve.append((n, r))
            add(f"cadastre {n:,} parcels, pmcdt encode (GPKG)", v, r)
        n_tiles = args.tiles or max(sizes)
        if not args.quick and n_tiles:
            from tiles import tile_run

            done = dict(curve).get(n_tiles)  # the whole map's encode, timed above
            whole = None if done is None else {"s": done["seconds"],
                                               "rss_mb": done["peak"] / 2**20,
                                               "stream": CACHE / f"cadastre-{n_tiles}.pmcdt"}
            tile_rows.append(tile_run(n_tiles, args.zoom, n_tiles,
                                      str(Path(sys.executable).with_name("pmcdt")), whole))
            loads.append(load_average()[0])
            print(" | ".join(tile_rows[-1]), flush=True)
            write_section(rows, curve, max(loads), tile_rows, args.zoom)
    return 0


HEADER = ["input, command", "ring vertices", "s", "peak MiB", "bytes / vertex", "load (1 min)"]


def write_section(rows: list[list[str]], curve: list[tuple[int, dict]], peak_load: float,
                  tile_rows: list[list[str]], zoom: int) -> None:
    if len(curve) >= 2:
        plot_scaling(curve, ROOT / "docs" / "scale.png")
    node = subprocess.run(["node", "--version"], capture_output=True, text=True).stdout.strip()
    body = f"""## Big maps: pmcdt encode against mapshaper, and the scaling curve

Measured {utc_now()} on {cpu_model()}, {total_memory()}, at revision {git_revision()};
pmcdt {package_version('pmcdt')}, shapely {package_version('shapely')}, {MAPSHAPER} (node
{node}).  Command: `{command_line()}`.  Each row is one process under `/usr/bin/time -v`: wall
time and peak RSS of the whole command, interpreter start, imports, reading and writing included;
bytes per vertex = peak RSS / ring vertices read.  `pmcdt encode` verifies its stream by decoding
it (the default).

{shared_machine_note(peak_load)}

{markdown_table(HEADER, rows, "lrrrrr")}

Scaling curve of the synthetic cadastre: `docs/scale.png`.
"""
    if tile_rows:
        from tiles import HEADER as TILE_HEADER

        body += f"""
The cadastre of `--tiles` (default: the largest) through `pmcdt tiles --zoom {zoom}` on the
default 2-worker LocalCluster (peak RSS: the largest process's), every tile decoded and stitched
in one process (*stitch s*), and every stitched feature compared with the decode of the whole
map's stream (`shapely.equals_exact`, tolerance 0, after normalising; the whole map's encode is
its row above):

{markdown_table(TILE_HEADER, tile_rows, "rrrrrrrrrrl")}
"""
    write_doc_section("scale", body)


if __name__ == "__main__":
    raise SystemExit(main())
