"""Benchmark: pmcdt's conforming Delaunay triangulation against Triangle and CGAL.

Run from the repository root with the test environment (``make build`` creates it)::

    .venv/bin/python bench/conforming.py              # every real map, writes docs/benchmarks.md
    .venv/bin/python bench/conforming.py --quick      # two small maps, prints only
    .venv/bin/python bench/conforming.py --maps sids2,states-10m.json --repeat 3

Every map of ``../shared/data/real`` is read and noded on its grid by ``tests/pslg.py`` (the
same graphs the tests use), then every (method, map) pair runs in a fresh subprocess
(``--worker``) so that its peak memory is its own.  A worker loads the noded graph, then times
`repeat` calls from numpy arrays in to the result out (conversion to the library's input type
included) and measures the peak RSS increase of the first call.  Steiner points are counted the
same way for everyone: output vertices minus input vertices.

Methods: ``pmcdt`` (`pmcdt.conforming_delaunay`, default options: every segment conformed),
Triangle ``-pD`` and ``-pcD`` (conforming Delaunay; ``-c`` keeps the convex hull), CGAL
``make_conforming_Delaunay_2`` and ``make_conforming_Gabriel_2`` (PyPI ``cgal`` SWIG bindings,
``CGAL.CGAL_Mesh_2``).  For CGAL the time is split into building the constrained triangulation
from Python (a loop over points and constraints: the bindings take no arrays) and the conforming
call itself.  CGAL and Triangle place Steiner points at arbitrary doubles, so their output is not
on the grid (rounded, it is no longer conforming); pmcdt's are grid points.

The synthetic comb (``synthetic/comb.geojson``, thin corridors) makes every conformer explode
(a first measurement found 12.4 million Steiner points for CGAL, 23.6 million for Triangle); it runs
only for pmcdt, with a cap on the Steiner points, to show that the call stops cleanly.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _common import (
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
    utc_now,
    write_doc_section,
)

sys.path.insert(0, str(ROOT / "tests"))
import pslg  # noqa: E402  (the tests' map readers)

SECTION = "conforming"
METHODS = {
    "pmcdt": "pmcdt `conforming_delaunay`",
    "triangle-pD": "Triangle `-pD`",
    "triangle-pcD": "Triangle `-pcD`",
    "cgal-delaunay": "CGAL `make_conforming_Delaunay_2`",
    "cgal-gabriel": "CGAL `make_conforming_Gabriel_2`",
}
#: The first prototype's column (Steiner points; "+ n left" = segments it could not conform).
PROTOTYPE = {"counties-10m.json": "5,493 + 20 left", "countries-50m.json": "2,039",
             "nl-gemeenten.topo.json": "139 + 1 left", "states-10m.json": "1,178 + 1 left"}
COMB_CAP = 200_000
COMB_BUDGETS = (4, 32)


# ---------------------------------------------------------------------------------------------
# worker: one method on one map, in its own process


def run_method(method: str, pts: np.ndarray, seg: np.ndarray) -> tuple[int, dict]:
    """One call from numpy arrays to the result; returns (Steiner points, extra timings)."""
    n = len(pts)
    if method == "pmcdt":
        import pmcdt

        r = pmcdt.conforming_delaunay(pts, seg)
        return r.n_steiner, {}
    if method.startswith("pmcdt-budget"):
        import pmcdt

        r = pmcdt.conforming_delaunay(pts, seg, budget=int(method.rsplit("-", 1)[1]))
        return r.n_steiner, {"constrained": int(r.constrained.size)}
    if method == "pmcdt-capped":
        import pmcdt

        try:
            r = pmcdt.conforming_delaunay(pts, seg, max_steiner=COMB_CAP)
            return r.n_steiner, {}
        except RuntimeError as e:
            return -1, {"error": str(e)[:120]}
    if method.startswith("triangle"):
        import triangle

        opts = "pD" if method == "triangle-pD" else "pcD"
        out = triangle.triangulate({"vertices": pts.astype(np.float64),
                                    "segments": seg.astype(np.int32)}, opts + "Q")
        return len(out["vertices"]) - n, {}
    if method.startswith("cgal"):
        from CGAL.CGAL_Kernel import Point_2
        from CGAL.CGAL_Mesh_2 import (
            Mesh_2_Constrained_Delaunay_triangulation_2,
            make_conforming_Delaunay_2,
            make_conforming_Gabriel_2,
        )

        t0 = time.perf_counter()
        cdt = Mesh_2_Constrained_Delaunay_triangulation_2()
        handles = [cdt.insert(Point_2(float(x), float(y))) for x, y in pts.tolist()]
        for a, b in seg.tolist():
            cdt.insert_constraint(handles[a], handles[b])
        t1 = time.perf_counter()
        if method == "cgal-delaunay":
            make_conforming_Delaunay_2(cdt)
        else:
            make_conforming_Gabriel_2(cdt)
        t2 = time.perf_counter()
        return cdt.number_of_vertices() - n, {"build": t1 - t0, "conform": t2 - t1}
    raise ValueError(method)


def import_library(method: str) -> None:
    """Import the library before timing: imports are not part of a call."""
    if method.startswith("pmcdt"):
        import pmcdt  # noqa: F401
    elif method.startswith("triangle"):
        import triangle  # noqa: F401
    else:
        import CGAL.CGAL_Kernel  # noqa: F401
        import CGAL.CGAL_Mesh_2  # noqa: F401


def worker(method: str, graph: str, repeat: int) -> None:
    import_library(method)
    data = np.load(graph)
    pts, seg = data["points"], data["segments"]
    times, extras = [], []
    with PeakMeter() as meter:
        t = time.perf_counter()
        k, extra = run_method(method, pts, seg)
        times.append(time.perf_counter() - t)
    extras.append(extra)
    for _ in range(repeat - 1):
        t = time.perf_counter()
        k2, extra = run_method(method, pts, seg)
        times.append(time.perf_counter() - t)
        extras.append(extra)
        assert k2 == k, "non-deterministic Steiner count"
    out = {"steiner": k, "median": statistics.median(times), "min": min(times),
           "peak": meter.peak_increase, "peak_method": meter.method}
    for key in ("build", "conform", "constrained"):
        if key in extras[0]:
            out[key] = statistics.median(e[key] for e in extras)
    if "error" in extras[0]:
        out["error"] = extras[0]["error"]
    print(json.dumps(out))


# ---------------------------------------------------------------------------------------------
# parent


def fmt_time(s: float) -> str:
    return f"{s * 1000:.0f} ms" if s < 10 else f"{s:.1f} s"


def fmt_mib(b: float) -> str:
    return f"{b / 2**20:.1f} MiB"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--worker", nargs=3, metavar=("METHOD", "GRAPH", "REPEAT"))
    ap.add_argument("--maps", help="comma-separated map names (default: every real map)")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--quick", action="store_true", help="two small maps, print only")
    ap.add_argument("--no-comb", action="store_true", help="skip the capped comb run")
    ap.add_argument("--timeout", type=float, default=600)
    args = ap.parse_args()
    if args.worker:
        worker(args.worker[0], args.worker[1], int(args.worker[2]))
        return

    maps = (args.maps.split(",") if args.maps else
            ["sids2", "nl-gemeenten.topo.json"] if args.quick else list(pslg.REAL_MAPS))
    methods = args.methods.split(",")
    started = time.time()
    peak_load = max(load_average())
    results: dict[tuple[str, str], dict] = {}
    sizes: dict[str, tuple[int, int]] = {}
    with tempfile.TemporaryDirectory() as tmp:
        jobs = [(m, name) for name in maps for m in methods]
        if not args.quick and not args.no_comb:
            jobs.append(("pmcdt-capped", "synthetic/comb"))
            jobs += [(f"pmcdt-budget-{b}", "synthetic/comb") for b in COMB_BUDGETS]
        graphs: dict[str, str] = {}
        for method, name in jobs:
            if name not in graphs:
                pts, seg = pslg.map_graph(name)
                sizes[name] = (len(pts), len(seg))
                graphs[name] = str(Path(tmp) / (name.replace("/", "_") + ".npz"))
                np.savez(graphs[name], points=pts, segments=seg)
            repeat = 1 if method == "pmcdt-capped" else args.repeat
            cmd = [sys.executable, __file__, "--worker", method, graphs[name], str(repeat)]
            try:
                p = subprocess.run(cmd, capture_output=True, text=True, timeout=args.timeout)
                if p.returncode != 0:
                    res = {"error": (p.stderr.strip().splitlines() or ["failed"])[-1][:120]}
                else:
                    res = json.loads(p.stdout.strip().splitlines()[-1])
            except subprocess.TimeoutExpired:
                res = {"error": f"timeout after {args.timeout:.0f} s"}
            results[(method, name)] = res
            peak_load = max(peak_load, *load_average())
            print(f"{name:24s} {method:14s} {json.dumps(res)}", flush=True)

    header = ["map (vertices / segments)", "prototype"] + [METHODS[m] for m in methods]
    rows_k, rows_t, rows_m = [], [], []
    for name in maps:
        n, s = sizes[name]
        label = f"{name} ({n:,} / {s:,})"
        rk, rt, rm = [label, PROTOTYPE.get(name, "")], [label], [label]
        for m in methods:
            r = results[(m, name)]
            if "error" in r:
                rk.append("failed")
                rt.append(r["error"][:40])
                rm.append("")
                continue
            rk.append(f"{r['steiner']:,}")
            t = f"{fmt_time(r['median'])} (min {fmt_time(r['min'])})"
            if "build" in r:
                t += f" ({fmt_time(r['conform'])} conform)"
            rt.append(t)
            rm.append(fmt_mib(r["peak"]))
        rows_k.append(rk)
        rows_t.append(rt)
        rows_m.append(rm)

    # pmcdt against Triangle -pD alternately in this process: under a varying
    # load the alternation shares the disturbance, so the ratio of the minima
    # is the steadiest comparison this machine allows.
    rows_i = []
    if "pmcdt" in methods and "triangle-pD" in methods:
        for name in maps:
            pts, seg = pslg.map_graph(name)
            best = {"pmcdt": float("inf"), "triangle-pD": float("inf")}
            for _ in range(max(15, args.repeat)):
                for m in best:
                    t = time.perf_counter()
                    run_method(m, pts, seg)
                    best[m] = min(best[m], time.perf_counter() - t)
            rows_i.append([name, fmt_time(best["pmcdt"]), fmt_time(best["triangle-pD"]),
                           f"{best['pmcdt'] / best['triangle-pD']:.2f}"])
        peak_load = max(peak_load, *load_average())

    mins = (time.time() - started) / 60
    body = ["## Conforming Delaunay triangulation", "",
            f"- Date: {utc_now()}; the run took {mins:.1f} min; git {git_revision()}.",
            f"- Machine: {cpu_model()}, {cores()}; peak 1-min load average {peak_load:.1f}.",
            f"- Versions: pmcdt {package_version('pmcdt')}, triangle "
            f"{package_version('triangle')}, cgal {package_version('cgal')}, numpy "
            f"{package_version('numpy')}.",
            f"- Command: `{command_line()}`.",
            "- Inputs: the maps of `../shared/data/real` as noded segment graphs (`tests/pslg.py`: "
            "TopoJSON arcs delta-decoded, shapefiles scaled to a 2^22 grid, noded with GEOS "
            "`union_all(..., grid_size=1)`).",
            f"- Each time: median (and min) of {args.repeat} calls in a fresh process, numpy "
            "arrays in, result out (CGAL: then the conforming call alone, the rest being the "
            "build of its triangulation from Python). Peak memory: RSS increase of the first "
            "call.",
            "- pmcdt conforms every segment (no budget), all its Steiner points are grid points, "
            "and its result satisfies the guarantees checked by `tests/test_conforming.py`; "
            "Triangle's and CGAL's points are doubles.", ""]
    note = shared_machine_note(peak_load)
    if note:
        body += [note, ""]
    cols = ["map"] + [METHODS[m] for m in methods]
    align = "l" + "r" * len(methods)
    body += ["### Steiner points", "", markdown_table(header, rows_k, "l" + align), "",
             "### Time", "", markdown_table(cols, rows_t, align), "",
             "### Peak memory", "", markdown_table(cols, rows_m, align), ""]
    if rows_i:
        body += ["### pmcdt and Triangle `-pD` alternately, one process", "",
                 f"Minimum of {max(15, args.repeat)} alternating calls each (imports done before).",
                 "", markdown_table(["map", "pmcdt", "Triangle `-pD`", "ratio"], rows_i, "lrrr"),
                 ""]
    comb = results.get(("pmcdt-capped", "synthetic/comb"))
    if comb is not None:
        n, s = sizes["synthetic/comb"]
        what = (f"stops after {fmt_time(comb['median'])} with: {comb.get('error', '')}"
                if comb.get("steiner", -1) < 0 else f"{comb['steiner']:,} Steiner points")
        body += [f"Thin corridors: `synthetic/comb` ({n:,} / {s:,}) with "
                 f"`max_steiner={COMB_CAP:,}` {what}. Triangle and CGAL are not run on it "
                 "(measured once: 23.6 million and 12.4 million Steiner points).", ""]
        for b in COMB_BUDGETS:
            rb = results.get((f"pmcdt-budget-{b}", "synthetic/comb"), {})
            if "steiner" in rb:
                body.append(f"- With `budget={b}` (Steiner points per segment): "
                            f"{rb['steiner']:,} Steiner points, {rb['constrained']:,} segments "
                            f"kept as constraints, {fmt_time(rb['median'])}, "
                            f"{fmt_mib(rb['peak'])} peak.")
        body.append("")
    text = "\n".join(body)
    print(text)
    if not args.quick:
        print(f"wrote {write_doc_section(SECTION, text)}")


if __name__ == "__main__":
    main()
