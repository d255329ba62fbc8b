"""Benchmark: Steiner points on thin fans, pmcdt against CGAL's make_conforming_Delaunay_2.

Run from the repository root with the test environment::

    .venv/bin/python bench/fans.py              # 300 fans, writes docs/benchmarks.md
    .venv/bin/python bench/fans.py --fans 1000 --no-write

The fans are those of ``tests/test_conforming.py`` (``seeded_fans``: rays from one apex with
gaps falling geometrically from up to 2 degrees down to 0.01-1 degree, 2-60 rays, lengths
10^4-10^8 cells, optionally varied and closed by a rim), drawn from a fixed seed.  pmcdt
conforms every segment on the grid (no budget) or names the wedge it cannot conform; CGAL
places its points at doubles, off the grid.  Points are counted on the fans both conform.
"""

from __future__ import annotations

import argparse
import sys
import time

from _common import (
    ROOT,
    command_line,
    git_revision,
    load_average,
    markdown_table,
    utc_now,
    write_doc_section,
)

sys.path.insert(0, str(ROOT / "tests"))
from test_conforming import cgal_conforming_steiner, seeded_fans  # noqa: E402

import pmcdt  # noqa: E402

SECTION = "fans"


def measure(n: int, seed: int) -> dict:
    """Per fan: pmcdt's Steiner points (None when named) and CGAL's."""
    rows = []
    for pts, seg in seeded_fans(n, seed):
        try:
            ours = int(pmcdt.conforming_delaunay(pts, seg).n_steiner)
        except RuntimeError as e:
            if "cannot be conformed on the grid" not in str(e):
                raise
            ours = None
        rows.append((ours, cgal_conforming_steiner(pts, seg)))
    return rows


def summary(rows) -> list[list[str]]:
    both = [(o, c) for o, c in rows if o is not None]
    worse = [o / c for o, c in both if o > c and c > 0]
    return [[f"{len(rows):,}", f"{len(both):,}", f"{len(rows) - len(both):,}",
             f"{sum(o for o, _ in both):,}", f"{sum(c for _, c in both):,}",
             f"{sum(o < c for o, c in both):,}", f"{sum(o == c for o, c in both):,}",
             f"{sum(o > c for o, c in both):,}", f"{max(worse):.2f}" if worse else "-"]]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--fans", type=int, default=300)
    ap.add_argument("--seed", type=int, default=2026)
    ap.add_argument("--write", action=argparse.BooleanOptionalAction, default=True)
    args = ap.parse_args()
    start, load0 = time.time(), load_average()[0]
    rows = measure(args.fans, args.seed)
    peak = max(load0, load_average()[0])
    table = markdown_table(["fans", "conformed", "named", "pmcdt points", "CGAL points",
                            "fewer", "as many", "more", "worst ratio"], summary(rows), "rrrrrrrrr")
    body = "\n".join([
        "## Thin fans: pmcdt against CGAL's make_conforming_Delaunay_2",
        "",
        f"- Date: {utc_now()}; the run took {(time.time() - start) / 60:.1f} min; "
        f"git {git_revision()}; 1-min load average {peak:.1f} (counts, not times: the load "
        "does not change them).",
        f"- Command: `{command_line()}`.",
        "- Fans: `tests/test_conforming.py` `seeded_fans` (seed "
        f"{args.seed}); points counted on the fans both conform; *named*: pmcdt reports the "
        "wedge too thin for the grid (CGAL's points are doubles, off the grid); *worst ratio*: "
        "the largest pmcdt / CGAL among the fans where pmcdt needs more.  pmcdt keeps the "
        "fewest points of four runs (circle shells around the apex in the middle third of each "
        "piece, plain projection splits, shells on grid lines across the fan, circle shells "
        "in the outer part of each piece; docs/design.md, section 4); "
        "`bench/fan_profile.py` shows where the points of single fans go.",
        "",
        table,
        "",
    ])
    print(table)
    if args.write:
        print("wrote", write_doc_section(SECTION, body))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
