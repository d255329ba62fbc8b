"""Degenerate point families for the Delaunay tests: plain generators and hypothesis strategies.

Every family returns a list of distinct ``(x, y)`` Python-int tuples in
``[0, 2**30)``.  The families are chosen to hit the cases where triangulators
disagree or break: many cocircular points (grids, lattice circles with
Pythagorean radii, cadastre-like rectangles), collinear runs on the hull, tiny
clusters, and coordinates at both ends of the 30-bit range.
"""

from __future__ import annotations

import os
import random
from collections.abc import Iterable
from math import isqrt

from hypothesis import strategies as st

Point = tuple[int, int]

#: How many times its usual examples each hypothesis test runs: 1 in the gate (``make test``),
#: 10 with ``HYPOTHESIS_PROFILE=thorough`` (random examples), or ``PMCDT_EXAMPLES_SCALE``.
EXAMPLES_SCALE = int(os.environ.get(
    "PMCDT_EXAMPLES_SCALE", "10" if os.environ.get("HYPOTHESIS_PROFILE") == "thorough" else "1"))


def examples(n: int) -> int:
    """A test's ``max_examples``, scaled by `EXAMPLES_SCALE`."""
    return n * EXAMPLES_SCALE

#: Largest valid coordinate.
MAX = (1 << 30) - 1

#: Radii whose circle carries many lattice points (12, 20, 36, 60, 108).
PYTHAGOREAN_RADII = (5, 25, 65, 325, 1105)


# --------------------------------------------------------------------------
# Plain generators (also used directly by the non-hypothesis tests).


def dedupe(points: Iterable[Point]) -> list[Point]:
    """Distinct points, first occurrence kept, in order."""
    return list(dict.fromkeys((int(x), int(y)) for x, y in points))


def grid(w: int, h: int, sx: int = 1, sy: int = 1, ox: int = 0, oy: int = 0,
         shear: int = 0) -> list[Point]:
    """A ``w x h`` lattice, spacing ``(sx, sy)``, offset ``(ox, oy)``, row j shifted by j*shear."""
    return [(ox + i * sx + j * shear, oy + j * sy) for j in range(h) for i in range(w)]


def lattice_circle(r: int) -> list[Point]:
    """All integer offsets ``(dx, dy)`` with ``dx^2 + dy^2 == r^2``, sorted."""
    out = set()
    for dx in range(-r, r + 1):
        rem = r * r - dx * dx
        dy = isqrt(rem)
        if dy * dy == rem:
            out.update({(dx, dy), (dx, -dy)})
    return sorted(out)


def circle(r: int, cx: int, cy: int) -> list[Point]:
    """The lattice points of the circle of radius `r` around ``(cx, cy)``."""
    return [(cx + dx, cy + dy) for dx, dy in lattice_circle(r)]


def cadastre_like(nx: int, ny: int, widths: list[int], heights: list[int], ox: int = 0,
                  oy: int = 0) -> list[Point]:
    """Corners of an ``nx x ny`` block of rectangular parcels of varying sizes.

    Every parcel's four corners are cocircular, and so are the corners of every
    rectangle of parcels; rows of corners are long collinear runs.
    """
    xs = [ox]
    for k in range(nx):
        xs.append(xs[-1] + widths[k % len(widths)])
    ys = [oy]
    for k in range(ny):
        ys.append(ys[-1] + heights[k % len(heights)])
    return [(x, y) for y in ys for x in xs]


def uniform(n: int, lo: int = 0, hi: int = MAX, seed: int = 0) -> list[Point]:
    """`n` distinct uniform random points in ``[lo, hi]^2`` (deterministic in `seed`)."""
    rng = random.Random(seed)
    out: dict[Point, None] = {}
    while len(out) < n:
        out[(rng.randint(lo, hi), rng.randint(lo, hi))] = None
    return list(out)


# --------------------------------------------------------------------------
# Hypothesis strategies.


def _origin(extent: int) -> st.SearchStrategy[int]:
    """An offset so that ``[o, o + extent]`` fits the grid: near 0, near 2^30 - 1, or anywhere."""
    top = MAX - extent
    return st.one_of(st.integers(0, min(8, top)), st.integers(max(0, top - 8), top),
                     st.integers(0, top))


@st.composite
def grids(draw: st.DrawFn, max_side: int = 16) -> list[Point]:
    """Integer grids, possibly spaced, sheared, offset near either end of the range, shuffled."""
    w = draw(st.integers(1, max_side))
    h = draw(st.integers(1, max_side))
    sx = draw(st.sampled_from([1, 1, 1, 2, 3, 7, 1000, (1 << 16) + 1]))
    sy = draw(st.sampled_from([1, 1, 2, sx]))
    shear = draw(st.sampled_from([0, 0, 0, 1, sx]))
    ex, ey = (w - 1) * sx + (h - 1) * shear, (h - 1) * sy
    pts = grid(w, h, sx, sy, draw(_origin(ex)), draw(_origin(ey)), shear)
    return draw(st.permutations(pts))


#: Scale factors for the lattice circles; 485,000 * 1105 still fits a radius below 2^29.
_CIRCLE_SCALES = [1, 1, 2, 3, 1000, (1 << 16) + 1, 485_000]


