"""What building a planar map found and changed: gaps, overlaps, collapses, snapping."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field


@dataclass
class Gap:
    """A region inside the map covered by no feature (stays an unassigned face).

    Attributes
    ----------
    face : int
        Its face index in the planar map (``face_feature[face] == -1``).
    area : float
        Area in CRS units squared.
    neighbours : tuple
        Ids of the features around it.
    sliver : bool
        Thin (isoperimetric ratio below 0.25): typically a border digitized twice.
    width : float
        Estimated largest width in grid cells (``3 * area / perimeter``).
    """

    face: int
    area: float
    neighbours: tuple
    sliver: bool = False
    width: float = 0.0


@dataclass
class Overlap:
    """A region covered by two or more features, given to one by the overlap rule.

    Attributes
    ----------
    area : float
        Area in CRS units squared.
    features : tuple
        Ids of every feature covering it.
    winner : object
        Id of the feature that got it.
    sliver : bool
        Thin (isoperimetric ratio below 0.25).
    width : float
        Estimated largest width in grid cells.
    """

    area: float
    features: tuple
    winner: object
    sliver: bool = False
    width: float = 0.0


@dataclass
class Collapsed:
    """Rings of a kept feature that vanished on the grid (zero area once rounded)."""

    feature: object
    rings: int
    area: float


@dataclass
class Repaired:
    """A feature whose polygon was invalid (in the input, or once rounded onto the grid) and
    was made valid (the semantics of GEOS ``make_valid`` method "structure", computed by the
    compiled build: docs/planar-build.md), with GEOS's reason and the area it
    had before and has after (CRS units squared)."""

    feature: object
    stage: str  # "input" or "grid" (valid in the input, invalid once rounded), or "snapping"
    reason: str
    area_before: float
    area_after: float


@dataclass
class Dropped:
    """A feature kept as an empty row (``on_error="keep"``, the default, in
    ``Report.emptied``) or left out of the map (``on_error="warn"``, in
    ``Report.dropped``), and why."""

    feature: object
    reason: str


@dataclass
class Snapping:
    """What snapping near-coincident borders changed.

    Attributes
    ----------
    tolerance : float
        In grid cells.
    vertices_moved : int
        Input vertices that moved onto a neighbour's vertex or border.
    vertices_inserted : int
        Neighbour vertices inserted into a border.
    features_changed : int
        Features whose geometry changed.
    slivers_before, slivers_after : int
        Thin gap and overlap regions without and with snapping.
    gap_area_before, overlap_area_before : float
        Gap and overlap areas (CRS units) without snapping.
    """

    tolerance: float
    vertices_moved: int = 0
    vertices_inserted: int = 0
    features_changed: int = 0
    slivers_before: int = 0
    slivers_after: int = 0
    gap_area_before: float = 0.0
    overlap_area_before: float = 0.0

    @property
    def slivers_removed(self) -> int:
        """Slivers that snapping closed."""
        return self.slivers_before - self.slivers_after


@dataclass
class Report:
    """Everything :func:`pmcdt.read` found, decided and changed, in one place.

    ``str(report)`` is a readable summary; :meth:`to_dict` a JSON-ready one.
    Areas are in CRS units squared.
    """

    source: str = ""
    layer: str | None = None
    id_source: str = ""
    n_input: int = 0
    grid: str = ""
    overlap_rule: str = "first"
    gaps: list[Gap] = field(default_factory=list)
    overlaps: list[Overlap] = field(default_factory=list)
    collapsed: list[Collapsed] = field(default_factory=list)
    repaired: list[Repaired] = field(default_factory=list)
    z_dropped: int = 0
    dropped: list[Dropped] = field(default_factory=list)
    emptied: list[Dropped] = field(default_factory=list)
    snapping: Snapping | None = None
    suggested_snap: float | None = None
    input_vertices: int = 0
    noded_vertices: int = 0
    noded_segments: int = 0
    segments_dissolved: int = 0
    noding: str = ""
    notes: list[str] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)

    @property
    def gap_area(self) -> float:
        """Total gap area."""
        return float(sum(g.area for g in self.gaps))

    @property
    def overlap_area(self) -> float:
        """Total overlap area."""
        return float(sum(o.area for o in self.overlaps))

    @property
    def slivers(self) -> int:
        """Thin gap and overlap regions."""
        return sum(g.sliver for g in self.gaps) + sum(o.sliver for o in self.overlaps)

    def overlap_pairs(self) -> dict[tuple, float]:
        """Overlap area per set of feature ids."""
        out: dict[tuple, float] = {}
        for o in self.overlaps:
            out[o.features] = out.get(o.features, 0.0) + o.area
        return out

    def to_dict(self) -> dict:
        """A JSON-serialisable dict of the report."""
        d = asdict(self)
        d.update(gap_area=self.gap_area, overlap_area=self.overlap_area, slivers=self.slivers)
        return d

    def __str__(self) -> str:
        def ids(xs, n=6):
            xs = list(xs)
            t = ", ".join(map(str, xs[:n]))
            return t + (f", ... ({len(xs)} in all)" if len(xs) > n else "")

        lines = [f"planar map of {self.source}" + (f" [{self.layer}]" if self.layer else ""),
                 f"  {self.grid}",
                 f"  features: {self.n_input} read, ids from {self.id_source},"
                 f" {len(self.emptied)} kept empty, {len(self.dropped)} dropped",
                 f"  vertices: {self.input_vertices:,} in, {self.noded_vertices:,} after noding;"
                 f" segments: {self.noded_segments:,} ({self.noding})"
                 + (f" ({self.segments_dissolved:,} inside one feature dissolved)"
                    if self.segments_dissolved else "")]
        lines.append(f"  gaps: {len(self.gaps)} (area {self.gap_area:.6g})"
                     + (f", e.g. between {ids(self.gaps[0].neighbours)}" if self.gaps else ""))
        lines.append(f"  overlaps: {len(self.overlaps)} (area {self.overlap_area:.6g}),"
                     f" resolved by rule {self.overlap_rule!r}")
        for feats, area in sorted(self.overlap_pairs().items(), key=lambda kv: -kv[1])[:5]:
            lines.append(f"    {ids(feats)}: {area:.6g}")
        if self.slivers:
            lines.append(f"  slivers (thin gaps/overlaps): {self.slivers}")
        if self.suggested_snap:
            lines.append(f"  many slivers: try snap={self.suggested_snap:g} (grid cells)")
        if self.snapping is not None:
            s = self.snapping
            lines.append(
                f"  snapping {s.tolerance:g} cells: {s.vertices_moved:,} vertices moved,"
                f" {s.vertices_inserted:,} inserted, {s.features_changed} features changed;"
                f" slivers {s.slivers_before} -> {s.slivers_after}")
        if self.collapsed:
            which = ids(c.feature for c in self.collapsed)
            lines.append(f"  collapsed rings: {sum(c.rings for c in self.collapsed)} in"
                         f" {len(self.collapsed)} features ({which})")
        if self.repaired:
            lines.append(f"  repaired: {len(self.repaired)} invalid features made valid")
            for r in self.repaired[:5]:
                where = {"input": "in the input", "grid": "once rounded onto the grid"}.get(
                    r.stage, f"after {r.stage}")
                lines.append(f"    {r.feature!r} {where}: {r.reason}; area {r.area_before:.6g}"
                             f" -> {r.area_after:.6g}")
            if len(self.repaired) > 5:
                lines.append(f"    ... ({len(self.repaired)} in all)")
        if self.z_dropped:
            lines.append(f"  Z coordinates dropped on {self.z_dropped} features (the map is "
                         f"planar)")
        for d in self.emptied[:10]:
            lines.append(f"  kept with an empty geometry {d.feature!r}: {d.reason}")
        for d in self.dropped[:10]:
            lines.append(f"  dropped {d.feature!r}: {d.reason}")
        for n in self.notes:
            lines.append(f"  note: {n}")
        return "\n".join(lines)
