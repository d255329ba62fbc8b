"""Multi-scale levels (docs/levels.md) on the real maps, next to shapely.coverage_simplify.

    python bench/levels.py [--maps counties-10m,countries-50m,nl-gemeenten] [--no-write]

Per map: the time and peak memory of `pmcdt.levels.build_levels` (default tolerances), then per
level its tolerance (grid cells), vertices, features, faces, whether `check_level` passes (exact
validity, nesting, every exact boundary vertex within the tolerance of its feature's level
boundary), and the bytes of the level encoded on its own as a single-level stream (geometry and
attributes). Their sum against the exact stream is what a pyramid of independent streams costs:
the figure a progressive stream has to beat. Side by side at the same tolerance:
`shapely.coverage_simplify` of the exact features (distinct vertices, whether the result is
still a valid coverage with every feature present, seconds).

The table goes to the `levels` section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np
import shapely

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _common import (  # noqa: E402
    DATA,
    DOC,
    PeakMeter,
    command_line,
    cores,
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
from _levels_anchors import (  # noqa: E402
    coverage_anchor,
    mvt_pyramid,
    neighbour_pairs,
)
from sizes import MAPS, add_maps_option  # noqa: E402

import pmcdt  # noqa: E402
from pmcdt.codec.container import section_sizes  # noqa: E402
from pmcdt.codec.progressive import level_info, split_stream  # noqa: E402
from pmcdt.levels import build_levels, check_level  # noqa: E402
from pmcdt.levels.stream import encode_progressive  # noqa: E402

SECTION = "levels"
#: The shared maps, or the repository's copy of them when run from a worktree elsewhere.
DEFAULT_MAPS = ("counties-10m", "countries-50m", "nl-gemeenten")


def coverage_row(polys: np.ndarray, tolerance: float) -> tuple[int, bool, float]:
    """Distinct vertices, validity as a coverage (every feature kept), seconds."""
    t = time.perf_counter()
    out = shapely.coverage_simplify(polys, tolerance) if tolerance > 0 else polys
    dt = time.perf_counter() - t
    xy = shapely.get_coordinates(out)
    distinct = len(np.unique(xy, axis=0))
    ok = bool(shapely.coverage_is_valid(out) and shapely.is_valid(out).all()
              and not shapely.is_empty(out).any())
    return distinct, ok, dt


def node_timings(progressive: bytes, single: bytes) -> dict | None:
    """The browser decoder in Node (bench/levels_node.mjs): level 0, each refinement, and the
    single-level stream from scratch, in ms; None without node."""
    import json
    import shutil
    import subprocess
    import tempfile

    if shutil.which("node") is None:
        return None
    with tempfile.TemporaryDirectory() as tmp:
        a, b = Path(tmp) / "levels.pmcdt", Path(tmp) / "single.pmcdt"
        a.write_bytes(progressive)
        b.write_bytes(single)
        r = subprocess.run(["node", str(Path(__file__).with_name("levels_node.mjs")), str(a),
                            str(b)], capture_output=True, text=True, timeout=600)
    return json.loads(r.stdout) if r.returncode == 0 else None


def measure(spec) -> dict:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = pmcdt.read(DATA / spec.path, layer=spec.layer, on_error="warn")
    with PeakMeter() as mem:
        t, c = time.perf_counter(), time.process_time()
        levels = build_levels(pm, progress=False)
        wall, cpu = time.perf_counter() - t, time.process_time() - c
    polys = pm.feature_polygons()
    rows = []
    for lv in levels:
        check_level(lv, pm)
        data = pmcdt.encode(lv.map)
        attr = section_sizes(data)["ATTR"]
        cov = coverage_row(polys, lv.tolerance)
        rows.append({"tolerance": lv.tolerance, "vertices": len(lv.map.points),
                     "features": lv.map.n_features, "faces": len(lv.map.face_feature),
                     "bytes": len(data), "attr": attr, "coverage": cov})
        print(f"  {spec.name} tol {lv.tolerance:.3g}: {len(lv.map.points):,} vertices,"
              f" {len(data):,} B; coverage_simplify {cov[0]:,} vertices", flush=True)
    t = time.perf_counter()
    prog = encode_progressive(pm, hierarchy=levels)
    prog_s = time.perf_counter() - t
    t = time.perf_counter()
    pmcdt.decode(prog)
    prog_decode = time.perf_counter() - t
    for row, lv in zip(rows, level_info(prog), strict=True):
        row["prefix"] = lv["bytes"]
    # One level coarser (tolerance 4x the coarsest default), for a smaller first picture.
    tol = [lv.tolerance for lv in levels[:-1]]
    coarser = encode_progressive(pm, tolerances=[4 * tol[0], 2 * tol[0]] + tol, progress=False)
    coarser_info = level_info(coarser)
    exact_union, pairs = shapely.union_all(polys), neighbour_pairs(pm)
    for row, lv in zip(rows, levels, strict=True):
        row["anchor"] = coverage_anchor(polys, lv.tolerance, exact_union, pairs)
    js = node_timings(prog, pmcdt.encode(pm))
    t = time.perf_counter()
    mvt = mvt_pyramid(polys, exact_union, pairs)
    print(f"  {spec.name} MVT pyramid in {time.perf_counter() - t:.0f} s", flush=True)
    print(f"  {spec.name} progressive: {len(prog):,} B, {len(prog) / rows[-1]['bytes']:.3f}x the"
          f" single stream", flush=True)
    return {"spec": spec, "wall": wall, "cpu": cpu, "peak": mem.peak_increase,
            "rows": rows, "n_levels": len(levels), "progressive": len(prog),
            "progressive_attr": len(split_stream(prog)["attributes"]) + 12,
            "progressive_s": prog_s, "progressive_decode_s": prog_decode, "mvt": mvt, "js": js,
            "coarser": (len(coarser), coarser_info[0]["tolerance"], coarser_info[0]["bytes"],
                        coarser_info[0]["features"])}


def render(results, started, seconds, loads) -> str:
    peak_load = max(loads[0][0], loads[1][0])
    out = [
        "## Multi-scale levels", "",
        f"Measured {started} in {seconds:.0f} s: `{command_line()}`, revision {git_revision()};"
        f" {cpu_model()}, {cores()}, {total_memory()}; load average {loads[0][0]:.2f} before,"
        f" {loads[1][0]:.2f} after; numpy {package_version('numpy')}, shapely"
        f" {package_version('shapely')} (GEOS {shapely.geos_version_string}).", "",
    ]
    # The shared note's last clause speaks of a *min s* column this table does not have.
    note = shared_machine_note(peak_load).replace("; *min s* is the least disturbed figure", "")
    if note:
        out += [note, ""]
    out += ["*vertices*: of the level; *stream*: the level alone as a single-level stream"
            " (compact profile), attributes included (*attr*); *prefix*: the bytes of the"
            " progressive stream (docs/format.md section 10) up to and including the level,"
            " attributes not included (they come once, last); *valid*: `check_level`; the"
            " coverage columns: `shapely.coverage_simplify` of the exact features at the same"
            " tolerance (distinct vertices; *valid*: a valid coverage with every feature). Its"
            " tolerance drives Visvalingam areas, not a Hausdorff bound, and it merges nothing.",
            ""]
    for r in results:
        rows = r["rows"]
        exact = rows[-1]["bytes"]
        total = sum(x["bytes"] for x in rows)
        out += [f"### {r['spec'].name}", "",
                f"{r['n_levels']} levels built in {r['wall']:.2f} s wall ({r['cpu']:.2f} s CPU),"
                f" peak memory +{r['peak'] / 2**20:.0f} MiB. Every level standalone:"
                f" {total:,} bytes = {total / exact:.2f}x the exact stream ({exact:,})."
                f" **The progressive stream of every level: {r['progressive']:,} bytes ="
                f" {r['progressive'] / exact:.3f}x the exact stream** (attributes"
                f" {r['progressive_attr']:,} of them, sent once), encoded in"
                f" {r['progressive_s']:.2f} s (hierarchy given), its last level decoded in"
                f" {r['progressive_decode_s']:.2f} s; the coarsest level's prefix is"
                f" {rows[0]['prefix']:,} bytes. With two coarser levels (tolerance"
                f" {r['coarser'][1]:.4g}: {r['coarser'][3]:,} features shown) the first"
                f" picture takes {r['coarser'][2]:,} bytes and the whole stream"
                f" {r['coarser'][0]:,} = {r['coarser'][0] / exact:.3f}x.", ""]
        js = r["js"]
        if js:
            ratio = ", ".join(f"{a:.0f} / {b:.0f}" for a, b in zip(js["refine"], js["scratch"],
                                                                    strict=True))
            out += [f"The browser decoder (web/src/progressive.js in Node, median of 5): level 0"
                    f" in {js['level0']:.0f} ms, then each refinement inserted into the"
                    f" triangulation held / with every node triangulated again (the same"
                    f" triangles): {ratio} ms; the single-level stream from scratch in"
                    f" {js['single']:.0f} ms.", ""]
        table = [[f"{x['tolerance']:.3g}", f"{x['vertices']:,}", f"{x['features']:,}",
                  f"{x['faces']:,}", f"{x['bytes']:,}", f"{x['attr']:,}", f"{x['prefix']:,}",
                  "yes",
                  f"{x['coverage'][0]:,}", "yes" if x["coverage"][1] else "**no**",
                  f"{x['coverage'][2]:.2f}"] for x in rows]
        out += [markdown_table(["tolerance (cells)", "vertices", "features", "faces", "stream B",
                                "attr B", "prefix B", "valid", "coverage vertices",
                                "coverage valid", "coverage s"], table, "rrrrrrrlrlr"), ""]
        prev = 0
        table = []
        for x in rows:
            a = x["anchor"]
            table.append([f"{x['tolerance']:.3g}", f"{x['prefix']:,}", f"{x['prefix'] - prev:,}",
                          "0 / 0", f"{a['vertices']:,}",
                          "-" if a["brotli"] is None else f"{a['brotli']:,}",
                          f"{a['gaps']} / {a['overlaps']}"])
            prev = x["prefix"]
        out += ["Geometry side by side (attributes left out of both): *prefix*: our stream up to"
                " the level; *step*: what going to that level costs (the refinement); gaps /"
                " overlaps between neighbours (ours: none, every level is a valid planar map);"
                " `coverage_simplify` at the same tolerance as TopoJSON + brotli -q 11.", "",
                markdown_table(["tolerance (cells)", "prefix B", "step B", "gaps / overlaps",
                                "coverage vertices", "coverage TopoJSON+brotli B",
                                "coverage gaps / overlaps"], table, "rrrrrrr"), ""]
        table = [[str(m["zoom"]), f"{m['tolerance']:.3g}", f"{m['tiles']:,}", f"{m['bytes']:,}",
                  f"{m['view']:,}", f"{m['gaps']} / {m['overlaps']}"] for m in r["mvt"]]
        out += ["A Mapbox Vector Tile pyramid of the same features (`mapbox-vector-tile`, extent"
                " 4096, raw protobuf): zoom z cuts the map's square extent into 2^z x 2^z"
                " tiles, each feature simplified on its own by one tile unit (*tolerance*, grid"
                " cells). *view B*: the tiles of a 1024-pixel view at the features' median, what"
                " zooming in to z downloads again (nothing of zoom z-1 is reused).", "",
                markdown_table(["zoom", "tolerance (cells)", "tiles", "bytes", "view B",
                                "gaps / overlaps"], table, "rrrrrr"), ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_maps_option(ap)
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=True,
                    help="rewrite the levels section of docs/benchmarks.md (default: yes)")
    args = ap.parse_args(argv)
    wanted = args.maps.split(",") if args.maps else list(DEFAULT_MAPS)
    unknown = set(wanted) - {m.name for m in MAPS}
    if unknown:
        ap.error(f"unknown maps {sorted(unknown)}")
    if not DATA.is_dir():
        print(f"no data folder {DATA}", file=sys.stderr)
        return 2
    started, t0, load0 = utc_now(), time.perf_counter(), load_average()
    results = [measure(m) for m in MAPS if m.name in wanted]
    body = render(results, started, time.perf_counter() - t0, (load0, load_average()))
    print(body)
    if args.write:
        print(f"wrote {write_doc_section(SECTION, body, DOC)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
