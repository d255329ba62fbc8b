"""Tiles on Dask: a synthetic cadastre through `pmcdt tiles` on a 2-worker LocalCluster.

For each size: the synthetic cadastre of `bench/scale.py` (one generator for both) as a
GeoPackage; then
`pmcdt tiles` (wall time and the peak RSS of its largest process, by /usr/bin/time -v); the
tiles decoded and stitched; and, where the whole map can be encoded on this machine
(``--whole-up-to``), `pmcdt encode` of the whole map, its decode, and the stitched features
compared with it feature by feature (exact equality).  Writes the "tiles" section of
docs/benchmarks.md.

    python bench/tiles.py [--sizes 100000 2000000] [--zoom 3] [--whole-up-to 2000000]
"""

from __future__ import annotations

import argparse
import glob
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


def tile_run(n: int, zoom: int, whole_up_to: int, pmcdt_bin: str,
             whole: dict | None = None) -> list[str]:
    """`pmcdt tiles` of the n-parcel cadastre, its tiles stitched, and (up to `whole_up_to`
    parcels) every stitched feature compared with the whole map's decode: one table row.
    `whole` (``s``, ``rss_mb``, ``stream``): the whole map's encode already timed."""
    from scale import cadastre_input

    src, verts = cadastre_input(n)
    out = CACHE / f"tiles-out-{n}"
    shutil.rmtree(out, ignore_errors=True)
    t = timed([pmcdt_bin, "tiles", str(src), "-o", str(out), "--zoom", str(zoom)])
    parts, st_s = stitched(out)
    nbytes = sum(f.stat().st_size for f in out.glob("*/*/*.pmcdt"))
    ntiles = len(list(out.glob("*/*/*.pmcdt")))
    same = "not compared"
    if n <= whole_up_to:
        stream = CACHE / f"tiles-whole-{n}.pmcdt" if whole is None else whole["stream"]
        if whole is None:
            whole = timed([pmcdt_bin, "encode", str(src), "-o", str(stream)])
        ref = whole_features(stream.read_bytes())
        bad = [i for i, g in parts.items() if i not in ref or not shapely.equals_exact(
            shapely.normalize(g), shapely.normalize(ref[i]), 0)]
        same = (f"{len(parts) - len(bad):,} of {len(ref):,} equal"
                + ("" if set(parts) == set(ref) else " (the id sets differ)"))
        whole["bytes"] = stream.stat().st_size
    known = whole is not None and whole.get("s") is not None
    return [f"{len(parts):,}", f"{verts:,}", f"{ntiles}", f"{t['s']:.1f}",
            f"{t['rss_mb']:,.0f}", f"{nbytes:,}", f"{st_s:.1f}",
            f"{whole['s']:.1f}" if known else "-",
            f"{whole['rss_mb']:,.0f}" if known else "-",
            "-" if whole is None else f"{whole['bytes']:,}", same]


HEADER = ["parcels", "vertices", "tiles", "tiles s", "tiles peak MB", "tile bytes", "stitch s",
          "whole encode s", "whole peak MB", "whole bytes", "stitched vs whole"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100_000, 2_000_000])
    ap.add_argument("--zoom", type=int, default=3)
    ap.add_argument("--whole-up-to", type=int, default=2_000_000,
                    help="encode the whole map too (and compare) up to this many parcels")
    ap.add_argument("--reuse-whole", action="store_true",
                    help="compare with the whole map's stream bench/scale.py wrote "
                         "(bench/.cache/cadastre-N.pmcdt; its times are in the scale table)")
    args = ap.parse_args(argv)
    pmcdt_bin = str(Path(sys.executable).parent / "pmcdt")
    rows, peak = [], max(load_average())
    for n in args.sizes:
        stream = CACHE / f"cadastre-{n}.pmcdt"
        whole = {"s": None, "stream": stream} if args.reuse_whole and stream.exists() else None
        rows.append(tile_run(n, args.zoom, args.whole_up_to, pmcdt_bin, whole))
        print(rows[-1], flush=True)
        peak = max(peak, *load_average())
    body = [
        "## Tiles on Dask (`bench/tiles.py`)", "",
        f"{utc_now()}, {cpu_model()}, {cores()}, {total_memory()}; revision {git_revision()}; "
        f"`{command_line()}`.", "",
        "The synthetic cadastre of `bench/scale.py` (Voronoi parcels of a jittered lattice on "
        "the 0.01 m grid, streets as gaps, one parcel in 500 shifted by 3 cm) through `pmcdt "
        f"tiles --zoom {args.zoom}` on the default 2-worker LocalCluster; peak RSS is the "
        "largest process's (/usr/bin/time -v). *stitch s*: decoding every tile and stitching "
        "every feature in one process. Where the whole map is encoded too, every stitched "
        "feature is compared with the whole map's decode (`shapely.equals_exact`, tolerance "
        "0, after normalising).", "",
        markdown_table(HEADER, rows, "rrrrrrrrrrl"), "",
        shared_machine_note(peak)]
    write_doc_section("tiles", "\n".join(body))
    return 0


if __name__ == "__main__":
    sys.exit(main())
