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
