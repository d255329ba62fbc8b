"""Encode and decode times on the real maps, next to reading the same map from GIS files.

    python bench/codec.py [--maps counties-10m,nybb] [--runs 5] [--no-write]

What a user waits for, per map, in one warm process (medians of `--runs` calls, after one
untimed call):

- *encode*: `pmcdt.encode(planar_map)`: conforming/constrained triangulation, node order,
  entropy coding and the verifying decode the encoder always runs (reading the GIS file is
  not included; its time is listed once);
- *decode*: `pmcdt.decode(stream)` (triangulation, edge bits, faces, attributes);
- *decode to GeoDataFrame*: `pmcdt.decode(stream).to_geodataframe()`: the polygons rebuilt
  with Steiner points straightened, every attribute column;
- the anchors: `pyogrio.read_dataframe` of the same features (the polygons the stream decodes
  to, the same attribute columns, in CRS coordinates) written by GDAL as FlatGeobuf, GeoPackage
  and GeoJSON: the time to get the same GeoDataFrame from the usual files.

The table goes to the `codec` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
import warnings
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (  # noqa: E402
    DATA,
    command_line,
    cores,
    cpu_model,
    git_revision,
    load_average,
    markdown_table,
    package_version,
    total_memory,
    utc_now,
    write_doc_section,
)
from sizes import add_maps_option, selected_maps  # noqa: E402

SECTION = "codec"
FILES = {"FlatGeobuf": ".fgb", "GPKG": ".gpkg", "GeoJSON": ".geojson"}


def timed(fn, runs: int) -> float:
    """Median wall seconds of `runs` calls of fn, after one untimed call."""
    fn()
    t = []
    for _ in range(runs):
        t0 = time.perf_counter()
        fn()
        t.append(time.perf_counter() - t0)
    return statistics.median(t)


def measure(spec, runs: int, workdir: Path) -> dict:
    import pyogrio

    import pmcdt
    from pmcdt import pipeline

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = pipeline.planar_map_of(DATA / spec.path, layer=spec.layer, on_error="warn")
    read_s = time.perf_counter() - t0
    data = pmcdt.encode(pm)
    gdf = pmcdt.decode(data).to_geodataframe()
    row = {"map": spec.name, "V": len(pm.points), "features": pm.n_features, "bytes": len(data),
           "read": read_s,
           "encode": timed(lambda: pmcdt.encode(pm), runs),
           "decode": timed(lambda: pmcdt.decode(data), runs),
           "decode_gdf": timed(lambda: pmcdt.decode(data).to_geodataframe(), runs)}
    for driver, suffix in FILES.items():
        path = workdir / f"{spec.name}{suffix}"
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # no CRS on some maps: GDAL says so, on purpose
            pyogrio.write_dataframe(gdf, path, driver=driver)
        back = pyogrio.read_dataframe(path)
        if len(back) != len(gdf):
            raise RuntimeError(f"{spec.name}: {driver} read back {len(back)} of {len(gdf)}")
        row[driver] = timed(lambda p=path: pyogrio.read_dataframe(p), runs)
        row[driver + "_bytes"] = path.stat().st_size
    return row


def render(rows: list[dict], started: str, elapsed: float, loads: tuple, runs: int) -> str:
    import pyogrio

    ms = lambda s: f"{1000 * s:.0f}" if s >= 0.0995 else f"{1000 * s:.1f}"  # noqa: E731
    table = []
    for r in rows:
        best = min(r[d] for d in FILES)
        # Below this link speed, fetching the stream and decoding it beats fetching the
        # FlatGeobuf file and reading it.
        extra_s = r["decode_gdf"] - r["FlatGeobuf"]
        saved = r["FlatGeobuf_bytes"] - r["bytes"]
        even = f"{8 * saved / extra_s / 1e6:,.0f}" if extra_s > 0 else "always"
        table.append([r["map"], f"{r['V']:,}", f"{r['features']:,}", f"{r['read']:.2f} s",
                      ms(r["encode"]), ms(r["decode"]), ms(r["decode_gdf"])]
                     + [ms(r[d]) for d in FILES]
                     + [f"{r['decode_gdf'] / best:.2f}", even])
    sizes = [[r["map"], f"{r['bytes']:,}"] + [f"{r[d + '_bytes']:,}" for d in FILES]
             for r in rows]
    la = ", ".join(f"{x:.2f}" for x in loads[0])
    lb = ", ".join(f"{x:.2f}" for x in loads[1])
    return "\n".join([
        "## Encode and decode times",
        "",
        f"- Date: {started}; the run took {elapsed:.0f} s; git {git_revision()}.",
        f"- Machine: {cpu_model()}, {cores()}, {total_memory()} RAM.",
        f"- Load average (1, 5, 15 min): {la} at the start, {lb} at the end.",
        f"- Versions: pmcdt {package_version('pmcdt')}; pyogrio {package_version('pyogrio')} "
        f"(GDAL {pyogrio.__gdal_version_string__}); geopandas {package_version('geopandas')}; "
        f"shapely {package_version('shapely')}.",
        f"- Command: `{command_line()}`; medians of {runs} calls in one warm process.",
        "",
        "Milliseconds unless marked. *encode*: `pmcdt.encode(planar_map)` (triangulation, node "
        "order, entropy coding and the verifying decode the encoder always does; reading the "
        "file, once, in *read*); *decode*: `pmcdt.decode(stream)`; *to GeoDataFrame*: decode "
        "then `.to_geodataframe()`. The last columns read the same features and attributes "
        "with `pyogrio.read_dataframe` from files GDAL wrote; *ratio* is our decode to "
        "GeoDataFrame over the fastest of them. *break-even*: the link speed (Mbit/s) below "
        "which downloading the stream and decoding it to a GeoDataFrame takes less time than "
        "downloading the FlatGeobuf file (sizes below) and reading it.",
        "",
        markdown_table(["map", "V", "features", "read", "encode", "decode", "to GeoDataFrame",
                        "FlatGeobuf", "GeoPackage", "GeoJSON", "ratio", "break-even"], table,
                       "lrrrrrrrrrrr"),
        "",
        "The files those reads came from (bytes; the stream with its attributes):",
        "",
        markdown_table(["map", "pmcdt stream", "FlatGeobuf", "GeoPackage", "GeoJSON"], sizes,
                       "lrrrr"),
        "",
    ])


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_maps_option(ap)
    ap.add_argument("--runs", type=int, default=5, help="timed calls per measurement")
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=True,
                    help="rewrite the codec section of docs/benchmarks.md (default: yes)")
    args = ap.parse_args(argv)
    specs = selected_maps(ap, args.maps)
    started, t0, load0 = utc_now(), time.perf_counter(), load_average()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for spec in specs:
            r = measure(spec, args.runs, Path(tmp))
            rows.append(r)
            print(f"{r['map']}: encode {1000 * r['encode']:.1f} ms, decode "
                  f"{1000 * r['decode']:.1f} ms, to GeoDataFrame {1000 * r['decode_gdf']:.1f} "
                  f"ms; FlatGeobuf {1000 * r['FlatGeobuf']:.1f} ms", flush=True)
    body = render(rows, started, time.perf_counter() - t0, (load0, load_average()), args.runs)
    print(body)
    if args.write:
        print(f"wrote {write_doc_section(SECTION, body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
