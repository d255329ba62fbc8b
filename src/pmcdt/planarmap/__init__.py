"""Planar maps from polygon layers: the pipeline of :func:`read`.

1. ``io.read_layer``   — read a path (GDAL / TopoJSON) or a GeoDataFrame;
2. ``select_ids``      — the feature ids (unique, or an error naming duplicates);
3. ``_polygonal``      — only polygons go on (else an error or a warning naming the feature);
4. ``quantize``        — choose the grid (TopoJSON's own, lossless step, precision, bits),
   round each polygon onto it, made valid; features that collapse are errors;
5. ``snap``            — optionally merge near-coincident borders (tolerance in cells);
6. ``arrangement``     — the compiled build: node every ring on the grid (exact, or snap
   rounding), faces of the arrangement, the features covering each (winding numbers),
   overlaps settled by the rule, dissolve into the final faces (gaps stay faces of
   feature -1);
7. ``report``          — gaps, overlaps, slivers (and a snap suggestion), collapses, drops.
"""

from __future__ import annotations

import math
import re
import sys
import time
import warnings
from dataclasses import replace

import numpy as np
import shapely
from numpy.typing import NDArray

from ..io import Layer, read_layer, select_ids
from .arrangement import RULES, arrange, shape_stats
from .model import GRID_LIMIT, Features, Grid, PackedPolygons, PlanarMap
from .quantize import choose_grid, collapsed_rings, count_rings, grid_transform, round_polygons
from .report import Collapsed, Dropped, Gap, Overlap, Repaired, Report
from .snap import snap_polygons

__all__ = ["GRID_LIMIT", "RULES", "Features", "Grid", "PlanarMap", "Report", "build",
           "build_from_polygons", "read"]

#: Slivers from which the report suggests a snapping tolerance.
MANY_SLIVERS = 10


class _Stages:
    """A progress bar over the pipeline's stages (tqdm), or nothing."""

    def __init__(self, enabled: bool, total: int, report: Report):
        self.report = report
        self.bar = None
        self.t = time.perf_counter()
        if enabled:
            from tqdm.auto import tqdm

            self.bar = tqdm(total=total, desc="pmcdt.read", unit="stage", leave=False)

    def done(self, name: str) -> None:
        now = time.perf_counter()
        self.report.timings[name] = self.report.timings.get(name, 0.0) + now - self.t
        self.t = now
        if self.bar is not None:
            self.bar.set_postfix_str(name)
            self.bar.update()

    def wrap(self, it, desc: str):
        if self.bar is None:
            return it
        from tqdm.auto import tqdm

        return tqdm(it, desc=desc, leave=False)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _polygonal(g) -> tuple[object | None, str | None]:
    """The polygonal geometry to use, or the reason it cannot be used."""
    if g is None:
        return None, "has no geometry"
    if g.is_empty:
        return None, "has an empty geometry"
    kind = g.geom_type
    if kind in ("Polygon", "MultiPolygon"):
        return g, None
    if kind == "GeometryCollection":
        parts = shapely.get_parts(g)
        kinds = {p.geom_type for p in parts if not p.is_empty}
        if kinds and kinds <= {"Polygon", "MultiPolygon"}:
            return shapely.union_all(parts), None
        return None, f"is a GeometryCollection with non-polygon parts ({sorted(kinds)})"
    return None, f"is a {kind}, not a polygon"


class _Problems:
    """Feature problems: raise, warn and drop, or (the default) warn and keep an empty row."""

    def __init__(self, on_error: str, report: Report, source: str):
        self.on_error, self.report, self.source = on_error, report, source
        self.kept_rows: list[int] = []

    def __call__(self, fid, row: int, reason: str) -> None:
        msg = f"{self.source}: feature {fid!r} {reason}"
        if self.on_error == "raise":
            raise ValueError(msg + " (on_error='keep' keeps it as an empty row, 'warn' drops it)")
        if self.on_error == "keep":
            warnings.warn(msg + " (kept with an empty geometry)", stacklevel=4)
            self.report.emptied.append(Dropped(feature=fid, reason=reason))
            self.kept_rows.append(int(row))
        else:
            warnings.warn(msg + " (dropped)", stacklevel=4)
            self.report.dropped.append(Dropped(feature=fid, reason=reason))


#: What a feature problem does (see :func:`read`).
ON_ERROR = ("keep", "warn", "raise")


def _first_problems(report: Report) -> str:
    probs = report.emptied + report.dropped
    return ("; e.g. " + "; ".join(f"feature {p.feature!r} {p.reason}" for p in probs[:3])
            if probs else "")


