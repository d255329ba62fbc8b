"""Tiles on Dask: a synthetic cadastre through `pmcdt tiles` on a 2-worker LocalCluster.

For each size: the cadastre (Voronoi parcels of a jittered lattice on the 0.01 m grid, straight
streets left as gaps, one parcel in 500 shifted by 3 cm: sloppy borders) as a GeoPackage; then
`pmcdt tiles` (wall time and the peak RSS of its largest process, by /usr/bin/time -v); the
tiles decoded and stitched; and, where the whole map can be encoded on this machine
(``--whole-up-to``), `pmcdt encode` of the whole map, its decode, and the stitched features
compared with it feature by feature (exact equality).  Writes the "tiles" section of
docs/benchmarks.md.

    python bench/tiles.py [--sizes 100000 2000000] [--zoom 3] [--whole-up-to 100000]
"""

from __future__ import annotations

import argparse
import glob
import json
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import shapely
from _common import (
    ROOT,
    command_line,
    cores,
    cpu_model,
    git_revision,
    load_average,
    markdown_table,
    shared_machine_note,
    total_memory,
    utc_now,
    write_doc_section,
)

CACHE = ROOT / "bench" / ".cache"
GRID = 0.01   # metres
CELL = 70.0   # lattice spacing, metres: ~70 m parcels


