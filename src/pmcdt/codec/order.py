"""Node order for compression: walk the map edges so that consecutive nodes are neighbours.

The compact profile codes each node as a delta from the node before it, so the
stream order follows the boundaries: a depth-first walk of the map-edge graph,
starting each component at a node where boundaries meet (degree other than 2)
when it has one.  The walk only sets the order; the decoder never needs it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray


def boundary_walk(n: int, edges: NDArray[np.integer]) -> NDArray[np.int64]:
    """A permutation of ``range(n)`` that follows the graph of `edges`.

    Returns ``order``: ``order[k]`` is the node placed at stream position ``k``.
    Nodes on no edge come last, in index order.
    """
    edges = np.asarray(edges, dtype=np.int64).reshape(-1, 2)
    both = np.concatenate([edges, edges[:, ::-1]])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    start = np.searchsorted(both[:, 0], np.arange(n + 1))
    nbr = both[:, 1].tolist()
    start_l = start.tolist()
    degree = np.diff(start)
    # Junctions and ends first, then the rest (closed rings), each in index order.
    starts = np.concatenate([np.flatnonzero((degree != 2) & (degree > 0)),
                             np.flatnonzero(degree == 2)]).tolist()
    cursor = start_l[:-1]  # next neighbour to try, per node
    visited = bytearray(n)
    order: list[int] = []
    for s in starts:
        if visited[s]:
            continue
        visited[s] = 1
        order.append(s)
        stack = [s]
        while stack:
            v = stack[-1]
            c, end = cursor[v], start_l[v + 1]
            while c < end and visited[nbr[c]]:
                c += 1
            cursor[v] = c
            if c == end:
                stack.pop()
                continue
            w = nbr[c]
            visited[w] = 1
            order.append(w)
            stack.append(w)
    rest = np.flatnonzero(np.frombuffer(bytes(visited), dtype=np.uint8) == 0)
    return np.concatenate([np.asarray(order, dtype=np.int64), rest.astype(np.int64)])


def stream_order(n: int, n_original: int, map_edges: NDArray[np.integer]) -> NDArray[np.int64]:
    """Stream order of the compact profile: originals along the boundaries, Steiner points after.

    The map's own vertices (``0 <= v < n_original``) are walked as
    `boundary_walk` does, over the graph of their segments (each Steiner chain
    contracted into the segment it splits).  Each segment's Steiner points
    follow the later of its two endpoints, ordered from the earlier one; the
    segment between two consecutive originals goes first, since its Steiner
    points can then be coded by their position along it.
    """
    edges = np.asarray(map_edges, dtype=np.int64).reshape(-1, 2)
    both = np.concatenate([edges, edges[:, ::-1]])
    both = both[np.lexsort((both[:, 1], both[:, 0]))]
    start = np.searchsorted(both[:, 0], np.arange(n + 1)).tolist()
    nbr = both[:, 1].tolist()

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
    originals = boundary_walk(n_original, seg)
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
