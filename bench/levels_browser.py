"""The viewer refining on zoom, in chromium: counties-10m's first picture and its refinements.

    .venv/bin/python bench/levels_browser.py [--runs 5]

The viewer page (``#counties&levels``, web/src/refine.js) asks the server for the whole map's
coarsest level, draws it, then fetches only the refinements its view needs; zooming in, the
next ones.  Per step: bytes, the request to the picture drawn (fetch, decode or refine,
prepare, draw) in ms, the median of the runs, each in a fresh page, the server's answers
cached (it encodes the progressive stream once, before the runs).  Writes the "levels
browser" section of docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time

import httpx
from _common import (
    ROOT,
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
import test_viewer as tv  # noqa: E402  (the browser harness of the viewer tests)

SECTION = "levels browser"
DATA = ROOT / "tests" / "data" / "real" / "counties-10m.json"


def steps_of(page) -> list[dict]:
    return page.evaluate("pmcdtViewer.state.requests.filter((r) => r.pictureMs !== undefined)"
                         ".map((r) => ({url: r.url, bytes: r.bytes, ms: r.pictureMs,"
                         " fetch: r.fetchMs, decode: r.decodeMs}))")


def run(runs: int) -> tuple[list[list[dict]], str, list[float]]:
    from live import running
    from playwright.sync_api import sync_playwright

    from pmcdt.server import create_app
    from pmcdt.server.viewer import viewer_options

    app = create_app([DATA], precompute=False, **viewer_options())
    cid = next(k for k in app.state.collections if "counties" in k)
    out = []
    with running(app) as base, sync_playwright() as pw, \
            tempfile.TemporaryDirectory() as profile:
        with httpx.Client(base_url=base, timeout=600) as http:  # the server encodes once
            t = time.perf_counter()
            http.get(f"/collections/{cid}/map", params={"level": "0"}).raise_for_status()
            encode_s = time.perf_counter() - t
        ctx = tv.launch(pw, profile)
        try:
            for _ in range(runs + 1):  # the first run warms the browser's caches up
                page = ctx.new_page()
                page.goto(f"{base}/#{cid}&levels")
                page.wait_for_function("window.pmcdtViewer && pmcdtViewer.state.streams >= 1"
                                       " && pmcdtViewer.idle()", timeout=120_000)
                page.wait_for_timeout(300)
                page.wait_for_function("pmcdtViewer.idle()", timeout=120_000)
                w, h = tv.VIEWPORT["width"], tv.VIEWPORT["height"]
                page.mouse.move(w * 0.5, h * 0.5)
                for _ in range(12):  # zoom in: the finer levels come as refinements
                    page.mouse.wheel(0, -300)
                    page.wait_for_timeout(400)
                    page.wait_for_function("pmcdtViewer.idle()", timeout=120_000)
                out.append(steps_of(page))
                page.close()
        finally:
            ctx.close()
    return out[1:], cid, [encode_s]


def render(runs: list[list[dict]], started: str, loads, encode_s: float) -> str:
    n = min(len(r) for r in runs)
    rows = []
    for k in range(n):
        url = runs[0][k]["url"]
        query = url.split("?", 1)[1] if "?" in url else ""
        ms = statistics.median(r[k]["ms"] for r in runs)
        fetch = statistics.median(r[k]["fetch"] for r in runs)
        decode = statistics.median(r[k]["decode"] for r in runs)
        rows.append([query, f"{runs[0][k]['bytes']:,}", f"{ms:.0f}",
                     f"{min(r[k]['ms'] for r in runs):.0f}", f"{fetch:.0f}", f"{decode:.0f}"])
    peak = max(loads[0][0], loads[1][0])
    note = shared_machine_note(peak)
    out = ["## Levels in the viewer", "",
           f"Measured {started}: `{command_line()}`, revision {git_revision()}; {cpu_model()},"
           f" {cores()}; load average {loads[0][0]:.2f} before, {loads[1][0]:.2f} after;"
           f" Playwright {package_version('playwright')}, headless chromium, median of"
           f" {len(runs)} fresh pages after a warm-up.", ""]
    if note:
        out += [note, ""]
    out += ["counties-10m in the viewer's refining mode (`#counties&levels`, web/src/refine.js):"
            " the whole map's coarsest level first, then only the refinements the view needs"
            " (`map?from=K&level=L`), then zooming in (the wheel, 12 steps), the next ones."
            " *ms*: the request to the picture drawn (fetch from the local server, decode or"
            " refine by insertion, prepare the paths, draw). The server's progressive stream"
            f" was encoded once before the runs ({encode_s:.1f} s).", "",
            markdown_table(["request", "bytes", "ms (median)", "ms (min)", "of which fetch",
                            "decode + prepare"], rows, "lrrrrr"), ""]
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=5)
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=True)
    args = ap.parse_args(argv)
    started, load0 = utc_now(), load_average()
    runs, _cid, (encode_s,) = run(args.runs)
    body = render(runs, started, (load0, load_average()), encode_s)
    print(body)
    if args.write:
        print(f"wrote {write_doc_section(SECTION, body)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
