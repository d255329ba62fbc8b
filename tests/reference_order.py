"""Reference implementation of the compact profile's node order, in plain Python.

The compiled one (src/pmcdt/_core/order.cpp, behind pmcdt.codec.order) must give exactly
this order: tests/test_order.py compares them.  This is the Python code the encoder ran
before the walk was compiled, with distance ties resolved to the smaller node index as
documented (the Python set's iteration order decided them before).
What the order is and why: the module docstring of pmcdt.codec.order.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from pmcdt.geometry import edge_keys


def _adjacency(n: int, edges: NDArray[np.int64], prefer: NDArray[np.int64] | None = None
               ) -> tuple[list[int], list[int]]:
    """CSR adjacency; each node's neighbours by index, those joined by a `prefer` edge first."""
    both = np.concatenate([edges, edges[:, ::-1]])
    later = np.ones(len(both), dtype=np.int8)
    if prefer is not None and len(prefer):
        later[np.isin(edge_keys(both), edge_keys(prefer))] = 0
    both = both[np.lexsort((both[:, 1], later, both[:, 0]))]
    start = np.searchsorted(both[:, 0], np.arange(n + 1))
    return start.tolist(), both[:, 1].tolist()


def _nearest(points: NDArray[np.int64], candidates: NDArray[np.int64], at: int) -> int:
    """The candidate nearest to node `at` (squared distance, ties to the smaller index)."""
    candidates = np.sort(candidates)  # ties: the smaller index (argmin takes the first)
    d = points[candidates] - points[at]
    return int(candidates[np.argmin(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])])


class _Components:
    """The connected components of the edge graph, to find the nearest unvisited one fast:
    components are tried in order of their bounding box's distance, until a box lies
    farther than the best node found (so a jump costs about the number of components, not
    of nodes)."""

    def __init__(self, points: NDArray[np.int64], start: list[int], nbr: list[int]):
        n = len(points)
        comp = [-1] * n
        members: list[list[int]] = []
        for s in range(n):
            if comp[s] >= 0 or start[s] == start[s + 1]:
                continue
            c, todo, part = len(members), [s], [s]
            comp[s] = c
            while todo:
                v = todo.pop()
                for w in nbr[start[v]: start[v + 1]]:
                    if comp[w] < 0:
                        comp[w] = c
                        todo.append(w)
                        part.append(w)
            members.append(part)
        self.points = points
        self.comp = comp
        self.members = [np.asarray(m, dtype=np.int64) for m in members]
        self.box = np.array([[*points[m].min(axis=0), *points[m].max(axis=0)]
                             for m in self.members], dtype=np.int64).reshape(-1, 4)
        self.alive = np.ones(len(members), dtype=bool)

    def done(self, v: int) -> None:
        self.alive[self.comp[v]] = False

    def nearest(self, at: int) -> int:
        """A node of an unvisited component nearest to node `at`, or -1."""
        live = np.flatnonzero(self.alive)
        if not len(live):
            return -1
        x, y = self.points[at]
        b = self.box[live]
        gx = np.maximum(np.maximum(b[:, 0] - x, x - b[:, 2]), 0)
        gy = np.maximum(np.maximum(b[:, 1] - y, y - b[:, 3]), 0)
        bound = gx * gx + gy * gy
        best, best_d = -1, None
        for k in np.argsort(bound, kind="stable"):
            if best_d is not None and bound[k] > best_d:
                break
            m = np.sort(self.members[live[k]])  # ties inside: the smaller index
            d = self.points[m] - self.points[at]
            d2 = d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1]
            j = int(np.argmin(d2))
            if best_d is None or d2[j] < best_d or (d2[j] == best_d and m[j] < best):
                best, best_d = int(m[j]), int(d2[j])
        return best


