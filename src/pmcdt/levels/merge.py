"""Faces too small to see merged into the neighbour they share most boundary with (tGAP).

The faces of the exact map are nodes of a union-find; node ``F`` (one past the
last face) is the unbounded outside.  A merge relabels a face to the feature
across most of its boundary and joins it with every neighbour of that feature,
so two faces of one feature never share a segment.
"""

from __future__ import annotations

import heapq
import math

import numpy as np
from numpy.typing import NDArray


class FaceMerger:
    """The merge state of a planar map's faces, carried from fine levels to coarse ones.

    Parameters
    ----------
    pm : PlanarMap
        The exact map.
    """

    def __init__(self, pm) -> None:
        F = len(pm.face_feature)
        self.outside = F
        sid = np.where(pm.segment_face_ids < 0, F, pm.segment_face_ids).astype(np.int64)
        self.sides = sid
        self.parent = list(range(F + 1))
        self.feature = pm.face_feature.astype(np.int64).tolist() + [-1]
        self.area = pm.face_area.astype(np.float64).tolist() + [math.inf]
        P = pm.points.astype(np.float64)
        S = pm.segments
        length = np.hypot(*(P[S[:, 1]] - P[S[:, 0]]).T)
        lo, hi = sid.min(axis=1), sid.max(axis=1)
        keys, inv = np.unique(lo * (F + 1) + hi, return_inverse=True)
        total = np.bincount(inv.ravel(), weights=length, minlength=len(keys))
        self.adj: list[dict[int, float]] = [{} for _ in range(F + 1)]
        for k, w in zip(keys.tolist(), total.tolist(), strict=True):
            f, g = divmod(k, F + 1)
            self.adj[f][g] = w
            self.adj[g][f] = w
        box = np.empty((F + 1, 4))
        box[:, :2], box[:, 2:] = np.inf, -np.inf
        for col in (0, 1):
            for end in (0, 1):
                xy = P[S[:, end]]
                np.minimum.at(box[:, 0], sid[:, col], xy[:, 0])
                np.minimum.at(box[:, 1], sid[:, col], xy[:, 1])
                np.maximum.at(box[:, 2], sid[:, col], xy[:, 0])
                np.maximum.at(box[:, 3], sid[:, col], xy[:, 1])
        self.box = box.tolist()
        self.merges: list[tuple[int, int]] = []  # (face, feature it now shows)
        self.n_bounded = F  # roots other than the outside

    def find(self, f: int) -> int:
        """The root of face node f (path halving)."""
        p = self.parent
        while p[f] != f:
            p[f] = p[p[f]]
            f = p[f]
        return f

    def extent(self, r: int) -> float:
        """Diagonal of the bounding box of root r's vertices, in grid cells."""
        x0, y0, x1, y1 = self.box[r]
        return math.hypot(x1 - x0, y1 - y0)

    def merge_small(self, tolerance: float) -> int:
        """Merge every face whose extent is at most `tolerance`, smallest area first.

        Returns the number of merges.  A face grown by a merge that is still
        that small merges again.  The last bounded face never merges into the
        outside: a level is never empty.
        """
        heap = [(self.area[r], r) for r in range(self.outside)
                if self.parent[r] == r and self.extent(r) <= tolerance]
        heapq.heapify(heap)
        n = 0
        while heap:
            area, r = heapq.heappop(heap)
            if self.parent[r] != r or area != self.area[r] or not self.adj[r]:
                continue
            root = self._merge(r)
            if root is None:
                continue
            n += 1
            if root != self.outside and self.extent(root) <= tolerance:
                heapq.heappush(heap, (self.area[root], root))
        return n

    def _merge(self, r: int) -> int | None:
        shared: dict[int, float] = {}
        for g, w in self.adj[r].items():
            x = self.feature[g]
            shared[x] = shared.get(x, 0.0) + w
        target = max(shared, key=lambda x: (shared[x], x >= 0, -x))
        members = [r] + [g for g in self.adj[r] if self.feature[g] == target]
        if self.n_bounded == 1 and self.outside in members:
            return None
        self.n_bounded -= len(members) - 1
        root = self.outside if self.outside in members else \
            max(members[1:], key=lambda g: (self.area[g], -g))
        self.merges.append((r, target))
        mset = set(members)
        radj = self.adj[root]
        for m in members:
            if m == root:
                continue
            self.parent[m] = root
            for h, w in self.adj[m].items():
                del self.adj[h][m]
                if h not in mset:
                    radj[h] = radj.get(h, 0.0) + w
                    self.adj[h][root] = self.adj[h].get(root, 0.0) + w
            self.adj[m] = {}
            self.area[root] += self.area[m]
            b, c = self.box[root], self.box[m]
            self.box[root] = [min(b[0], c[0]), min(b[1], c[1]), max(b[2], c[2]), max(b[3], c[3])]
        for m in members:
            radj.pop(m, None)
        self.feature[root] = target
        return root

    def face_features(self) -> NDArray[np.int64]:
        """The feature every node (faces, then the outside) is shown as now."""
        return np.array([self.feature[self.find(f)] for f in range(self.outside + 1)],
                        dtype=np.int64)

    def kept_segments(self) -> NDArray[np.bool_]:
        """Which exact segments still separate two features."""
        side = self.face_features()[self.sides]
        return side[:, 0] != side[:, 1]