def cadastre_blocks(n: int, seed: int = 2, block: int = 250):
    """Parcels in blocks of block x block lattice cells, about n in all."""
    side = int(np.ceil(np.sqrt(n)))
    every, width = 25, 0.15 * CELL
    for bx in range(0, side, block):
        for by in range(0, side, block):
            ii, jj = np.meshgrid(np.arange(bx - 3, min(side, bx + block) + 3),
                                 np.arange(by - 3, min(side, by + block) + 3), indexing="ij")
            rng = np.random.default_rng([seed, bx, by])
            sites = (np.stack([ii, jj], -1) + 0.5 + rng.uniform(-0.35, 0.35, ii.shape + (2,)))
            sites = sites.reshape(-1, 2) * CELL
            inner = ((ii >= bx) & (ii < min(side, bx + block)) & (jj >= by)
                     & (jj < min(side, by + block))).reshape(-1)
            cells = shapely.get_parts(shapely.voronoi_polygons(shapely.multipoints(sites)))
            hit = shapely.STRtree(cells).query(shapely.points(sites), predicate="within")
            site_of = np.empty(len(cells), dtype=np.int64)
            site_of[hit[1]] = hit[0]
            parcels = cells[inner[site_of]]
            x0, y0 = bx * CELL, by * CELL
            x1, y1 = min(side, bx + block) * CELL, min(side, by + block) * CELL
            streets = [shapely.box(k * every * CELL - width / 2, y0 - CELL,
                                   k * every * CELL + width / 2, y1 + CELL)
                       for k in range(int(x0 // (every * CELL)), int(x1 // (every * CELL)) + 2)]
            streets += [shapely.box(x0 - CELL, k * every * CELL - width / 2,
                                    x1 + CELL, k * every * CELL + width / 2)
                        for k in range(int(y0 // (every * CELL)), int(y1 // (every * CELL)) + 2)]
            parcels = shapely.set_precision(
                shapely.difference(parcels, shapely.union_all(streets)), GRID)
            sloppy = rng.random(len(parcels)) < 0.002
            parcels[sloppy] = shapely.set_precision(
                shapely.transform(parcels[sloppy], lambda c: c + 0.03), GRID)
            yield parcels[~shapely.is_empty(parcels) & (shapely.area(parcels) > 1.0)]


def cadastre(n: int) -> tuple[Path, int, int]:
    """The GeoPackage of about n parcels (cached), its feature and vertex counts."""
    import geopandas as gpd

    path, meta = CACHE / f"tiles-cadastre-{n}.gpkg", CACHE / f"tiles-cadastre-{n}.json"
    if not (path.exists() and meta.exists()):
        CACHE.mkdir(parents=True, exist_ok=True)
        done = verts = 0
        for k, parcels in enumerate(cadastre_blocks(n)):
            df = gpd.GeoDataFrame({"pid": np.arange(done, done + len(parcels))},
                                  geometry=list(parcels), crs="EPSG:28992")
            df.to_file(path, driver="GPKG", mode="a" if k else "w", engine="pyogrio")
            done += len(parcels)
            verts += len(shapely.get_coordinates(parcels))
        meta.write_text(json.dumps({"features": done, "vertices": verts}))
    m = json.loads(meta.read_text())
    return path, m["features"], m["vertices"]


def timed(cmd: list[str]) -> dict:
    """Wall time and peak RSS (the largest process) of a command, by /usr/bin/time -v."""
    t = time.perf_counter()
    r = subprocess.run(["/usr/bin/time", "-v", *cmd], capture_output=True, text=True)
    wall = time.perf_counter() - t
    if r.returncode:
        raise RuntimeError(f"{' '.join(cmd)} failed:\n{r.stderr[-3000:]}")
    rss = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", r.stderr)[1])
    return {"s": wall, "rss_mb": rss / 1024, "out": r.stdout}


def whole_features(data: bytes) -> dict:
    import pmcdt
    from pmcdt.codec.decoded import _shapely_polygons

    dm = pmcdt.decode(data)
    geoms = _shapely_polygons(dm.points.astype(np.float64), dm.feature_polygons())
    return {f["id"]: g for f, g in zip(dm.features, geoms)}


def stitched(folder: Path) -> tuple[dict, float]:
    import pmcdt
    from pmcdt.tiles import Stitcher

    t = time.perf_counter()
    st = Stitcher()
    for f in sorted(glob.glob(str(folder / "*" / "*" / "*.pmcdt"))):
        st.add(pmcdt.decode(Path(f).read_bytes()))
    return st.features(), time.perf_counter() - t


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100_000, 2_000_000])
    ap.add_argument("--zoom", type=int, default=3)
    ap.add_argument("--whole-up-to", type=int, default=100_000,
                    help="encode the whole map too (and compare) up to this many parcels")
    args = ap.parse_args(argv)
    pmcdt_bin = str(Path(sys.executable).parent / "pmcdt")
    rows, notes, peak = [], [], max(load_average())
    for n in args.sizes:
        src, feats, verts = cadastre(n)
        out = CACHE / f"tiles-out-{n}"
        shutil.rmtree(out, ignore_errors=True)
        t = timed([pmcdt_bin, "tiles", str(src), "-o", str(out), "--zoom", str(args.zoom),
                   "--precision", str(GRID), "--id-field", "pid"])
        peak = max(peak, *load_average())
        parts, st_s = stitched(out)
        nbytes = sum(f.stat().st_size for f in out.glob("*/*/*.pmcdt"))
        ntiles = len(list(out.glob("*/*/*.pmcdt")))
        whole, same = None, "not compared"
        if n <= args.whole_up_to:
            stream = CACHE / f"tiles-whole-{n}.pmcdt"
            whole = timed([pmcdt_bin, "encode", str(src), "-o", str(stream), "--precision",
                           str(GRID), "--id-field", "pid"])
            ref = whole_features(stream.read_bytes())
            bad = [i for i, g in parts.items() if not shapely.equals_exact(
                shapely.normalize(g), shapely.normalize(ref[i]), 0)]
            same = (f"{len(parts) - len(bad):,} of {len(ref):,} equal"
                    + ("" if set(parts) == set(ref) else " (the id sets differ)"))
            whole["bytes"] = stream.stat().st_size
        rows.append([f"{feats:,}", f"{verts:,}", f"{ntiles}", f"{t['s']:.1f}",
                     f"{t['rss_mb']:,.0f}", f"{nbytes:,}", f"{st_s:.1f}",
                     "-" if whole is None else f"{whole['s']:.1f}",
                     "-" if whole is None else f"{whole['rss_mb']:,.0f}",
                     "-" if whole is None else f"{whole['bytes']:,}", same])
        print(rows[-1], flush=True)
        peak = max(peak, *load_average())
    body = [
        "## Tiles on Dask (`bench/tiles.py`)", "",
        f"{utc_now()}, {cpu_model()}, {cores()}, {total_memory()}; revision {git_revision()}; "
        f"`{command_line()}`.", "",
        "Synthetic cadastre (Voronoi parcels of a jittered 70 m lattice on the 0.01 m grid, "
        "streets as gaps, one parcel in 500 shifted by 3 cm) through `pmcdt tiles --zoom "
        f"{args.zoom} --precision 0.01` on the default 2-worker LocalCluster; peak RSS is the "
        "largest process's (/usr/bin/time -v). *stitch s*: decoding every tile and stitching "
        "every feature in one process. Where the whole map is encoded too, every stitched "
        "feature is compared with the whole map's decode (`shapely.equals_exact`, tolerance "
        "0, after normalising).", "",
        markdown_table(["parcels", "vertices", "tiles", "tiles s", "tiles peak MB",
                        "tile bytes", "stitch s", "whole encode s", "whole peak MB",
                        "whole bytes", "stitched vs whole"], rows, "rrrrrrrrrrl"), "",
        *notes,
        shared_machine_note(peak)]
    write_doc_section("tiles", "\n".join(body))
    return 0


if __name__ == "__main__":
    sys.exit(main())