def _with_empty_rows(rows, packed, ids, seg_faces, face_feature, kept_rows):
    """Put the rows kept with an empty geometry back among the features, in source order."""
    all_rows = np.union1d(rows, np.asarray(kept_rows, dtype=np.int64))
    new_index = np.r_[np.searchsorted(all_rows, rows), -1]  # index -1 stays -1
    records = np.empty(len(all_rows), dtype=object)
    records[:] = [shapely.to_wkb(shapely.Polygon(), byte_order=1, flavor="iso")] * len(all_rows)
    records[new_index[:-1]] = packed.records()
    return (all_rows, PackedPolygons.from_records(records), ids[all_rows],
            new_index[seg_faces].astype(np.int32), new_index[face_feature].astype(np.int32))


def _gap_overlap_stats(q, rule, feature_area) -> tuple[int, float, float]:
    """Slivers, gap area and overlap area (grid cells) of an arrangement."""
    arr = arrange(q, rule, feature_area)
    n_cov = arr.n_cover
    sliver, _w = shape_stats(arr.fine_area, arr.fine_perimeter)
    return int(np.count_nonzero(sliver & (n_cov != 1))), float(arr.fine_area[n_cov == 0].sum()), \
        float(arr.fine_area[n_cov > 1].sum())


def _gap_neighbours(sf: NDArray[np.int32], sfe: NDArray[np.int32],
                    gap_faces: NDArray[np.int64]) -> dict[int, list[int]]:
    """The features across the border of each gap face (``sf``: the face on each side of
    each segment, ``sfe``: the feature)."""
    face = np.concatenate([sf[:, 0], sf[:, 1]])
    nb = np.concatenate([sfe[:, 1], sfe[:, 0]])
    keep = np.isin(face, gap_faces) & (nb >= 0)
    pairs = np.unique(np.stack([face[keep], nb[keep]], axis=1), axis=0)
    out: dict[int, list[int]] = {int(f): [] for f in gap_faces}
    for f, g in pairs.tolist():
        out[f].append(g)
    return out


def build(lay: Layer, id_field: str | None = None, precision: float | None = None,
          bits: int | None = None, snap: float | None = None, overlap_rule: str = "first",
          on_error: str = "keep", progress: bool | None = None,
          crs: str | None = None, noding: str | None = None,
          release_input: bool = False) -> PlanarMap:
    """Build a planar map from a layer (see :func:`read` for the parameters; ``noding=
    "snap rounding"`` snap-rounds even where noding could be exact, as `arrangement.arrange`
    with ``snap``; ``release_input`` drops the layer's geometries once they are on the grid,
    for a caller that does not use the layer again: one copy of the map less at the peak)."""
    if on_error not in ON_ERROR:
        raise ValueError(f"on_error must be one of {list(ON_ERROR)}, got {on_error!r}")
    if overlap_rule not in RULES:
        raise ValueError(f"unknown overlap_rule {overlap_rule!r}; choose one of {sorted(RULES)}")
    snap = 0.0 if snap is None else float(snap)
    if not (snap >= 0 and math.isfinite(snap)):
        raise ValueError(f"snap must be a non-negative number of grid cells, got {snap!r}")
    report = Report(source=lay.source, layer=lay.layer, n_input=len(lay),
                    overlap_rule=overlap_rule)
    if progress is None:
        progress = sys.stderr.isatty()
    stages = _Stages(bool(progress), 5, report)
    problem = _Problems(on_error, report, lay.source)
    try:
        return _build(lay, id_field, precision, bits, snap, overlap_rule, problem, stages, crs,
                      noding, release_input)
    finally:
        stages.close()


