"""Topology-safe simplification of chains within a tolerance (exact integer predicates).

A vertex v between its current neighbours u and w on a chain is removed when

- the closed triangle (u, v, w) holds no other current vertex of the map: the
  map is planar, so the new segment u-w then crosses nothing and no vertex
  lands on it;
- u-w is not already a segment (two chains between the same vertices must not
  collapse onto one edge, a face keeps a positive area);
- every original vertex of the chain between u and w lies within the
  tolerance of the segment u-w, so that the chain moves by a Hausdorff
  distance of at most the tolerance.

Removals go by Visvalingam's effective area (smallest triangle first); a
uniform grid of the current vertices answers the emptiness queries.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numpy.typing import NDArray

from .chains import Chains

#: Above this many original vertices the tolerance test runs in numpy.
_VECTOR = 24


class VertexGrid:
    """Current vertices in square buckets of `cell` grid cells, for triangle queries."""

    def __init__(self, X: list[int], Y: list[int], ids: NDArray[np.int64], cell: int) -> None:
        self.X, self.Y, self.cell = X, Y, max(1, int(cell))
        xs = np.asarray(X, dtype=np.int64)[ids] // self.cell
        ys = np.asarray(Y, dtype=np.int64)[ids] // self.cell
        buckets: dict[int, set[int]] = {}
        for k, v in zip(((xs << 32) | ys).tolist(), ids.tolist(), strict=True):
            b = buckets.get(k)
            if b is None:
                buckets[k] = {v}
            else:
                b.add(v)
        self.buckets = buckets

    def remove(self, v: int) -> None:
        """Take vertex v out of the index."""
        c = self.cell
        self.buckets[((self.X[v] // c) << 32) | (self.Y[v] // c)].discard(v)

    def any_in_triangle(self, u: int, v: int, w: int) -> bool:
        """Whether a vertex other than u, v, w lies in the closed triangle (u, v, w)."""
        X, Y, c = self.X, self.Y, self.cell
        ux, uy, vx, vy, wx, wy = X[u], Y[u], X[v], Y[v], X[w], Y[w]
        o = (vx - ux) * (wy - uy) - (vy - uy) * (wx - ux)
        if o < 0:  # make it counter-clockwise
            vx, vy, wx, wy = wx, wy, vx, vy
        x0, x1 = min(ux, vx, wx), max(ux, vx, wx)
        cx0, cx1 = x0 // c, x1 // c
        if cx1 - cx0 < 2:  # a column or two: the bounding box's cells
            ranges = [(cx, min(uy, vy, wy) // c, max(uy, vy, wy) // c)
                      for cx in range(cx0, cx1 + 1)]
        else:  # a long triangle: in each column, the cells its strip covers
            tri = ((ux, uy), (vx, vy), (wx, wy))
            ranges = []
            for cx in range(cx0, cx1 + 1):
                ylo, yhi = _y_range(tri, max(x0, cx * c), min(x1, cx * c + c - 1))
                ranges.append((cx, math.floor(ylo) // c, math.floor(yhi) // c))
        for cx, cy0, cy1 in ranges:
            for cy in range(cy0, cy1 + 1):
                bucket = self.buckets.get((cx << 32) | cy)
                if not bucket:
                    continue
                for p in bucket:
                    if p == u or p == v or p == w:
                        continue
                    px, py = X[p], Y[p]
                    if o == 0:
                        if (wx - ux) * (py - uy) - (wy - uy) * (px - ux) == 0 and \
                                min(ux, wx) <= px <= max(ux, wx) and \
                                min(uy, wy) <= py <= max(uy, wy):
                            return True
                    elif (vx - ux) * (py - uy) - (vy - uy) * (px - ux) >= 0 and \
                            (wx - vx) * (py - vy) - (wy - vy) * (px - vx) >= 0 and \
                            (ux - wx) * (py - wy) - (uy - wy) * (px - wx) >= 0:
                        return True
        return False


def _y_range(tri, lo: int, hi: int) -> tuple[float, float]:
    """The y-range of a triangle over the vertical strip lo <= x <= hi (slightly widened)."""
    ys = [y for x, y in tri if lo <= x <= hi]
    for (ax, ay), (bx, by) in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0])):
        if ax == bx:
            continue
        for x in (lo, hi):
            if min(ax, bx) <= x <= max(ax, bx):
                ys.append(ay + (by - ay) * (x - ax) / (bx - ax))
    span = 1e-9 * (abs(min(ys)) + abs(max(ys))) + 1e-9
    return min(ys) - span, max(ys) + span


def _within(X, Y, P, seq, i0: int, i1: int, u: int, w: int, tol2: float) -> bool:
    """Whether original vertices seq[i0:i1] all lie within sqrt(tol2) of segment u-w."""
    ux, uy = X[u], Y[u]
    dx, dy = X[w] - ux, Y[w] - uy
    L2 = dx * dx + dy * dy
    if i1 - i0 > _VECTOR:
        q = P[seq[i0:i1]] - (ux, uy)
        t = np.clip((q[:, 0] * dx + q[:, 1] * dy) / max(L2, 1), 0.0, 1.0)
        ex, ey = q[:, 0] - t * dx, q[:, 1] - t * dy
        return bool((ex * ex + ey * ey).max() <= tol2)
    for k in range(i0, i1):
        p = seq[k]
        px, py = X[p] - ux, Y[p] - uy
        s = px * dx + py * dy
        if s <= 0 or L2 == 0:
            d2 = px * px + py * py
        elif s >= L2:
            d2 = (px - dx) ** 2 + (py - dy) ** 2
        else:
            cr = px * dy - py * dx
            d2 = cr * cr / L2
        if d2 > tol2:
            return False
    return True


def simplify_chains(points: NDArray[np.int64], chains: Chains, alive: NDArray[np.bool_],
                    tolerance: float, progress=None) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """Remove chain vertices while the map stays valid and within `tolerance` (grid cells).

    Parameters
    ----------
    points : (N, 2) int64
        Every original vertex.
    chains : Chains
        The chains of the map being simplified, over original vertices (the
        original vertices of each chain, current or not).
    alive : (N,) bool
        The current vertices (a subset of the chains' vertices, every chain
        end included).
    tolerance : float
        Largest distance from an original chain vertex to the segment that
        replaces it.

    Returns
    -------
    alive : (N,) bool
        The vertices kept (a new array).
    slot_alive : bool array over ``chains.seq``
        Which positions of the chains are current.
    """
    X, Y = points[:, 0].tolist(), points[:, 1].tolist()
    seq_a = chains.seq
    seq = seq_a.tolist()
    alive = alive.copy()
    slot = alive[seq_a]
    ends = np.zeros(len(seq), dtype=bool)
    ends[chains.offsets[:-1]] = ends[chains.offsets[1:] - 1] = True
    if not slot[ends].all():
        raise ValueError("a chain end is not a current vertex")
    live = np.flatnonzero(slot)
    prv = np.full(len(seq), -1, dtype=np.int64)
    nxt = np.full(len(seq), -1, dtype=np.int64)
    # Consecutive current slots are linked when they lie in one chain.
    same_chain = np.searchsorted(chains.offsets, live[:-1], side="right") == \
        np.searchsorted(chains.offsets, live[1:], side="right")
    nxt[live[:-1][same_chain]] = live[1:][same_chain]
    prv[live[1:][same_chain]] = live[:-1][same_chain]
    prv_l, nxt_l = prv.tolist(), nxt.tolist()
    alive_l = alive.tolist()
    ea, eb = seq_a[live[:-1][same_chain]], seq_a[live[1:][same_chain]]
    edges = set(zip(np.minimum(ea, eb).tolist(), np.maximum(ea, eb).tolist(), strict=True))
    lengths = np.hypot(*(points[ea] - points[eb]).T.astype(np.float64))
    cell = int(np.median(lengths) * 2) if len(lengths) else 1
    current = np.flatnonzero(alive)
    grid = VertexGrid(X, Y, current, cell)
    tol2 = float(tolerance) ** 2
    ends_l = ends.tolist()
    ver = [0] * len(seq)

    def key(i: int) -> int:
        u, v, w = seq[prv_l[i]], seq[i], seq[nxt_l[i]]
        return abs((X[v] - X[u]) * (Y[w] - Y[u]) - (Y[v] - Y[u]) * (X[w] - X[u]))

    heap = [(key(i), 0, i) for i in np.flatnonzero(slot & ~ends).tolist()]
    heapq.heapify(heap)
    blocked: list[int] = []
    for _ in range(4):
        removed = 0
        while heap:
            _, vr, i = heapq.heappop(heap)
            if vr != ver[i] or not alive_l[seq[i]]:
                continue
            p, n = prv_l[i], nxt_l[i]
            u, v, w = seq[p], seq[i], seq[n]
            e = (min(u, w), max(u, w))
            if u == w or e in edges or not _within(X, Y, points, seq_a, p + 1, n, u, w, tol2):
                continue
            if grid.any_in_triangle(u, v, w):
                blocked.append(i)
                continue
            alive_l[v] = False
            grid.remove(v)
            edges.discard((min(u, v), max(u, v)))
            edges.discard((min(v, w), max(v, w)))
            edges.add(e)
            nxt_l[p], prv_l[n] = n, p
            removed += 1
            for j in (p, n):
                if not ends_l[j]:
                    ver[j] += 1
                    heapq.heappush(heap, (key(j), ver[j], j))
        if not removed or not blocked:
            break
        for i in blocked:
            if alive_l[seq[i]]:
                ver[i] += 1
                heap.append((key(i), ver[i], i))
        heapq.heapify(heap)
        blocked = []
    alive = np.asarray(alive_l, dtype=bool)
    return alive, alive[seq_a] | ends
