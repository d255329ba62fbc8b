"""Benchmark: bytes of the .pmcdt stream against the formats a map is sent in today.

Run from the repository root in the environment with the ``bench`` extra (``pip install -e
".[test,bench]"``: geobuf, DracoPy, brotli)::

    .venv/bin/python bench/sizes.py                      # all real maps, writes docs/benchmarks.md
    .venv/bin/python bench/sizes.py --maps nybb,sids2 --no-write

For every real map of ``../shared/data/real`` it reads the planar map, builds the conforming
triangulation and encodes both profiles; it checks that each stream decodes and gives back the
map's feature count before it writes a row; then it writes the same map in every anchor format
on the same integer grid (see `_sizes_formats`) and measures each one raw, after ``gzip -9`` and
after ``brotli -q 11``. The table goes between ``<!-- sizes:begin -->`` and ``<!-- sizes:end -->``
of ``docs/benchmarks.md``.
"""

from __future__ import annotations

import argparse
import json
import struct
import sys
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _sizes_formats as fmt  # noqa: E402
from _common import (  # noqa: E402
    DATA,
    DOC,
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

SECTION = "sizes"


@dataclass(frozen=True)
class MapSpec:
    name: str
    path: str  # relative to DATA
    layer: str | None


MAPS = [
    MapSpec("counties-10m", "real/counties-10m.json", "counties"),
    MapSpec("states-10m", "real/states-10m.json", "states"),
    MapSpec("countries-110m", "real/countries-110m.json", "countries"),
    MapSpec("countries-50m", "real/countries-50m.json", "countries"),
    MapSpec("nl-gemeenten", "real/nl-gemeenten.topo.json", "gm_features"),
    MapSpec("nybb", "real/nybb.topojson", None),
    MapSpec("sids2", "real/sids2/sids2.shp", None),
    MapSpec("columbus", "real/columbus/columbus.shp", None),
    MapSpec("mexicojoin", "real/mexicojoin/mexicojoin.shp", None),
    MapSpec("virginia", "real/virginia/virginia.shp", None),
]


@dataclass
class Row:
    label: str
    geometry: tuple[int | float, int | float, int | float] | None
    attributes: tuple[int, int, int] | None = None
    anchor: bool = True
    exact: bool = True
    note: str = ""


@dataclass
class Result:
    spec: MapSpec
    rows: list[Row] = field(default_factory=list)
    info: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------------------------
# The stream.


def without_section(data: bytes, tag: str) -> bytes:
    """The stream's bytes with one section (tag, length, payload, CRC) cut out.

    Not a valid stream any more: it is what the stream costs without that section, so that its
    compressed sizes can be measured too (docs/format.md section 1: 12-byte header, then
    ``tag | u32 length | payload | u32 crc`` per section).
    """
    pos, out = 12, [data[:12]]
    while pos < len(data):
        (length,) = struct.unpack_from("<I", data, pos + 4)
        end = pos + 12 + length
        if data[pos:pos + 4] != tag.encode("ascii"):
            out.append(data[pos:end])
        pos = end
    return b"".join(out)


def stream_rows(pm, info: dict):
    """Our streams: each profile as `pmcdt.encode` makes it (budget "auto": the compact
    profile sends non-Delaunay segments as constraints, the paper profile conforms them),
    and the compact profile with every segment conformed, for comparison.  Returns the rows,
    the conforming triangulation and its embedding (for the anchors that need them)."""
    from pmcdt.codec import decode, encode, section_sizes
    from pmcdt.embed import embed
    from pmcdt.pipeline import resolve_budget, triangulate

    rows = []
    conformed = None
    for label, profile, budget in (("**pmcdt compact**", "compact", "auto"),
                                   ("**pmcdt paper**", "paper", "auto"),
                                   ("pmcdt compact, every segment conformed", "compact", None)):
        cf = triangulate(pm, budget=resolve_budget(budget, profile))
        tm = embed(pm, cf)
        if cf.n_steiner and len(cf.constrained) == 0:
            conformed = (cf, tm)
        t = time.perf_counter()
        data = encode(tm, profile=profile)
        info[f"encode_{profile}_s"] = time.perf_counter() - t
        decoded = decode(data)
        # Never report the size of a stream that does not give the map back.
        if len(decoded.features) != pm.n_features:
            raise RuntimeError(f"{profile} stream decodes to {len(decoded.features)} features, "
                               f"the map has {pm.n_features}")
        if decoded.n_original != len(pm.points) or len(decoded.points) != len(cf.points):
            raise RuntimeError(f"{profile} stream decodes to {decoded.n_original} vertices + "
                               f"{len(decoded.points) - decoded.n_original} Steiner points, "
                               f"expected {len(pm.points)} + {cf.n_steiner}")
        sizes = section_sizes(data)
        geom = without_section(data, "ATTR")
        if len(geom) != len(data) - sizes["ATTR"]:
            raise RuntimeError("ATTR section size mismatch")
        what = (f"{len(decoded.constraints):,} constraints, {cf.n_steiner:,} Steiner points; "
                "decodes, features " + f"{len(decoded.features):,} ok")
        rows.append(Row(label, fmt.compressed_sizes(geom), fmt.compressed_sizes(data),
                        anchor=False, note=what))
        if label == "**pmcdt compact**":
            info["compact_sections"] = sizes
            info["compact_geometry"] = len(geom)
            info["constrained"] = len(decoded.constraints)
    if conformed is None:  # no segment needed a Steiner point
        cf = triangulate(pm)
        conformed = (cf, embed(pm, cf))
    return rows, conformed


# ---------------------------------------------------------------------------------------------
# The anchors.


def fmt_is_topojson(spec: MapSpec) -> bool:
    return Path(spec.path).suffix in (".json", ".topojson")


def topology_rows(spec: MapSpec, pm, polygons, features, info: dict) -> tuple[list[Row], list]:
    """TopoJSON rows and the object's arcs (absolute grid coordinates) for the arc anchors."""
    path = DATA / spec.path
    note = ""
    if fmt_is_topojson(spec):
        topo = json.loads(path.read_text(encoding="utf-8"))
        name = spec.layer or next(iter(topo["objects"]))
        geo, kept = fmt.extract_object(topo, name, attributes=False)
        att, _ = fmt.extract_object(topo, name, attributes=True)
        if "transform" in topo:
            arcs = fmt.absolute_arcs(geo)
            note = (f"object `{name}`, {len(kept):,} of {len(topo['arcs']):,} arcs, "
                    "the file's quantization")
        else:
            geo, arcs = fmt.quantize_topology(geo, pm.grid)
            att, _ = fmt.quantize_topology(att, pm.grid)
            note = (f"object `{name}`, {len(kept):,} arcs; the file has float coordinates, "
                    "quantized here onto the stream's grid")
    else:
        geo, arcs = fmt.topology_from_map(pm, polygons, name=path.stem)
        att, _ = fmt.topology_from_map(pm, polygons, features, name=path.stem)
        note = f"built from the map: {len(arcs):,} arcs on the stream's grid"
    info["arcs"] = len(arcs)
    return [Row("TopoJSON, that object only", fmt.compressed_sizes(fmt.minified_json(geo)),
                fmt.compressed_sizes(fmt.minified_json(att)), note=note)], arcs


def feature_rows(polygons, features) -> list[Row]:
    rows = []
    geo = fmt.geojson_bytes(polygons)
    # GeoJSON with attributes is left out: brotli -q 11 of it is the slowest step of the run.
    rows.append(Row("GeoJSON, grid integers", fmt.compressed_sizes(geo), None,
                    note="minified"))
    att = fmt.geojson_bytes(polygons, features)
    gb = fmt.geobuf_bytes(geo)
    ok = np.array_equal(fmt.geobuf_coordinates(gb), _coordinates(polygons))
    rows.append(Row("Geobuf, precision 0 on grid integers", fmt.compressed_sizes(gb),
                    fmt.compressed_sizes(fmt.geobuf_bytes(att)), exact=ok,
                    note="decoded coordinates " + ("exact" if ok else "DIFFER")))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # "crs was not provided": grid coordinates, on purpose
        fg = fmt.flatgeobuf_bytes(polygons)
    back = fmt.flatgeobuf_geometries(fg)
    import shapely

    ok = len(back) == len(polygons) and bool(np.all(shapely.equals_exact(back, polygons, 0)))
    rows.append(Row("FlatGeobuf (GDAL), no spatial index", fmt.compressed_sizes(fg), None,
                    exact=ok, note="read back " + ("exact" if ok else "DIFFERS")))
    return rows


def _coordinates(polygons):
    import shapely

    return shapely.get_coordinates(polygons)


def draco_rows(pm, cf, info: dict) -> list[Row]:
    from pmcdt.constrained import constrained_delaunay

    rows = []
    tri = constrained_delaunay(pm.points, pm.segments)
    P = np.asarray(pm.points, np.int64)
    a, b, c = P[tri[:, 0]], P[tri[:, 1]], P[tri[:, 2]]
    area2 = (b[:, 0] - a[:, 0]) * (c[:, 1] - a[:, 1]) - (b[:, 1] - a[:, 1]) * (c[:, 0] - a[:, 0])
    source = "pmcdt.constrained_delaunay"
    if (area2 <= 0).any():
        # pmcdt's CDT returned degenerate triangles (a bug reported by this benchmark); use
        # Triangle's CDT of the same segments over the convex hull ("pc": no Steiner points).
        import triangle

        info["cdt_bug"] = int((area2 <= 0).sum())
        t = triangle.triangulate({"vertices": P.astype(np.float64),
                                  "segments": np.asarray(pm.segments)}, "pcQ")
        if len(t["vertices"]) != len(P):
            raise RuntimeError("Triangle added Steiner points")
        tri = np.asarray(t["triangles"], np.int64)
        source = "Triangle `pc` (pmcdt's CDT gave degenerate triangles here)"
    for label, pts, tris, what in (
            ("Draco, constrained triangulation", P, tri, f"{source}, {len(tri):,} triangles"),
            ("Draco, our conforming triangulation", cf.points, cf.triangles,
             f"{len(cf.points):,} points with Steiner, {len(cf.triangles):,} triangles")):
        data, d = fmt.draco_bytes(pts, tris)
        exact = "lossless" if d["lossless"] else (
            f"NOT lossless: float32 positions, {d['moved']:,} points moved" if d["moved"]
            else "NOT lossless: Draco changed the mesh")
        rows.append(Row(label, fmt.compressed_sizes(data), None, exact=d["lossless"],
                        note=f"{d['bits']} bits; {what}; {exact}"))
    return rows


def arc_rows(arcs, whose: str, f: dict | None = None) -> list[Row]:
    """The bare-arc anchor rows; `f`: the arcs' `arc_figures` when already computed."""
    f = arc_figures(arcs) if f is None else f
    raw, gz, br = fmt.compressed_sizes(f["varint_stream"])
    return [
        Row(f"arc deltas as varints + brotli, {whose}", (raw, gz, br), None,
            note=f"{len(arcs):,} arcs, {f['points']:,} arc points, "
                 f"{f['distinct']:,} distinct; no topology"),
        Row(f"static order-0 entropy of the arc deltas and starts, {whose}",
            (f["entropy"],) * 3, None,
            note=f"a bound, not a format: no topology, and the {f['symbols']:,} distinct "
                 f"symbols of its 4 models (for {f['values']:,} coded values) are not charged"),
        Row(f"order-0 coder of the arc deltas with its symbol tables, {whose}",
            (round(f["entropy"] + f["table"]),) * 3, None,
            note=f"what a real static order-0 coder of the bare arcs sends: the bound plus "
                 f"{round(f['table']):,} bytes of tables (each model's distinct symbols as "
                 f"Elias-gamma gaps, their counts as Elias-gamma); still no topology"),
    ]


# ---------------------------------------------------------------------------------------------


def measure(spec: MapSpec) -> Result:
    from pmcdt import pipeline

    res = Result(spec)
    info = res.info
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        pm = pipeline.planar_map_of(DATA / spec.path, layer=spec.layer, on_error="warn")
    info["warnings"] = [str(w.message) for w in caught]
    rows, (cf, tm) = stream_rows(pm, info)
    res.rows += rows
    info.update(V=len(pm.points), K=cf.n_steiner, features=pm.n_features, grid=str(pm.grid),
                lossless=pm.grid.lossless, faces=len(pm.face_feature))
    polygons = pm.feature_polygons()
    topo, arcs = topology_rows(spec, pm, polygons, tm.features, info)
    res.rows += topo
    res.rows += feature_rows(polygons, tm.features)
    res.rows += draco_rows(pm, cf, info)
    if fmt_is_topojson(spec):
        res.rows += arc_rows(arcs, "the file's arcs")
        # The map after noding, the overlap rule and dissolving borders inside one feature can
        # have fewer vertices than the file's arcs: its own arcs are the like-for-like bound.
        _, own = fmt.topology_from_map(pm, polygons)
    else:
        own = arcs  # the topology was built from the planar map
    own_figures = arc_figures(own)
    res.rows += arc_rows(own, "the planar map's arcs", own_figures)
    info["arc_vertices"] = len(np.unique(np.concatenate(arcs), axis=0))
    # How many distinct symbols the bound's four models see for how many coded values: where
    # the two near each other, most symbols occur once and the uncharged bound falls below
    # what any coder can send.
    info["alphabet"] = {k: own_figures[k] for k in ("symbols", "values", "entropy", "table")}
    if pm.grid.method != "topojson":
        info["coarse"] = coarse_figures(spec, pm)
    info["seconds"] = time.perf_counter() - t0
    return res


def arc_figures(arcs) -> dict:
    return fmt.arc_figures([np.asarray(a, np.int64) for a in arcs])


COARSE_CELLS = 100_000


def coarse_figures(spec: MapSpec, pm) -> dict:
    """A map without a grid of its own read again onto a grid of about 1e5 cells across its
    larger extent (the issue's measured table is on such "1e5 grids"; lossy here): the compact
    geometry and the order-0 bound of that map's arcs."""
    from pmcdt import pipeline
    from pmcdt.codec import section_sizes

    extent = (pm.points.max(axis=0) - pm.points.min(axis=0)) * np.asarray(pm.grid.scale)
    precision = float(extent.max()) / COARSE_CELLS
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pm = pipeline.planar_map_of(DATA / spec.path, layer=spec.layer, precision=precision,
                                    on_error="warn")
    data = pipeline.encode(pm)
    geometry = len(data) - section_sizes(data)["ATTR"]
    f = arc_figures(fmt.topology_from_map(pm, pm.feature_polygons())[1])
    return {"precision": precision, "V": len(pm.points), "geometry": geometry,
            "entropy": f["entropy"], "table": f["table"], "symbols": f["symbols"],
            "values": f["values"], "max_error": pm.grid.max_error}


def smallest_anchor(res: Result, bounds: bool = True) -> tuple[str, float]:
    """The smallest exact anchor (raw, gzip or brotli), with or without the entropy bound."""
    best = ("", float("inf"))
    for r in res.rows:
        if not r.anchor or not r.exact or r.geometry is None:
            continue
        if not bounds and r.label.startswith("static"):
            continue
        for how, v in zip(("raw", "gzip", "brotli"), r.geometry):
            if v < best[1]:
                kind = "" if r.label.startswith("static") else f" ({how})"
                best = (r.label + kind, v)
    return best


def _cell(v: float, V: int, per_vertex: bool = True) -> str:
    s = f"{round(v):,}"
    return f"{s} ({v / V:.2f})" if per_vertex else s


def render(results: list[Result], started: str, elapsed: float, loads: tuple) -> str:
    import pyogrio

    la = ", ".join(f"{x:.2f}" for x in loads[0])
    lb = ", ".join(f"{x:.2f}" for x in loads[1])
    versions = [
        f"pmcdt {package_version('pmcdt')} (git {git_revision()})",
        f"geobuf {package_version('geobuf')} (protobuf {package_version('protobuf')})",
        f"DracoPy {package_version('DracoPy')}",
        f"brotli {package_version('brotli')}",
        f"pyogrio {package_version('pyogrio')} (GDAL {pyogrio.__gdal_version_string__})",
        f"shapely {package_version('shapely')}",
        f"numpy {np.__version__}, Python {sys.version.split()[0]}",
    ]
    lines = [
        "## Sizes",
        "",
        f"- Date: {started}; the run took {elapsed:.0f} s.",
        f"- Machine: {cpu_model()}, {cores()}, {total_memory()} RAM (sizes do not depend on it).",
        f"- Load average (1, 5, 15 min): {la} at the start, {lb} at the end.",
        "- Versions: " + "; ".join(versions) + ".",
        f"- Command: `{command_line()}` (from the repository root).",
        "",
        "**Target**: the compact profile's geometry (everything but the ATTR section: "
        "nodes, Steiner points, edge bits, constraints, faces, header, framing) smaller than "
        "the smallest exact anchor, raw or compressed, on every real map. V = distinct "
        "vertices of the map, K = Steiner points of the conforming triangulation (the paper "
        "profile; the compact profile sends the segments that are not Delaunay edges as "
        "constraints instead, see `pmcdt.pipeline.resolve_budget`).",
        "",
    ]
    summary = []
    for r in results:
        i = r.info
        comp = next(x for x in r.rows if x.label == "**pmcdt compact**")
        name, best = smallest_anchor(r)
        fname, fbest = smallest_anchor(r, bounds=False)
        met = comp.geometry[0] < best
        summary.append([
            r.spec.name, f"{i['features']:,}", f"{i['V']:,}", f"{i['K']:,}",
            _cell(comp.geometry[0], i["V"]), _cell(comp.geometry[2], i["V"]),
            f"{fname}: {_cell(fbest, i['V'])}", f"{name}: {_cell(best, i['V'])}",
            f"{comp.geometry[0] / best:.3f} (brotli {comp.geometry[2] / best:.3f})",
            "**yes**" if met else f"**no** (formats: {comp.geometry[0] / fbest:.3f})",
        ])
    lines.append(markdown_table(
        ["map", "features", "V", "K", "compact geometry raw", "compact geometry brotli",
         "smallest exact format", "smallest exact anchor (bound included)",
         "compact raw / smallest anchor", "target met"],
        summary, "lrrrrrllrl"))
    n_met = sum(1 for s in summary if s[-1] == "**yes**")
    n_fmt = sum(1 for r in results
                if r.rows[0].geometry[0] < smallest_anchor(r, bounds=False)[1])
    lines += ["", f"Target met on {n_met} of {len(summary)} maps; the compact geometry is "
              f"smaller than every exact *format* (the entropy bound left out) on {n_fmt} of "
              f"{len(summary)}.", ""]
    lines += alphabet_lines(results)
    for r in results:
        i = r.info
        V = i["V"]
        lines += ["", f"### {r.spec.name}: `{r.spec.path}`"
                  + (f", object `{r.spec.layer}`" if r.spec.layer else ""), ""]
        drop = [w for w in i["warnings"] if "dropped" in w]
        lines.append(
            f"{i['features']:,} features, V = {V:,} distinct vertices "
            f"({i['arc_vertices']:,} in the TopoJSON arcs, {i['arcs']:,} arcs), "
            f"K = {i['K']:,} Steiner points when every segment is conformed (the paper "
            f"profile), {i['constrained']:,} constraints in the compact stream, "
            f"{i['faces']:,} faces; {i['grid']}."
            + (f" Dropped on reading: {'; '.join(drop)}." if drop else ""))
        cs = i["compact_sections"]
        lines += ["", "compact sections (bytes, framing included): "
                  + ", ".join(f"{k} {v:,}" for k, v in cs.items()) + ".", ""]
        rows = []
        for x in r.rows:
            g = x.geometry
            a = x.attributes
            rows.append([x.label]
                        + ([_cell(v, V) for v in g] if g else ["–"] * 3)
                        + ([_cell(v, V, False) for v in a] if a else ["–"] * 3)
                        + [x.note])
        lines.append(markdown_table(
            ["format", "geometry raw", "gzip -9", "brotli -q 11",
             "with attributes raw", "gzip -9", "brotli -q 11", "notes"], rows, "lrrrrrrl"))
    lines += ["", METHOD]
    return "\n".join(lines)


def alphabet_lines(results: list[Result]) -> list[str]:
    """Why the bound is out of reach on some maps: alphabet sizes, and the maps without a grid
    of their own on a coarser one."""
    rows = []
    for r in results:
        a, i = r.info["alphabet"], r.info
        rows.append([r.spec.name, f"{a['values']:,}", f"{a['symbols']:,}",
                     f"{a['symbols'] / a['values']:.2f}", f"{round(a['entropy']):,}",
                     f"{round(a['table']):,}", f"{i['compact_geometry'] / a['entropy']:.3f}",
                     f"{i['compact_geometry'] / (a['entropy'] + a['table']):.3f}"])
    out = ["### Why the bound is out of reach on some maps", "",
           "The static order-0 bound charges nothing for its four symbol tables. Where most "
           "symbols occur once (symbols / values near 1) it costs about log2(values) bits per "
           "value whatever the value, below the information the values carry: no coder, "
           "adaptive or static, can send the arcs in that many bits. Figures for the planar "
           "map's arcs:", "",
           markdown_table(["map", "coded values", "distinct symbols", "symbols / values",
                           "bound (bytes)", "its tables (bytes)", "compact / bound",
                           "compact / (bound + tables)"], rows, "lrrrrrrr")]
    coarse = [r for r in results if "coarse" in r.info]
    if coarse:
        rows = []
        for r in coarse:
            c = r.info["coarse"]
            rows.append([r.spec.name, f"{c['precision']:.3g}", f"{c['max_error']:.3g}",
                         f"{c['V']:,}", f"{c['geometry']:,}", f"{round(c['entropy']):,}",
                         f"{c['symbols'] / c['values']:.2f}",
                         f"{c['geometry'] / c['entropy']:.3f}",
                         f"{c['geometry'] / (c['entropy'] + c['table']):.3f}"])
        out += ["", "The maps without a grid of their own (float coordinates, read onto the "
                "finest lossless grid by default) read again onto a square grid of "
                f"{COARSE_CELLS:,} cells across their larger extent, like the issue's "
                "\"1e5 grid\" (lossy: the max error column, in CRS units):", "",
                markdown_table(["map", "cell", "max error", "V", "compact geometry",
                                "bound of its arcs", "symbols / values", "compact / bound",
                                "compact / (bound + tables)"], rows, "lrrrrrrrr")]
    return out + [""]


METHOD = """\
**Method.** Bytes per distinct vertex V in brackets. *pmcdt compact* / *paper*: the stream
`pmcdt.encode(pm, profile=...)` makes (budget "auto": in the compact profile every segment that
is not a Delaunay edge is an explicit constraint, the paper profile conforms every segment;
*every segment conformed* is the compact profile on the paper's triangulation), each decoded
again with `pmcdt.codec.decode` (feature count, vertex and Steiner counts checked) before its
row is written; *geometry* is the stream minus its ATTR section (12 bytes of framing included),
and its gzip/brotli figures compress those bytes; *with attributes* is the whole stream (ATTR
holds the ids and every attribute column, zlib-compressed JSON). All anchors carry the same map
on the same integer grid:

- *TopoJSON*: for the quantized TopoJSON files, the object alone with only the arcs it uses,
  re-indexed in file order, the file's transform, minified JSON; geometry only drops every
  `id`, `properties` and `bbox` member. nybb has float coordinates (no transform): its arcs are
  moved onto the stream's grid (consecutive repeats dropped) under a transform equal to that
  grid. For the shapefiles, a topology built from the planar map: arcs are the chains of map
  segments between junctions, numbered in order of first use. *with attributes* keeps `id`
  and `properties` (the file's, or for built topologies the same id and columns as ATTR).
- *GeoJSON*: the features' polygons (`PlanarMap.feature_polygons()`, the map the stream
  decodes to) as a minified FeatureCollection in integer grid coordinates (the grid's origin
  and cell, a few dozen bytes, go along as in the stream's header); geometry only has
  `"properties": null` and no id.
- *Geobuf*: PyPI `geobuf` of that GeoJSON with precision 0 (coordinates are grid integers, so
  precision 0 is exact; decoded and compared).
- *FlatGeobuf*: GDAL's driver through pyogrio, no attribute column, no CRS,
  `SPATIAL_INDEX=NO` (the R-tree serves queries, not the map); read back and compared.
- *Draco*: PyPI `DracoPy`, compression level 10, the triangulation as a mesh with positions
  (x - min x, y - min y, 0), `quantization_range = 2^bits - 1` and `quantization_origin = 0`,
  so the quantization step is exactly one grid cell and `bits` (the bit length of the largest
  extent, at most 30) is the finest setting that adds nothing. The mesh is decoded and
  compared as sets of points and triangles. DracoPy passes positions as float32, and Draco
  quantizes them with float32 arithmetic, which is exact only below 2^23 cells: on wider grids
  the mesh comes back moved and the row is not counted as an anchor. A Draco mesh carries no
  face ids and no map-edge flags. The constrained triangulation is the canonical CDT of the
  map's segments (no Steiner points); the conforming one is the triangulation the stream
  implies (with its Steiner points).
- *arc deltas as varints*: arcs in grid coordinates; per arc its point count, its start as the
  zigzag delta from the previous arc's last point, then its zigzag deltas, x and y
  interleaved, LEB128 varints; the *raw* column is the varint stream itself. *the file's
  arcs*: those of the TopoJSON row. *the planar map's arcs*: the arcs of the map the stream
  carries, built as for the shapefiles' TopoJSON. On TopoJSON files the two differ where
  reading the map noded crossings, resolved overlaps, dissolved borders inside one feature
  (countries-50m: 2,949 such segments) or dropped a collapsed feature; the second is the
  like-for-like bound.
- *static order-0 entropy*: the entropy of the zigzag deltas inside the arcs (one model per
  axis) plus that of the arc starts coded as deltas from the previous arc's end (one model per
  axis), counts not charged; this reproduces the issue's 81,913 (counties-10m) and 149,296
  (countries-50m) bytes. It is a bound, not a stream: it carries no arc lengths, no topology
  and no faces.

*Smallest exact anchor*: the least of the raw, gzip and brotli geometry sizes of every anchor
row whose decoded form was checked exact. *Target met*: the compact geometry, raw (it is
already entropy coded), is smaller than it."""


def add_maps_option(ap: argparse.ArgumentParser) -> None:
    ap.add_argument("--maps", help="comma-separated subset of " + ",".join(m.name for m in MAPS))


def selected_maps(ap: argparse.ArgumentParser, value: str | None) -> list[MapSpec]:
    """The maps a ``--maps`` value names (all when None), in MAPS order."""
    if not value:
        return MAPS
    wanted = value.split(",")
    unknown = set(wanted) - {m.name for m in MAPS}
    if unknown:
        ap.error(f"unknown maps {sorted(unknown)}")
    return [m for m in MAPS if m.name in wanted]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_maps_option(ap)
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=True,
                    help="rewrite the sizes section of docs/benchmarks.md (default: yes)")
    args = ap.parse_args(argv)
    specs = selected_maps(ap, args.maps)
    if not DATA.is_dir():
        print(f"no data folder {DATA}", file=sys.stderr)
        return 2
    started, t0, load0 = utc_now(), time.perf_counter(), load_average()
    results = []
    for spec in specs:
        res = measure(spec)
        results.append(res)
        comp = res.rows[0].geometry[0]
        name, best = smallest_anchor(res)
        print(f"{spec.name}: V={res.info['V']:,} K={res.info['K']:,} compact geometry "
              f"{comp:,} bytes, smallest anchor {name} {best:,.0f} -> {comp / best:.3f} "
              f"({res.info['seconds']:.1f} s)", flush=True)
        if "cdt_bug" in res.info:
            print(f"  pmcdt.constrained_delaunay gave {res.info['cdt_bug']} degenerate "
                  "triangles; Triangle used for the Draco CDT row", flush=True)
    body = render(results, started, time.perf_counter() - t0, (load0, load_average()))
    print(body)
    if args.write:
        print(f"wrote {write_doc_section(SECTION, body, DOC)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
