"""Chains of a planar map: maximal paths of segments between junctions (degree != 2)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass
class Chains:
    """The chains of a set of segments, each a run of vertices.

    Attributes
    ----------
    seq : ndarray of int64
        The vertices of every chain, one chain after another: chain ``c`` is
        ``seq[offsets[c]:offsets[c + 1]]``, from one end to the other.  Both
        ends are junctions, or, for a closed loop of degree-2 vertices, the
        loop's anchor twice.
    offsets : ndarray of int64, shape (C + 1,)
    first_segment : ndarray of int64, shape (C,)
        The segment from ``seq[offsets[c]]`` to the chain's next vertex.
    forward : ndarray of bool, shape (C,)
        Whether the chain walks that segment from its ``a`` to its ``b``.
    loop : ndarray of bool, shape (C,)
        Closed loops (no junction on them).
    """

    seq: NDArray[np.int64]
    offsets: NDArray[np.int64]
    first_segment: NDArray[np.int64]
    forward: NDArray[np.bool_]
    loop: NDArray[np.bool_]

    def __len__(self) -> int:
        return len(self.offsets) - 1


def find_chains(n_points: int, segments: NDArray, keep: NDArray | None = None,
                anchor_ok: NDArray | None = None) -> Chains:
    """Split the kept segments into chains.

    Parameters
    ----------
    n_points : int
    segments : (S, 2) int
        Point indices of every segment.
    keep : (S,) bool, optional
        The segments to use (default: all).
    anchor_ok : (N,) bool, optional
        Vertices a closed loop may start at: each loop starts at its smallest
        such vertex (at its smallest vertex when it has none).

    Returns
    -------
    Chains
        Chains in a deterministic order: those leaving the junctions in
        increasing vertex order, then the loops.

    Examples
    --------
    >>> c = find_chains(4, np.array([[0, 1], [1, 2], [2, 3], [0, 3]]))
    >>> c.seq.tolist(), c.loop.tolist()
    ([0, 1, 2, 3, 0], [True])
    """
    S = np.asarray(segments, dtype=np.int64)
    idx = np.arange(len(S)) if keep is None else np.flatnonzero(keep)
    a, b = S[idx, 0], S[idx, 1]
    org = np.concatenate([a, b])
    dst = np.concatenate([b, a])
    seg = np.concatenate([idx, idx])
    order = np.argsort(org, kind="stable")
    org, dst, seg = org[order], dst[order], seg[order]
    deg = np.bincount(org, minlength=n_points)
    start = np.zeros(n_points + 1, dtype=np.int64)
    np.cumsum(deg, out=start[1:])
    dst_l, seg_l, start_l, deg_l = dst.tolist(), seg.tolist(), start.tolist(), deg.tolist()
    used = np.zeros(len(S), dtype=bool)
    used_l = used.tolist()
    seq: list[int] = []
    offsets = [0]
    first: list[int] = []
    loop: list[bool] = []

    def walk(v: int, h: int) -> None:
        # From v along half-edge h until a junction (or back at v on a loop).
        first.append(seg_l[h])
        seq.append(v)
        while True:
            s = seg_l[h]
            used_l[s] = True
            v = dst_l[h]
            seq.append(v)
            if deg_l[v] != 2:
                break
            h0 = start_l[v]
            h = h0 + 1 if seg_l[h0] == s else h0
            if used_l[seg_l[h]]:
                break
        offsets.append(len(seq))

    for v in np.flatnonzero((deg > 0) & (deg != 2)).tolist():
        for h in range(start_l[v], start_l[v + 1]):
            if not used_l[seg_l[h]]:
                walk(v, h)
                loop.append(False)
    anchor = np.ones(n_points, dtype=bool) if anchor_ok is None else np.asarray(anchor_ok)
    for s in idx.tolist():
        if used_l[s]:
            continue
        ring = _ring_vertices(int(S[s, 0]), s, dst_l, seg_l, start_l)
        ring_arr = np.asarray(ring)
        ok = ring_arr[anchor[ring_arr]]
        v = int(ok.min()) if len(ok) else int(ring_arr.min())
        h0 = start_l[v]
        walk(v, h0 if seg_l[h0] < seg_l[h0 + 1] else h0 + 1)
        loop.append(True)
    first_a = np.asarray(first, dtype=np.int64)
    seq_a = np.asarray(seq, dtype=np.int64)
    offs = np.asarray(offsets, dtype=np.int64)
    forward = S[first_a, 0] == seq_a[offs[:-1]] if len(first_a) else np.zeros(0, dtype=bool)
    return Chains(seq=seq_a, offsets=offs, first_segment=first_a, forward=forward,
                  loop=np.asarray(loop, dtype=bool))


def _ring_vertices(v: int, s: int, dst_l, seg_l, start_l) -> list[int]:
    """The vertices of the loop of degree-2 vertices through segment s, from v."""
    out = [v]
    h0 = start_l[v]
    h = h0 if seg_l[h0] == s else h0 + 1
    while True:
        s = seg_l[h]
        v = dst_l[h]
        if v == out[0]:
            return out
        out.append(v)
        h0 = start_l[v]
        h = h0 + 1 if seg_l[h0] == s else h0