def _build(lay, id_field, precision, bits, snap, rule, problem, stages, crs,
           noding=None, release_input=False) -> PlanarMap:
    report = problem.report
    if len(lay) == 0:
        raise ValueError(f"{lay.source}: empty layer" + (f" {lay.layer!r}" if lay.layer else ""))
    ids, id_source = select_ids(lay, id_field)
    report.id_source = id_source
    report.notes += lay.notes

    geoms = lay.geometries.copy()
    tid = shapely.get_type_id(geoms)  # -1 for a missing geometry
    usable = np.isin(tid, (shapely.GeometryType.POLYGON, shapely.GeometryType.MULTIPOLYGON))
    usable &= ~shapely.is_empty(geoms)
    for row in np.flatnonzero(~usable):  # the rare others, one by one
        poly, reason = _polygonal(geoms[row])
        if reason:
            problem(ids[row], row, reason)
        else:
            geoms[row], usable[row] = poly, True
    rows = np.flatnonzero(usable).astype(np.int64)
    if not len(rows):
        raise ValueError(f"{lay.source}: no polygon features to build a map from"
                         + _first_problems(report))
    geoms = geoms[rows]

    # --- grid and quantization
    topo = lay.topo_grid
    if topo is not None and (precision is not None or bits is not None):
        # Re-quantizing a topology: back to CRS coordinates first.
        t, s = np.asarray(topo.translate), np.asarray(topo.scale)
        geoms = shapely.transform(geoms, lambda c: c * s + t)
        topo = None
    if release_input:  # the source's geometries are referenced by `geoms` alone from here
        lay.geometries = None
    xy = shapely.get_coordinates(geoms)
    report.input_vertices = len(xy)
    report.z_dropped = int(np.count_nonzero(shapely.has_z(geoms)))
    grid = choose_grid(xy, topo, precision, bits)
    if not (release_input and report.z_dropped == 0):
        del xy  # every array that is no longer needed goes: peak memory is the map's
        xy = None  # (else the geometries, ours, are rounded in place from xy)
    grid = replace(grid, crs=crs if crs is not None else lay.crs)
    report.grid = str(grid)
    shift = None
    if topo is not None:
        shift = np.rint((np.asarray(grid.origin) - np.asarray(topo.translate))
                        / np.asarray(topo.scale))
        if shift.any():
            report.notes.append(f"TopoJSON indices shifted by {shift.tolist()} cells into range")
    def in_crs(why: str) -> str:
        # GEOS names the place in grid units: "Self-intersection[1048577 1048577]".
        m = re.fullmatch(r"(.*?)\[(\S+) (\S+)\]", why)
        if not m:
            return why
        x, y = (float(m[2]) * grid.scale[0] + grid.origin[0],
                float(m[3]) * grid.scale[1] + grid.origin[1])
        return f"{m[1].lower()} at ({x:.10g}, {y:.10g})"

    def note_repairs(fixes, after, stage):
        for k, st, why, before, _lives in fixes:
            report.repaired.append(Repaired(
                feature=ids[rows[k]], stage=stage or st, reason=in_crs(why),
                area_before=float(shapely.area(before)) * grid.cell_area,
                area_after=float(shapely.area(after[k])) * grid.cell_area))

    fixes: list = []
    q = round_polygons(geoms, fixes, grid_transform(grid, topo is not None, shift), xy)
    del xy
    note_repairs(fixes, q, "")
    stages.done("quantize")

    def collapse_check(q, before, what, every=False, lives=None):
        """Features gone on the grid, and the rings others lost; ``before``: the polygons
        before rounding of the candidates (all, or those repaired).  ``every``: look for lost
        rings in every candidate (a repair may trace as many rings as it lost), not only in
        those with fewer rings.  ``lives``: per candidate, which of its rings keep area, when
        its repair knew."""
        keep = ~shapely.is_empty(q)
        idx = np.asarray(list(before), dtype=np.int64)
        prior = np.empty(len(idx), dtype=object)
        prior[:] = [before[k] for k in idx.tolist()]
        keep[idx] &= shapely.area(q[idx]) > 0
        for k in np.flatnonzero(~keep):
            problem(ids[rows[k]], rows[k], f"collapses on the grid {what}"
                                           f"(cell {grid.scale[0]:.6g})")
        lost = keep[idx] if every else (count_rings(q[idx]) < count_rings(prior)) & keep[idx]
        for k, g in zip(idx[lost].tolist(), prior[lost]):
            n, area = collapsed_rings(g, (lives or {}).get(k))
            if n:
                report.collapsed.append(Collapsed(feature=ids[rows[k]], rings=n,
                                                  area=area * grid.cell_area))
        return keep

    # A polygon still valid once rounded kept every ring and its area: only the repaired
    # ones can have lost any.
    keep = collapse_check(q, {k: g for k, _st, _why, g, _l in fixes}, "", every=True,
                          lives={k: rl for k, _st, _why, _g, rl in fixes})
    rows, q = rows[keep], q[keep]
    del geoms, fixes
    if not len(rows):
        raise ValueError(f"{lay.source}: every feature collapsed on the grid"
                         + _first_problems(report))
    feature_area = shapely.area(q)

    # --- snapping
    if snap > 0:
        n_sl, gap_a, ov_a = _gap_overlap_stats(q, rule, feature_area)
        snapped, stats = snap_polygons(q, snap, progress=lambda it: stages.wrap(it, "snapping"))
        fixes = []
        q2 = round_polygons(snapped, fixes)
        note_repairs(fixes, q2, "snapping")
        keep = collapse_check(q2, dict(enumerate(q)), "once snapped ")
        rows, q = rows[keep], q2[keep]
        feature_area = shapely.area(q)
        stats.slivers_before = n_sl
        stats.gap_area_before = gap_a * grid.cell_area
        stats.overlap_area_before = ov_a * grid.cell_area
        report.snapping = stats
    stages.done("snap")

    # --- noding, faces, coverage, rule, dissolve: the compiled build
    # Packed: the rings' source now, the features' input polygons later; the geometries go
    # before the compiled build (its memory and theirs would add up at the peak).
    packed = PackedPolygons(q)
    del q
    arr = arrange(packed, rule, feature_area, snap=noding == "snap rounding", enclaves=True)
    report.noded_vertices, report.noded_segments = arr.noded_vertices, arr.noded_segments
    report.noding = arr.method
    stages.done("node, polygonize, assign")
    fid = ids[rows]

    n_cov = arr.n_cover
    sliver, width = shape_stats(arr.fine_area, arr.fine_perimeter)
    for f in np.flatnonzero(n_cov > 1):
        cov = tuple(fid[arr.cover_feature[arr.cover_off[f]:arr.cover_off[f + 1]]])
        report.overlaps.append(Overlap(area=float(arr.fine_area[f]) * grid.cell_area,
                                       features=cov, winner=fid[arr.fine_winner[f]],
                                       sliver=bool(sliver[f]), width=float(width[f])))
    if rule == "error" and report.overlaps:
        pairs = sorted(report.overlap_pairs().items(), key=lambda kv: -kv[1])
        listed = "; ".join(f"{list(k)}: {a:.6g}" for k, a in pairs[:5])
        raise ValueError(f"{lay.source}: {len(report.overlaps)} overlaps"
                         f" (area {report.overlap_area:.6g}) and overlap_rule='error':"
                         f" {listed}")
    report.segments_dissolved = arr.dissolved
    seg_faces, face_feature = arr.segment_features, arr.face_feature
    stages.done("dissolve")

    # --- features that got no face: covered by others under the rule, or, narrower than a
    # cell, gone in snap rounding (its hot pixels route a half-cell triangle's diagonal along
    # its other two sides)
    present = np.zeros(len(rows), dtype=bool)
    present[face_feature[face_feature >= 0]] = True
    if not present.all():
        covers = np.zeros(len(rows), dtype=bool)
        covers[arr.cover_feature] = True
        for k in np.flatnonzero(~present):
            why = (f"is entirely covered by other features and gets no area under"
                   f" overlap_rule={rule!r}" if covers[k] else
                   f"vanishes in snap rounding (area {feature_area[k]:.3g} cells: narrower than"
                   f" a cell; a finer grid, precision=, keeps it)")
            problem(fid[k], rows[k], why)
        remap = np.cumsum(present) - 1
        remap = np.r_[remap, -1]  # index -1 stays -1
        seg_faces = remap[seg_faces].astype(np.int32)
        face_feature = remap[face_feature].astype(np.int32)
        rows, packed, fid = rows[present], packed[present], fid[present]

    # --- gaps
    sl2, w2 = shape_stats(arr.face_area, arr.face_perimeter)
    gap_faces = np.flatnonzero(face_feature == -1)
    neighbours = _gap_neighbours(arr.segment_faces, seg_faces, gap_faces)
    for f in gap_faces:
        nb = neighbours[int(f)]
        report.gaps.append(Gap(face=int(f), area=float(arr.face_area[f]) * grid.cell_area,
                               neighbours=tuple(fid[nb]), sliver=bool(sl2[f]),
                               width=float(w2[f])))
    if report.snapping is not None:
        report.snapping.slivers_after = report.slivers
    elif report.slivers >= MANY_SLIVERS:
        widths = [g.width for g in report.gaps if g.sliver] + \
            [o.width for o in report.overlaps if o.sliver]
        report.suggested_snap = float(math.ceil(np.percentile(widths, 90)))

    if problem.kept_rows:  # the rows kept with an empty geometry, in source order
        rows, packed, fid, seg_faces, face_feature = _with_empty_rows(
            rows, packed, ids, seg_faces, face_feature, problem.kept_rows)
    columns = {k: v[rows] for k, v in lay.columns.items()}
    features = Features(ids=fid, columns=columns, id_field=id_field, id_source=report.id_source,
                        rows=rows, input_polygons=packed, source=lay.source,
                        layer=lay.layer)
    pm = PlanarMap(grid=grid, points=arr.points, segments=arr.segments, segment_faces=seg_faces,
                   segment_face_ids=arr.segment_faces, face_feature=face_feature,
                   face_area=arr.face_area, features=features, report=report)
    stages.done("report")
    return pm


