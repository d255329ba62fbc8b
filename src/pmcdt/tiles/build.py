"""One tile: its features' planar map on the whole map's grid, cut to its box, encoded."""

from __future__ import annotations

import time
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from ..embed import embed
from ..io import Layer
from ..io.layer import TopoGrid
from ..pipeline import Pipeline
from ..planarmap import build
from .cut import cut_to_box
from .partition import Plan, read_fragments
from .scheme import Tiling


def tile_layer(frag: dict, p: Plan) -> Layer:
    """The tile's features as a layer already in grid units, carrying the whole map's ids.

    The layer is given as a topology whose transform is the whole map's grid, so that the
    build rounds the same grid coordinates the whole map's build rounds (and chooses no grid
    of its own); its ``topo_ids`` are the map's feature ids.
    """
    return Layer(geometries=frag["geometries"], columns=frag["columns"], crs=p.crs,
                 source=p.source, layer=p.layer,
                 topo_grid=TopoGrid(tuple(p.grid.origin), tuple(p.grid.scale)),
                 topo_ids=None if p.id_field is not None else frag["ids"])


def build_tile(scratch: str, x: int, y: int, reach, p: Plan, tiling: Tiling,
               options: dict[str, Any], out: str | None = None) -> dict:
    """Build, cut and encode tile (x, y) from the fragments (run on a worker).

    The build takes every feature whose box touches `reach`, the boxes of the ring segments
    that touch the tile (`partition.segment_reach`): the noding of a segment crossing the
    tile depends on the features near all of it (snap rounding routes it through every
    vertex and crossing within half a cell), and those are exactly the features the whole
    map's build has there.

    Returns the stream (or writes it to ``out/{z}/{x}/{y}.pmcdt``), the digests of its sides,
    the noding method and its counts; ``data`` is None for a tile that no feature covers.
    """
    t = time.perf_counter()
    _k, nx, ny = tiling.touching(np.asarray(reach, dtype=np.float64))
    near = sorted(set(zip(nx.tolist(), ny.tolist())))
    frag = read_fragments(scratch, near, reach)
    box = tiling.box(x, y)
    result = {"x": x, "y": y, "z": tiling.zoom, "box": box, "data": None, "features": 0,
              "sides": {}, "dropped": [], "bytes": 0}
    if frag is None:
        return result
    lay = tile_layer(frag, p)
    pm = build(lay, id_field=p.id_field, overlap_rule=options.get("overlap_rule", "first"),
               on_error=options.get("on_error", "raise"), progress=False, crs=p.crs,
               noding=options.get("noding"))
    pm = replace(pm, grid=p.grid)
    result["dropped"] = [d.feature for d in pm.report.dropped]
    result["noding"] = pm.report.noding
    tc = cut_to_box(pm, box)
    result["sides"] = tc.sides
    if tc.planar_map is not None:
        job = Pipeline(options.get("profile", "compact"), options.get("budget", "auto"),
                       options.get("verify", True))
        tpm = tc.planar_map
        tm = embed(tpm, job.triangulate(tpm))
        tm.tile = {"z": tiling.zoom, "x": x, "y": y, "box": box, "cuts": tc.cuts,
                   "border": tc.border}
        data = job.stream(tm)
        result.update(features=tpm.n_features, bytes=len(data))
        if out is not None:
            path = Path(out) / str(tiling.zoom) / str(x) / f"{y}.pmcdt"
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_bytes(data)
        else:
            result["data"] = data
    result["seconds"] = time.perf_counter() - t
    result["rows"] = int(len(np.unique(frag["rows"])))
    return result
