"""Single thin fans: where pmcdt's and CGAL's Steiner points go, and what the grid allows.

Run from the repository root with the test environment::

    .venv/bin/python bench/fan_profile.py 146 245     # fans of bench/fans.py (seed 2026)

Per fan: the gaps at the apex, the ray lengths, the shortest segment; the tolerance r * theta^2
(cells) the Delaunay test leaves a point on a shell at CGAL's smallest radius; how far from a
circle of that radius the nearest grid point within one cell of each ray lies (rays near a grid
axis hold grid points on a circle only every few tenths of a cell); then both point sets: counts,
points per ray, radii from the apex, how many of CGAL's are off the grid or within a cell of
another vertex.  Prints only; writes nothing.
"""

from __future__ import annotations

import argparse
import itertools
import sys

import numpy as np
from _common import ROOT
from scipy.spatial import cKDTree

sys.path.insert(0, str(ROOT / "tests"))
from test_conforming import cgal_conforming, seeded_fans  # noqa: E402

import pmcdt  # noqa: E402


def cgal_vertices(points, segments) -> np.ndarray:
    """Every vertex of CGAL's make_conforming_Delaunay_2 (inputs first), as doubles."""
    cdt = cgal_conforming(points, segments)
    return np.array([[v.point().x(), v.point().y()] for v in cdt.finite_vertices()])


def circle_miss(apex: np.ndarray, far: np.ndarray, radius: float, box: int = 8) -> float:
    """Distance to the circle of `radius` around `apex` of the nearest grid point within one
    cell of the ray towards `far` (searched `box` cells around the ray's crossing)."""
    d = (far - apex).astype(float)
    length = np.hypot(*d)
    x0, y0 = np.floor(apex + d / length * radius).astype(np.int64)
    gx, gy = np.meshgrid(np.arange(x0 - box, x0 + box + 2), np.arange(y0 - box, y0 + box + 2))
    qx, qy = gx.ravel() - apex[0], gy.ravel() - apex[1]
    near = np.abs(qx * d[1] - qy * d[0]) <= length
    return float(np.min(np.abs(np.hypot(qx[near], qy[near]) - radius)))


def per_ray(points: np.ndarray, apex: np.ndarray, ray_angles: np.ndarray) -> np.ndarray:
    ang = np.arctan2(points[:, 1] - apex[1], points[:, 0] - apex[0])
    return np.bincount(np.argmin(np.abs(ang[:, None] - ray_angles[None, :]), axis=1),
                       minlength=len(ray_angles))


def profile(index: int, pts: np.ndarray, seg: np.ndarray) -> None:
    apex_i = int(np.argmax(np.bincount(seg.ravel(), minlength=len(pts))))
    apex = pts[apex_i]
    far = np.array([b if a == apex_i else a for a, b in seg if apex_i in (a, b)])
    vec = (pts[far] - apex).astype(float)
    order = np.argsort(np.arctan2(vec[:, 1], vec[:, 0]))
    far, vec = far[order], vec[order]
    angles = np.arctan2(vec[:, 1], vec[:, 0])
    gaps = np.diff(angles)
    lengths = np.hypot(*vec.T)
    seg_len = np.hypot(*(pts[seg[:, 0]] - pts[seg[:, 1]]).T.astype(float))
    print(f"fan {index}: {len(pts)} points, {len(seg)} segments ({len(far)} rays from point "
          f"{apex_i}), directions {np.degrees(angles.min()):.1f} to "
          f"{np.degrees(angles.max()):.1f} degrees")
    print(f"  gaps {np.degrees(gaps.min()):.3f} to {np.degrees(gaps.max()):.3f} degrees; rays "
          f"{lengths.min():,.0f} to {lengths.max():,.0f} cells; shortest segment "
          f"{seg_len.min():,.0f} cells")
    cgal = cgal_vertices(pts, seg)
    theirs = cgal[len(pts):]
    radii = np.hypot(*(theirs - apex).T)
    r0 = radii.min()
    misses = [circle_miss(apex, pts[w], r0) for w in far]
    print(f"  at CGAL's smallest radius {r0:,.1f}: r * theta^2 = {r0 * gaps.min() ** 2:.3f} to "
          f"{r0 * gaps.max() ** 2:.3f} cells; nearest grid point to that circle within a cell "
          f"of each ray: median {np.median(misses):.3f}, worst {max(misses):.3f} cells")
    close = len(cKDTree(cgal).query_pairs(1.0))
    off = int((np.abs(theirs - np.rint(theirs)).max(axis=1) > 1e-9).sum())
    counts = per_ray(theirs, apex, angles)
    print(f"  CGAL: {len(theirs)} points, {off} off the grid, {close} vertex pairs within a "
          f"cell; per ray {counts.min()} to {counts.max()}; radii "
          f"{np.percentile(radii, [0, 50, 100]).round(0).tolist()}")
    try:
        r = pmcdt.conforming_delaunay(pts, seg)
    except RuntimeError as e:
        print(f"  pmcdt: {e}")
        return
    ours = np.asarray(r.points)[len(pts):].astype(float)
    counts = per_ray(ours, apex, angles)
    ours_r = np.hypot(*(ours - apex).T)
    print(f"  pmcdt: {len(ours)} points; per ray {counts.min()} to {counts.max()} (most at gaps "
          f"{np.degrees(gaps[min(int(np.argmax(counts)), len(gaps) - 1)]):.3f} degrees); radii "
          f"{np.percentile(ours_r, [0, 50, 100]).round(0).tolist()}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("fans", type=int, nargs="+", help="indices into bench/fans.py's fans")
    ap.add_argument("--seed", type=int, default=2026)
    args = ap.parse_args()
    last = max(args.fans)
    for index, (pts, seg) in enumerate(itertools.islice(seeded_fans(last + 1, args.seed), None)):
        if index in args.fans:
            profile(index, np.asarray(pts, dtype=np.int64), np.asarray(seg))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