def read(source, layer: str | None = None, id_field: str | None = None,
         precision: float | None = None, bits: int | None = None, snap: float | None = None,
         overlap_rule: str = "first", on_error: str = "keep",
         progress: bool | None = None, crs: str | None = None) -> PlanarMap:
    """Read a polygon layer and build its planar map on the integer grid.

    Parameters
    ----------
    source : str, os.PathLike or GeoDataFrame
        GeoPackage, Shapefile, GeoJSON, FlatGeobuf (anything GDAL reads), a
        TopoJSON topology or a GeoParquet file (both recognised by content),
        or a GeoDataFrame.
    layer : str, optional
        GDAL layer or TopoJSON object; required when the source has several.
    id_field : str, optional
        Column with the feature ids.  Default: the TopoJSON ``id`` members,
        else a column ``id``, ``ID`` or ``fid`` with distinct values, else the
        row index.  Ids must be unique: duplicates raise ValueError naming them.
    precision : float, optional
        Grid cell size in CRS units.
    bits : int, optional
        Instead of ``precision``: the data extent spans fewer than ``2**bits``
        cells (finest power-of-two cell size that does; at most 30).
        Default for both: TopoJSON keeps its own grid; other sources get the
        coarsest step on which every coordinate lies (integers, decimals,
        binary fractions) when the data then fits, else ``bits=29``.
        ``map.grid`` says which grid was chosen and whether it is lossless.
    snap : float, optional
        Snapping tolerance in grid cells (default 0: exact).  Merges borders
        digitized twice by neighbours before noding; ``map.report.snapping``
        says what moved.  The report suggests a value when it finds many slivers.
    overlap_rule : {"first", "last", "largest", "smallest", "error"}
        Who gets a region that several features cover (see ``RULES``).  A
        feature that the rule would leave with no area at all (an enclave drawn
        on top of its surroundings) wins the regions it covers instead.
        Regions no feature covers (gaps) stay faces of feature -1.
    on_error : {"keep", "warn", "raise"}
        A feature with no, an empty or a non-polygon geometry, one that
        collapses on the grid or still gets no area under the overlap rule:
        keep it as a row with an empty geometry and warn, naming it (default;
        ``map.report.emptied`` lists them, their attributes are encoded); warn,
        drop it and list it in ``map.report.dropped``; or raise ValueError
        naming it.
    progress : bool, optional
        Show progress bars (tqdm); default: when stderr is a terminal.
    crs : str, optional
        Override or supply the CRS (e.g. ``"EPSG:4326"`` for us-atlas TopoJSON,
        which does not state it).

    Returns
    -------
    PlanarMap

    Raises
    ------
    ValueError
        Missing file, unknown layer, empty layer, duplicate ids, bad options,
        a layer where no feature is usable, and (with ``on_error="raise"``)
        every feature problem above.

    Examples
    --------
    >>> import pmcdt
    >>> from importlib import resources
    >>> path = resources.files("pmcdt") / "data" / "nl-gemeenten.topo.json"
    >>> m = pmcdt.read(path, layer="gm_features")
    >>> m.grid.method, m.grid.lossless, m.n_features
    ('topojson', True, 352)
    >>> m.check()
    """
    t = time.perf_counter()
    lay = read_layer(source, layer)
    dt = time.perf_counter() - t
    pm = build(lay, id_field=id_field, precision=precision, bits=bits, snap=snap,
               overlap_rule=overlap_rule, on_error=on_error, progress=progress, crs=crs,
               release_input=not hasattr(source, "geometry"))  # a GeoDataFrame stays whole
    pm.report.timings = {"read": dt, **pm.report.timings}
    return pm


def build_from_polygons(polygons, ids=None, **kwargs) -> PlanarMap:
    """Build a planar map from shapely polygons (CRS-less), e.g. for tests.

    Parameters
    ----------
    polygons : sequence of shapely geometries
    ids : sequence, optional
        Feature ids (default: the index).
    **kwargs
        As for :func:`read`.
    """
    geoms = np.empty(len(polygons), dtype=object)
    geoms[:] = list(polygons)
    cols = {} if ids is None else {"id": np.asarray(list(ids), dtype=object)}
    lay = Layer(geometries=geoms, columns=cols, crs=None, source="polygons")
    if ids is not None:
        kwargs.setdefault("id_field", "id")
    return build(lay, **kwargs)
