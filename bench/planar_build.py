"""Benchmark of the read + planar-map build alone (`pmcdt.read`): time per stage and peak memory
per input vertex, on the big maps of `bench/scale.py` (the same generated inputs, in
``bench/.cache``).

Run from the repository root with the test environment (``make build``)::

    .venv/bin/python bench/planar_build.py                      # every map, writes docs/
    .venv/bin/python bench/planar_build.py --sizes 100000 --print

Each map is read in its own process: wall time, CPU time (user + system: less disturbed than
wall time when other processes share the cores), peak RSS (``ru_maxrss``: the interpreter and
its libraries included) and the stage timings of ``map.report.timings``.  The encode that follows
(conforming, attributes, stream, verification) is `bench/scale.py`'s.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _common import (  # noqa: E402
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
from scale import cadastre_input, countries_10m, voronoi_inputs  # noqa: E402

CHILD = """
import json, resource, sys, time, warnings
warnings.simplefilter("ignore")
t0 = time.perf_counter()
import pmcdt
t = time.perf_counter()
m = pmcdt.read(sys.argv[1], layer=sys.argv[2] or None, progress=False)
wall = time.perf_counter() - t
r = resource.getrusage(resource.RUSAGE_SELF)
print(json.dumps({"wall": wall, "import": t - t0, "cpu": r.ru_utime + r.ru_stime,
                  "peak": r.ru_maxrss * 1024, "vertices": m.report.input_vertices,
                  "noding": m.report.noding, "timings": m.report.timings}))
"""
#: What a read imports, each in a fresh process: wall seconds and peak RSS after it.
IMPORTS = [("import pmcdt", "import pmcdt"),
           ("pyogrio as pmcdt.read imports it (pmcdt.io.gdal.import_pyogrio)",
            "from pmcdt.io.gdal import import_pyogrio; import_pyogrio()"),
           ("plain import pyogrio (pandas, geopandas, pyproj, pyarrow with it)",
            "import pmcdt, pyogrio")]
IMPORT_CHILD = """
import json, resource, sys, time
t = time.perf_counter()
exec(sys.argv[1])
wall = time.perf_counter() - t
heavy = [m for m in ("pandas", "geopandas", "pyproj", "pyarrow") if m in sys.modules]
print(json.dumps({"wall": wall, "peak": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
                  * 1024, "heavy": heavy}))
"""
IMPORT_HEADER = ["what", "s (min of 3)", "peak MiB", "pandas, geopandas, pyproj, pyarrow loaded"]
STAGES = ["read", "quantize", "node, polygonize, assign"]
HEADER = ["map", "ring vertices", "noding", "wall s", "CPU s", *[f"{s} s" for s in STAGES],
          "peak MiB", "bytes / vertex", "load (1 min)"]


def measure(path: Path, layer: str | None) -> dict:
    p = subprocess.run([sys.executable, "-c", CHILD, str(path), layer or ""],
                       capture_output=True, text=True, timeout=3600)
    if p.returncode:
        raise RuntimeError(f"{path}: {p.stderr.strip().splitlines()[-1]}")
    out = json.loads(p.stdout.strip().splitlines()[-1])
    out["load"] = load_average()[0]
    return out


def import_rows() -> list[list[str]]:
    """One row per entry of `IMPORTS`: the least of three fresh processes."""
    rows = []
    for name, code in IMPORTS:
        runs = []
        for _ in range(3):
            p = subprocess.run([sys.executable, "-c", IMPORT_CHILD, code], capture_output=True,
                               text=True, timeout=600, check=True)
            runs.append(json.loads(p.stdout.strip().splitlines()[-1]))
        best = min(runs, key=lambda r: r["wall"])
        rows.append([name, f"{best['wall']:.2f}", f"{best['peak'] / 2**20:,.0f}",
                     ", ".join(best["heavy"]) or "none"])
    return rows


def row(name: str, r: dict) -> list[str]:
    return [name, f"{r['vertices']:,}", r["noding"], f"{r['wall']:.1f}", f"{r['cpu']:.1f}",
            *[f"{r['timings'].get(s, 0.0):.1f}" for s in STAGES], f"{r['peak'] / 2**20:,.0f}",
            f"{r['peak'] / max(r['vertices'], 1):,.0f}", f"{r['load']:.1f}"]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="100000,1000000,2000000", help="cadastre sizes")
    ap.add_argument("--print", action="store_true", help="print only, leave docs/ alone")
    args = ap.parse_args(argv)
    topo, _gj = countries_10m()
    maps = [("countries-10m (TopoJSON)", topo, "countries"),
            ("100,000 Voronoi parcels (GPKG)", voronoi_inputs(100_000, False)[0], None)]
    maps += [(f"cadastre {n:,} parcels (GPKG)", cadastre_input(n)[0], None)
             for n in (int(s) for s in args.sizes.split(","))]
    rows, loads = [], [load_average()[0]]
    imports = import_rows()
    for r in imports:
        print(" | ".join(r), flush=True)
    for name, path, layer in maps:
        r = measure(path, layer)
        rows.append(row(name, r))
        loads.append(r["load"])
        print(" | ".join(rows[-1]), flush=True)
        if not args.print:
            write_section(rows, max(loads), imports)
    return 0


def write_section(rows: list[list[str]], peak_load: float, imports: list[list[str]]) -> None:
    body = f"""## The read and planar build alone (`bench/planar_build.py`)

Measured {utc_now()} on {cpu_model()}, {total_memory()}, at revision {git_revision()};
pmcdt {package_version('pmcdt')}, shapely {package_version('shapely')}, pyogrio
{package_version('pyogrio')}.  Command: `{command_line()}`.  `pmcdt.read` of each map in its
own process: wall and CPU (user + system) seconds of the read, the stage timings of
`map.report.timings` (wall), peak RSS of the process (interpreter and libraries included) and
that peak per ring vertex read.

{shared_machine_note(peak_load)}

{markdown_table(HEADER, rows, "lrlrrrrrrrr")}

What a read imports (each line a fresh process, after the interpreter's start; `pmcdt.read`
of a GDAL file imports pyogrio the second way):

{markdown_table(IMPORT_HEADER, imports, "lrrl")}
"""
    write_doc_section("planar-build", body)


if __name__ == "__main__":
    raise SystemExit(main())