@st.composite
def circles(draw: st.DrawFn) -> list[Point]:
    """Lattice points of one to three concentric circles with Pythagorean radii.

    Possibly scaled (up to radii near 2^29, where the in-circle determinant
    needs about 120 bits), possibly with the centre, possibly a random subset,
    possibly with some points nudged by one unit: nearly cocircular quads with
    huge coordinates are where a floating-point filter would go wrong.
    """
    radii = draw(st.lists(st.sampled_from(PYTHAGOREAN_RADII), min_size=1, max_size=3,
                          unique=True))
    scale = draw(st.sampled_from(_CIRCLE_SCALES))
    reach = max(radii) * scale + 1
    cx = draw(_origin(2 * reach)) + reach
    cy = draw(_origin(2 * reach)) + reach
    pts = [(cx + scale * dx, cy + scale * dy) for r in radii for dx, dy in lattice_circle(r)]
    if draw(st.booleans()):
        pts.append((cx, cy))
    rng = draw(st.randoms(use_true_random=False))
    if draw(st.booleans()):
        pts = rng.sample(pts, rng.randint(3, len(pts)))
    if draw(st.booleans()):
        pts = [(x + rng.choice((-1, 0, 0, 1)), y + rng.choice((-1, 0, 0, 1))) for x, y in pts]
    return draw(st.permutations(dedupe(pts)))


@st.composite
def hull_runs(draw: st.DrawFn) -> list[Point]:
    """A rectangle or a right triangle with many points along its sides, plus interior points."""
    a = draw(st.integers(1, 12))
    b = draw(st.integers(1, 12))
    s = draw(st.sampled_from([1, 2, 5, 1 << 10]))
    ox, oy = draw(_origin(a * s)), draw(_origin(b * s))
    if draw(st.booleans()):  # rectangle, all four sides subdivided
        pts = [(ox + i * s, oy + j * s) for i in range(a + 1) for j in range(b + 1)
               if i in (0, a) or j in (0, b)]

        def inside(x: int, y: int) -> bool:
            return ox < x < ox + a * s and oy < y < oy + b * s
    else:  # right triangle; its hypotenuse carries gcd(a, b) + 1 lattice points of the run
        pts = [(ox + i * s, oy) for i in range(a + 1)] + [(ox, oy + j * s) for j in range(b + 1)]
        pts += [(ox + i * s, oy + (b * s) - (i * b * s) // a) for i in range(a + 1)
                if (i * b) % a == 0]

        def inside(x: int, y: int) -> bool:
            return x > ox and y > oy and b * (x - ox) + a * (y - oy) < a * b * s
    extra = draw(st.lists(st.tuples(st.integers(0, a * s), st.integers(0, b * s)), max_size=20))
    pts += [(ox + x, oy + y) for x, y in extra if inside(ox + x, oy + y)]
    return draw(st.permutations(dedupe(pts)))


@st.composite
def clusters(draw: st.DrawFn) -> list[Point]:
    """A few tiny clusters (points within a 3 x 3 cell box) far apart from each other."""
    out: list[Point] = []
    for _ in range(draw(st.integers(1, 8))):
        cx, cy = draw(_origin(2)), draw(_origin(2))
        cells = draw(st.lists(st.tuples(st.integers(0, 2), st.integers(0, 2)), min_size=1,
                              max_size=9, unique=True))
        out += [(cx + dx, cy + dy) for dx, dy in cells]
    return dedupe(out)


_EXTREME = [0, 1, 2, 3, MAX - 3, MAX - 2, MAX - 1, MAX, 1 << 29]


def extremes() -> st.SearchStrategy[list[Point]]:
    """Points whose coordinates sit at both ends of the 30-bit range."""
    coord = st.sampled_from(_EXTREME)
    return st.lists(st.tuples(coord, coord), min_size=1, max_size=40, unique=True)


def small_box() -> st.SearchStrategy[list[Point]]:
    """Random points in a tiny box, where collinear and cocircular quads abound."""
    return st.integers(1, 24).flatmap(lambda k: st.lists(
        st.tuples(st.integers(0, k), st.integers(0, k)), min_size=1, max_size=80, unique=True))


def anywhere() -> st.SearchStrategy[list[Point]]:
    """Random points anywhere in the range (the generic case, with huge determinants)."""
    c = st.integers(0, MAX)
    return st.lists(st.tuples(c, c), min_size=1, max_size=60, unique=True)


def cadastres() -> st.SearchStrategy[list[Point]]:
    """Cadastre-like blocks of rectangular parcels (see `cadastre_like`)."""
    size = st.lists(st.integers(1, 40), min_size=1, max_size=4)
    return st.builds(cadastre_like, st.integers(1, 8), st.integers(1, 8), size, size,
                     st.integers(0, 1000), st.integers(0, 1000))


def families() -> st.SearchStrategy[list[Point]]:
    """Any single degenerate family."""
    return st.one_of(grids(), circles(), hull_runs(), clusters(), extremes(), small_box(),
                     cadastres(), anywhere())


@st.composite
def subset(draw: st.DrawFn, base: st.SearchStrategy[list[Point]]) -> list[Point]:
    """A random subset of a family (in random order)."""
    pts = draw(base)
    rng = draw(st.randoms(use_true_random=False))
    return rng.sample(pts, rng.randint(min(3, len(pts)), len(pts)))


def point_sets() -> st.SearchStrategy[list[Point]]:
    """Families, subsets of them and unions of two or three of them."""
    fam = families()
    return st.one_of(fam, subset(fam), st.lists(fam, min_size=2, max_size=3).map(
        lambda sets: dedupe(p for s in sets for p in s)))
