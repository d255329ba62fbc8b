"""The ``tile`` member of a tile stream's attribute table (docs/format.md, section 7.1)."""

from __future__ import annotations

from typing import Any

import numpy as np

from ..geometry import GRID_LIMIT


def with_tile(table: dict[str, Any], tile: dict[str, Any] | None) -> dict[str, Any]:
    """The ATTR table with the tile member added (cut nodes as a flat list x0, y0, x1, ...)."""
    if tile is None:
        return table
    cuts = np.asarray(tile["cuts"], dtype=np.int64).reshape(-1, 2)
    order = np.lexsort((cuts[:, 1], cuts[:, 0]))
    border = np.asarray(tile.get("border", []), dtype=np.int64).reshape(-1, 4)
    border = border[np.lexsort(border.T[::-1])]
    return {**table, "tile": {"z": int(tile["z"]), "x": int(tile["x"]), "y": int(tile["y"]),
                              "box": [int(v) for v in tile["box"]],
                              "cuts": cuts[order].reshape(-1).tolist(),
                              "border": border.reshape(-1).tolist()}}


def read_tile(table: dict[str, Any], nodes: np.ndarray) -> dict[str, Any] | None:
    """The tile member of a parsed ATTR table, checked against the stream's nodes; None when
    there is none."""
    if "tile" not in table:
        return None
    t = table["tile"]
    ints = all(isinstance(t.get(k), int) and not isinstance(t.get(k), bool) and t[k] >= 0
               for k in ("z", "x", "y")) if isinstance(t, dict) else False
    box, cuts = (t.get("box"), t.get("cuts")) if isinstance(t, dict) else (None, None)
    border = t.get("border", []) if isinstance(t, dict) else None

    def grid_ints(v) -> bool:
        return isinstance(v, list) and all(isinstance(c, int) and not isinstance(c, bool)
                                           and 0 <= c < GRID_LIMIT for c in v)

    if not (ints and grid_ints(box) and len(box) == 4 and box[0] < box[2] and box[1] < box[3]
            and grid_ints(cuts) and len(cuts) % 2 == 0 and len(cuts) // 2 <= len(nodes)
            and grid_ints(border) and len(border) % 4 == 0):
        raise ValueError("tile must be {z, x, y, box: [x0, y0, x1, y1], cuts: [x, y, ...], "
                        "border: [x0, y0, x1, y1, ...]}")
    xy = np.asarray(cuts, dtype=np.int64).reshape(-1, 2)
    x0, y0, x1, y1 = box
    on_border = (((xy[:, 0] == x0) | (xy[:, 0] == x1)) & (xy[:, 1] >= y0) & (xy[:, 1] <= y1)) | \
        (((xy[:, 1] == y0) | (xy[:, 1] == y1)) & (xy[:, 0] >= x0) & (xy[:, 0] <= x1))
    if not on_border.all():
        raise ValueError("a cut node does not lie on the tile's border")
    keys = np.asarray(nodes, dtype=np.int64) @ np.array([1 << 31, 1], dtype=np.int64)
    if not np.isin(xy @ np.array([1 << 31, 1], dtype=np.int64), keys).all():
        raise ValueError("a cut node is not a node of the stream")
    b = np.asarray(border, dtype=np.int64).reshape(-1, 4)
    along = ((b[:, 0] == b[:, 2]) & np.isin(b[:, 0], [x0, x1])) | \
        ((b[:, 1] == b[:, 3]) & np.isin(b[:, 1], [y0, y1]))
    if not along.all():
        raise ValueError("a border stretch does not lie along the tile's border")
    return {"z": t["z"], "x": t["x"], "y": t["y"], "box": tuple(box), "cuts": xy, "border": b}