def boundary_walk(points: NDArray[np.integer], edges: NDArray[np.integer],
                  prefer: NDArray[np.integer] | None = None) -> NDArray[np.int64]:
    """The reference of `pmcdt.codec.order.boundary_walk` (see its documentation)."""
    points = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    n = len(points)
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    pref = None if prefer is None else np.asarray(prefer, dtype=np.int64).reshape(-1, 2)
    start, nbr = _adjacency(n, edges, pref)
    degree = np.diff(np.asarray(start))
    cursor = start[:-1]  # next neighbour to try, per node
    visited = bytearray(n)
    frontier: set[int] = set()  # unvisited nodes next to a visited one
    components = _Components(points, start, nbr)
    # The first walk starts where boundaries meet or end (a degree other than 2), if any.
    ends = np.flatnonzero((degree != 2) & (degree > 0))
    used = np.flatnonzero(degree > 0)
    order: list[int] = []
    v = int(ends[0]) if len(ends) else (int(used[0]) if len(used) else -1)
    while v >= 0:
        # Walk from v until every neighbour of the last node is visited.
        while True:
            visited[v] = 1
            order.append(v)
            frontier.discard(v)
            c, end = cursor[v], start[v + 1]
            nxt = -1
            for j in range(c, end):
                w = nbr[j]
                if not visited[w]:
                    if nxt < 0:
                        nxt = w
                        cursor[v] = j + 1
                    else:
                        frontier.add(w)
            if nxt < 0:
                cursor[v] = end
                break
            v = nxt
        if frontier:
            v = _nearest(points, np.fromiter(frontier, dtype=np.int64, count=len(frontier)), v)
            continue
        components.done(v)  # no unvisited node borders the walk: its component is done
        v = components.nearest(v)
    rest = np.flatnonzero(np.frombuffer(bytes(visited), dtype=np.uint8) == 0)
    return np.concatenate([np.asarray(order, dtype=np.int64), rest.astype(np.int64)])


def stream_order(points: NDArray[np.integer], n_original: int,
                 map_edges: NDArray[np.integer],
                 constraints: NDArray[np.integer] | None = None) -> NDArray[np.int64]:
    """The reference of `pmcdt.codec.order.stream_order` (see its documentation)."""
    points = np.asarray(points, dtype=np.int64).reshape(-1, 2)
    n = len(points)
    start, nbr = _adjacency(n, np.asarray(map_edges, dtype=np.int64).reshape(-1, 2))

    chains: list[tuple[int, int, list[int]]] = []
    for u in range(n_original):
        for w in nbr[start[u]: start[u + 1]]:
            prev, run = u, []
            # Follow a Steiner chain: Steiner points of degree 2 up to an original.
            while w >= n_original and start[w + 1] - start[w] == 2 and len(run) < n:
                run.append(w)
                a, b = nbr[start[w]: start[w + 1]]
                prev, w = w, (b if a == prev else a)
            if w >= n_original or u > w or (u == w and run):
                continue  # not a chain between two originals, or found from its other end
            chains.append((u, w, run))

    seg = np.array([(u, v) for u, v, _ in chains], dtype=np.int64).reshape(-1, 2)
    originals = boundary_walk(points[:n_original], seg, constraints)
    pos = np.empty(n_original, dtype=np.int64)
    pos[originals] = np.arange(n_original)
    after: dict[int, list[tuple[bool, list[int]]]] = {}
    for u, v, run in chains:
        if not run:
            continue
        if pos[u] > pos[v]:
            u, v, run = v, u, run[::-1]
        consecutive = pos[v] == pos[u] + 1
        after.setdefault(v, []).append((not consecutive, run))
    order: list[int] = []
    placed = bytearray(n)
    for v in originals.tolist():
        order.append(v)
        for _, run in sorted(after.get(v, []), key=lambda c: c[0]):
            if any(placed[s] for s in run):
                continue
            order.extend(run)
            for s in run:
                placed[s] = 1
    rest = [s for s in range(n_original, n) if not placed[s]]
    return np.asarray(order + rest, dtype=np.int64)
