"""Benchmark: pmcdt's Delaunay triangulation against Triangle, CGAL, scipy, delaunator.

Run from the repository root with the test environment (``make test`` or ``make build`` creates
it; delaunator needs ``node``/``npm`` and ``npm ci`` in ``bench/js``)::

    .venv/bin/python bench/delaunay.py            # full run (~10 min), writes docs/benchmarks.md
    .venv/bin/python bench/delaunay.py --quick    # smoke run on small inputs, prints only
    .venv/bin/python bench/delaunay.py --repeat 3 --inputs uniform,grid-shuffled

Every (library, input) pair runs in a fresh subprocess (``--worker``) so that its peak memory is
its own: the worker loads the points, converts them to the library's input type, then times
`repeat` calls and measures the peak RSS increase of the first one (see `_common.PeakMeter`).
Each worker also reports the triangle count it got, which the parent compares with the exact
``2n - h - 2`` (``h`` = points on the convex hull, collinear ones included) computed here
independently of every library.  Counts are reported, never asserted: the libraries agree on
the count of any triangulation of the points, not on the triangles.
"""

from __future__ import annotations

import argparse
import gc
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from _common import (
    DATA,
    DOC,
    ROOT,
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

SECTION = "delaunay"
JS_DIR = Path(__file__).resolve().parent / "js"
SEED = 20240602
#: scipy (Qhull) takes ~13 s per million points: never more repeats than this.
SCIPY_MAX_REPEAT = 5

#: Rows of every table, in order: key -> label.
LIBRARIES = {
    "pmcdt": "pmcdt.delaunay",
    "pmcdt-edges": "pmcdt.delaunay_edges",
    "triangle": "Triangle",
    "cgal": "CGAL insert",
    "cgal-points": "CGAL Point_2 list (not in CGAL insert)",
    "scipy": "scipy.spatial.Delaunay",
    "delaunator": "delaunator (node)",
}
#: Libraries measured by one worker together with the key it is launched as.
COMPANIONS = {"cgal": ["cgal-points"]}


# ---------------------------------------------------------------------------------------------
# Inputs.


def uniform_points(n: int, seed: int = SEED) -> np.ndarray:
    """`n` distinct uniform random points of ``[0, 2**30)^2`` in random order (fixed seed)."""
    rng = np.random.default_rng(seed)
    keys = np.empty(0, dtype=np.int64)
    while len(keys) < n:
        more = rng.integers(0, 1 << 60, size=n - len(keys) + 16, dtype=np.int64)
        keys = np.concatenate([keys, more])
        # Keep the first occurrence of every point, in drawing order: np.unique alone would
        # sort the points and hand the libraries a presorted input.
        _, first = np.unique(keys, return_index=True)
        keys = keys[np.sort(first)]
    keys = keys[:n]
    return np.stack([keys >> 30, keys & ((1 << 30) - 1)], axis=1).astype(np.int32)


def grid_points(side: int, shuffled: bool, seed: int = SEED) -> np.ndarray:
    """The ``side x side`` integer grid, sorted by ``(x, y)`` or in random order."""
    x, y = np.divmod(np.arange(side * side, dtype=np.int64), side)
    pts = np.stack([x, y], axis=1).astype(np.int32)
    if shuffled:
        pts = pts[np.random.default_rng(seed).permutation(len(pts))]
    return pts


def topojson_vertices(path: Path) -> np.ndarray:
    """Distinct quantized vertices of a TopoJSON file with a ``transform``.

    The arcs of a quantized TopoJSON are delta-encoded integers: the cumulative sum of each arc
    gives its positions on the integer grid (the ``transform`` would map them to longitude and
    latitude, which pmcdt does not want).  ``np.unique`` leaves them sorted by ``(x, y)``.
    """
    topo = json.loads(path.read_text())
    if "transform" not in topo:
        raise ValueError(f"{path}: not a quantized TopoJSON (no 'transform')")
    arcs = [np.cumsum(np.asarray(a, dtype=np.int64), axis=0) for a in topo["arcs"] if len(a)]
    pts = np.unique(np.concatenate(arcs), axis=0)
    return pts.astype(np.int32)


@dataclass
class Input:
    key: str
    title: str
    points: np.ndarray
    expected_triangles: int = 0
    hull: int = 0


def make_inputs(quick: bool, wanted: set[str] | None) -> list[Input]:
    n, side = (20_000, 141) if quick else (1_000_000, 1000)
    countries = DATA / "real" / "countries-50m.json"
    makers = {
        "uniform": (f"{n:,} uniform random points in [0, 2^30)^2 (seed {SEED}, distinct)",
                    lambda: uniform_points(n)),
        "grid-sorted": (f"{side}x{side} integer grid ({side * side:,} points), sorted by (x, y)",
                        lambda: grid_points(side, shuffled=False)),
        "grid-shuffled": (f"{side}x{side} integer grid ({side * side:,} points), shuffled "
                          f"(seed {SEED})", lambda: grid_points(side, shuffled=True)),
        "countries-50m": ("distinct vertices of countries-50m.json (quantized TopoJSON, sorted "
                          "by np.unique)", lambda: topojson_vertices(countries)),
    }
    out = []
    for key, (title, make) in makers.items():
        if wanted and key not in wanted:
            continue
        if key == "countries-50m" and not countries.exists():
            print(f"skipping {key}: {countries} is missing", file=sys.stderr)
            continue
        pts = make()
        h = hull_point_count(pts)
        inp = Input(key, title, pts, hull=h)
        inp.expected_triangles = 2 * len(pts) - h - 2 if h < len(pts) or h == 0 else 0
        out.append(inp)
    return out


# ---------------------------------------------------------------------------------------------
# Exact hull point count, independent of every library under test.


def _cross(a: np.ndarray, b: np.ndarray, p: np.ndarray) -> np.ndarray:
    """Exact orientation of (a, b, p) for int64 coordinates below 2**30 (no overflow)."""
    return (b[0] - a[0]) * (p[..., 1] - a[1]) - (b[1] - a[1]) * (p[..., 0] - a[0])


def _strict_hull(pts: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """Counter-clockwise strict convex hull (no collinear vertices) by Andrew's monotone chain."""
    pts = sorted(set(pts))
    if len(pts) < 3:
        return pts

    def chain(seq: list[tuple[int, int]]) -> list[tuple[int, int]]:
        out: list[tuple[int, int]] = []
        for p in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (p[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (p[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(p)
        return out

    lower, upper = chain(pts), chain(pts[::-1])
    return lower[:-1] + upper[:-1]


def hull_point_count(points: np.ndarray) -> int:
    """Number of points on the convex hull boundary, collinear ones included (exact).

    Returns ``len(points)`` when all points are collinear (no triangle at all).
    """
    p = points.astype(np.int64)
    if len(p) < 3:
        return len(p)
    # Cheap exact filter: a point strictly inside the hull of the extreme points (in x, y, x+y,
    # x-y) cannot be on the hull, which drops almost every point of the large inputs.
    ext = {tuple(p[i]) for f in (p[:, 0], p[:, 1], p[:, 0] + p[:, 1], p[:, 0] - p[:, 1])
           for i in (int(np.argmin(f)), int(np.argmax(f)))}
    poly = _strict_hull([(int(x), int(y)) for x, y in ext])
    cand = p
    if len(poly) >= 3:
        inside = np.ones(len(p), dtype=bool)
        for a, b in zip(poly, poly[1:] + poly[:1], strict=True):
            inside &= _cross(np.array(a), np.array(b), p) > 0
        cand = p[~inside]
    hull = _strict_hull([(int(x), int(y)) for x, y in cand])
    if len(hull) < 3:
        return len(p)
    count = len(hull)
    for a, b in zip(hull, hull[1:] + hull[:1], strict=True):
        a_, b_ = np.array(a), np.array(b)
        on_line = _cross(a_, b_, cand) == 0
        lo, hi = np.minimum(a_, b_), np.maximum(a_, b_)
        within = ((cand >= lo) & (cand <= hi)).all(axis=1)
        count += int((on_line & within).sum()) - 2  # the two endpoints are hull vertices
    return count


# ---------------------------------------------------------------------------------------------
# Workers: one library, one input, in a fresh process.


def _timed(fn, repeat: int) -> tuple[list[float], object, PeakMeter]:
    """Call `fn` `repeat` times; the first call is also measured for peak memory."""
    times: list[float] = []
    result = meter = None
    for i in range(repeat):
        result = None  # free the previous result before the next call
        gc.collect()
        if i == 0:
            with PeakMeter() as meter:
                t0 = time.perf_counter()
                result = fn()
                t1 = time.perf_counter()
        else:
            t0 = time.perf_counter()
            result = fn()
            t1 = time.perf_counter()
        times.append(t1 - t0)
    return times, result, meter


def _record(key: str, times: list[float], count: int, meter: PeakMeter, **extra) -> dict:
    return {"lib": key, "times": times, "count": count, "peak": meter.peak_increase,
            "peak_method": meter.method, **extra}


def run_worker(lib: str, points_path: Path, repeat: int) -> list[dict]:
    pts = np.load(points_path)
    if lib == "pmcdt":
        import pmcdt

        times, tri, meter = _timed(lambda: pmcdt.delaunay(pts), repeat)
        return [_record(lib, times, len(tri), meter)]
    if lib == "pmcdt-edges":
        import pmcdt

        times, edges, meter = _timed(lambda: pmcdt.delaunay_edges(pts), repeat)
        return [_record(lib, times, len(edges), meter, kind="edges")]
    if lib == "triangle":
        import triangle

        # Plain Delaunay triangulation of the vertices (no switches: no PSLG, no quality).
        f64 = np.ascontiguousarray(pts, dtype=np.float64)
        times, out, meter = _timed(lambda: triangle.triangulate({"vertices": f64}, ""), repeat)
        return [_record(lib, times, len(out["triangles"]), meter,
                        vertices=len(out["vertices"]))]
    if lib == "scipy":
        from scipy.spatial import Delaunay

        f64 = np.ascontiguousarray(pts, dtype=np.float64)
        times, d, meter = _timed(lambda: Delaunay(f64), repeat)
        # Qhull may leave out points it judges coplanar (listed in `coplanar`): report them.
        return [_record(lib, times, len(d.simplices), meter, coplanar=len(d.coplanar))]
    if lib == "cgal":
        from CGAL.CGAL_Kernel import Point_2
        from CGAL.CGAL_Triangulation_2 import Delaunay_triangulation_2

        coords = np.ascontiguousarray(pts, dtype=np.float64).tolist()
        build_times, insert_times = [], []
        plist = dt = None
        for i in range(repeat):
            plist = dt = None
            gc.collect()
            with PeakMeter() as build_meter:
                t0 = time.perf_counter()
                plist = [Point_2(x, y) for x, y in coords]
                t1 = time.perf_counter()
            dt = Delaunay_triangulation_2()
            gc.collect()
            # The list overload wraps CGAL's range insert, which copies the points into a
            # vector, spatially sorts them (Hilbert order, Multiscale_sort) and inserts them with
            # the previous vertex as location hint: CGAL's fast path.
            with PeakMeter() as insert_meter:
                t2 = time.perf_counter()
                dt.insert(plist)
                t3 = time.perf_counter()
            build_times.append(t1 - t0)
            insert_times.append(t3 - t2)
            if i == 0:
                first_build, first_insert = build_meter, insert_meter
                faces, vertices = dt.number_of_faces(), dt.number_of_vertices()
        return [_record("cgal", insert_times, faces, first_insert, vertices=vertices),
                _record("cgal-points", build_times, -1, first_build)]
    raise ValueError(f"unknown library {lib!r}")


def delaunator_available() -> str | None:
    """None when delaunator can run, else the reason it cannot."""
    if shutil.which("node") is None:
        return "node is not installed (install Node.js to benchmark delaunator)"
    if not (JS_DIR / "node_modules" / "delaunator" / "package.json").exists():
        return f"delaunator is not installed: run `npm ci` in {JS_DIR.relative_to(ROOT)}"
    return None


def launch(lib: str, npy: Path, f64: Path, repeat: int) -> list[dict]:
    """Run one (library, input) measurement in a fresh process and return its records."""
    if lib == "delaunator":
        cmd = ["node", str(JS_DIR / "delaunator_run.mjs"), str(f64), str(repeat)]
    else:
        cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", lib, "--points",
               str(npy), "--repeat", str(repeat)]
    out = subprocess.run(cmd, cwd=JS_DIR if lib == "delaunator" else ROOT, capture_output=True,
                         text=True)
    if out.returncode != 0:
        last = out.stderr.strip().splitlines()[-1:] or [f"exit status {out.returncode}"]
        raise RuntimeError(f"{lib} worker failed: {last[0]}\n{out.stderr}")
    recs = json.loads(out.stdout.strip().splitlines()[-1])
    if lib == "delaunator":
        recs["lib"] = "delaunator"
        recs = [recs]
    return recs


# ---------------------------------------------------------------------------------------------
# Parent: inputs, workers, tables.


@dataclass
class Result:
    lib: str
    times: list[float]
    count: int
    peak: float | None
    peak_method: str
    extra: dict = field(default_factory=dict)

    @property
    def median(self) -> float:
        return statistics.median(self.times)


def count_note(inp: Input, r: Result) -> str:
    if r.lib == "cgal-points":
        return "-"
    n, h = len(inp.points), inp.hull
    expected = 3 * n - h - 3 if r.lib == "pmcdt-edges" else inp.expected_triangles
    unit = "edges" if r.lib == "pmcdt-edges" else ""
    notes = []
    if r.count == expected:
        notes.append("ok")
    else:
        notes.append(f"**expected {expected:,}**")
    if r.extra.get("coplanar"):
        notes.append(f"{r.extra['coplanar']:,} points left out as coplanar")
    if "vertices" in r.extra and r.extra["vertices"] != n:
        notes.append(f"{r.extra['vertices']:,} vertices of {n:,}")
    return f"{r.count:,} {unit}".strip() + " " + ", ".join(notes)


def table(inp: Input, results: list[Result]) -> str:
    base = next((r.median for r in results if r.lib == "pmcdt"), None)
    rows = []
    n = len(inp.points)
    for r in results:
        ratio = f"{r.median / base:.2f}" if base else "-"
        peak = f"{r.peak / n:.0f}" if r.peak is not None else "-"
        rows.append([LIBRARIES[r.lib], f"{r.median:.3f}", f"{min(r.times):.3f}", ratio, peak,
                     str(len(r.times)), count_note(inp, r)])
    head = (f"### {inp.key}: {inp.title}\n\n"
            f"n = {n:,}, hull points h = {inp.hull:,}, expected triangles 2n - h - 2 = "
            f"{inp.expected_triangles:,}.\n\n")
    return head + markdown_table(
        ["library", "median s", "min s", "ratio to pmcdt", "peak bytes/point", "runs",
         "triangles (check)"], rows, "lrrrrrl")


def versions(delaunator_version: str | None) -> list[str]:
    import pmcdt

    node = "not installed"
    if shutil.which("node"):
        node = subprocess.run(["node", "--version"], capture_output=True,
                              text=True).stdout.strip()
    return [
        f"pmcdt {pmcdt.__version__} (git {git_revision()})",
        f"Triangle (PyPI `triangle`) {package_version('triangle')}",
        f"CGAL (PyPI `cgal`) {package_version('cgal')}",
        f"scipy {package_version('scipy')}",
        f"delaunator {delaunator_version or 'not run'} under node {node}",
        f"numpy {package_version('numpy')}, Python {sys.version.split()[0]}",
    ]


METHOD = """\
**Method.** Each row is one library on one input, measured in a fresh subprocess: the worker
loads the points (int32), converts them to the library's own input type (float64 array for
Triangle, scipy and delaunator; a list of `Point_2` for CGAL), then times `runs` calls. *median
s* and *min s* are the median and the fastest of those calls (wall clock, `time.perf_counter` in
Python, `process.hrtime.bigint()` in node); *ratio to pmcdt* is the median divided by the median
of `pmcdt.delaunay` on the same input. Timed calls: `pmcdt.delaunay(pts)` and
`pmcdt.delaunay_edges(pts)` (validation included), `triangle.triangulate({'vertices': pts}, '')`,
`Delaunay_triangulation_2().insert(list_of_Point_2)` (the range overload, which spatially sorts
the points; building the `Point_2` list is timed separately in its own row and not included),
`scipy.spatial.Delaunay(pts)` (at most 5 runs: Qhull takes ~13 s per million points), and
`new Delaunator(coords)` inside node (the points reach node through a little-endian float64
file, read before timing).

*peak bytes/point* is the peak resident-set increase of the first call divided by the number of
points: just before the call the worker resets the kernel's high-water mark to the current RSS
(writing `5` to `/proc/self/clear_refs`), reads `VmRSS`, makes the call, then reads `VmHWM` from
`/proc/self/status`; the figure is `(VmHWM - VmRSS before) / n`. It counts every page the call
touched, its output included (pmcdt's and Triangle's triangle arrays, CGAL's triangulation, the
scipy object, delaunator's typed arrays), and not the input, which was resident before. For node
it includes whatever the garbage collector had not returned yet.

*triangles (check)* is the number of triangles returned (edges for `delaunay_edges`), checked
against `2n - h - 2` (`3n - h - 3` edges) with `h` the number of points on the convex hull,
collinear ones included, computed exactly by the script itself. Every triangulation of the points
that uses all of them has exactly that many triangles, so the check catches dropped points or
degenerate extra triangles, not a non-Delaunay result; on the grids Triangle, CGAL and the others
pick other diagonals among cocircular points than pmcdt's canonical rule, which agree with pmcdt
only after `pmcdt.canonicalize`.
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=None,
                    help="timed calls per library and input (default 5, 1 with --quick); "
                         f"scipy never does more than {SCIPY_MAX_REPEAT}")
    ap.add_argument("--quick", action="store_true",
                    help="small inputs (20,000 points, 141x141 grid): a smoke run that only "
                         "prints unless --write is given")
    ap.add_argument("--libs", help="comma-separated subset of " + ",".join(LIBRARIES))
    ap.add_argument("--inputs", help="comma-separated subset of uniform, grid-sorted, "
                                     "grid-shuffled, countries-50m")
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=None,
                    help="write the tables into docs/benchmarks.md (default: yes, except with "
                         "--quick)")
    ap.add_argument("--worker", help=argparse.SUPPRESS)
    ap.add_argument("--points", type=Path, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args.worker:
        print(json.dumps(run_worker(args.worker, args.points, args.repeat)))
        return 0

    repeat = args.repeat or (1 if args.quick else 5)
    write = args.write if args.write is not None else not args.quick
    libs = [k for k in LIBRARIES if k not in sum(COMPANIONS.values(), [])]
    if args.libs:
        wanted = set(args.libs.split(","))
        unknown = wanted - set(LIBRARIES)
        if unknown:
            ap.error(f"unknown libraries: {', '.join(sorted(unknown))}")
        libs = [k for k in libs if k in wanted or set(COMPANIONS.get(k, [])) & wanted]
    skipped: list[str] = []
    if "delaunator" in libs:
        reason = delaunator_available()
        if reason:
            print(f"skipping delaunator: {reason}", file=sys.stderr)
            skipped.append(f"delaunator skipped: {reason}.")
            libs.remove("delaunator")

    load_start = load_average()
    loads = [load_start]  # sampled after every worker: the busiest moment is what matters
    started = utc_now()
    t_start = time.monotonic()
    inputs = make_inputs(args.quick, set(args.inputs.split(",")) if args.inputs else None)
    if not inputs:
        ap.error("no input selected")

    sections = []
    delaunator_version = None
    with tempfile.TemporaryDirectory(prefix="pmcdt-bench-") as tmp:
        for inp in inputs:
            npy, f64 = Path(tmp) / f"{inp.key}.npy", Path(tmp) / f"{inp.key}.f64"
            np.save(npy, inp.points)
            inp.points.astype("<f8").tofile(f64)
            results: list[Result] = []
            for lib in libs:
                r = min(repeat, SCIPY_MAX_REPEAT) if lib == "scipy" else repeat
                print(f"[{time.monotonic() - t_start:6.0f} s] {inp.key}: {lib} x{r}",
                      file=sys.stderr, flush=True)
                try:
                    recs = launch(lib, npy, f64, r)
                except RuntimeError as e:
                    print(e, file=sys.stderr)
                    skipped.append(f"{LIBRARIES[lib]} failed on {inp.key}: "
                                   f"{str(e).splitlines()[0]}")
                    continue
                finally:
                    loads.append(load_average())
                for rec in recs:
                    if rec["lib"] == "delaunator":
                        delaunator_version = rec.pop("version")
                        rec.pop("node", None)
                    results.append(Result(rec.pop("lib"), rec.pop("times"), rec.pop("count"),
                                          rec.pop("peak"), rec.pop("peak_method"), rec))
            order = list(LIBRARIES)
            results.sort(key=lambda r: order.index(r.lib))
            sections.append(table(inp, results))
            print("\n" + sections[-1] + "\n", flush=True)
            methods = {r.peak_method for r in results}
            if methods != {"VmHWM reset"}:
                skipped.append("Peak memory could not always reset VmHWM "
                               f"({', '.join(sorted(methods))}): those figures are upper bounds.")
    elapsed = time.monotonic() - t_start
    load_end = load_average()

    la = ", ".join(f"{x:.2f}" for x in load_start)
    lb = ", ".join(f"{x:.2f}" for x in load_end)
    header = [
        "## Delaunay triangulation",
        "",
        f"- Date: {started}; the run took {elapsed / 60:.1f} min.",
        f"- Machine: {cpu_model()}, {cores()}, {total_memory()} RAM, "
        f"{os.uname().sysname} {os.uname().release}.",
        f"- Load average (1, 5, 15 min): {la} at the start, {lb} at the end; highest 1-min "
        f"value sampled after each measurement: {max(x[0] for x in loads + [load_end]):.2f} "
        "(this benchmark itself accounts for about 1).",
        "- Versions: " + "; ".join(versions(delaunator_version)) + ".",
        f"- Command: `{command_line()}` (from the repository root; {repeat} timed "
        f"call{'s' if repeat > 1 else ''} per library and input, scipy at most "
        f"{SCIPY_MAX_REPEAT}).",
    ]
    note = shared_machine_note(max(x[0] for x in loads + [load_end]))
    body = "\n".join(header) + "\n\n" + (note + "\n\n" if note else "")
    body += "".join(f"{s}\n\n" for s in skipped)
    body += "\n\n".join(sections) + "\n\n" + METHOD
    print("\n".join(header[2:]))
    if note:
        print("\n" + note)
    for line in skipped:
        print(line)
    if write:
        path = write_doc_section(SECTION, body, DOC)
        print(f"wrote {path.relative_to(ROOT)} (section {SECTION})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
