"""TopoJSON objects as polygon layers, keeping the topology's integer grid.

A quantized topology (one with a ``transform``) stores delta-encoded integer
arc coordinates: those integers *are* grid coordinates, so the geometries are
built in them and the grid (``translate``, ``scale``) is handed on with the
layer.  A topology without ``transform`` (e.g. NYC's nybb) has absolute float
coordinates and is read like any other source.
"""

from __future__ import annotations

import json
import re
from itertools import chain
from pathlib import Path

import numpy as np
import shapely

from .layer import Layer, TopoGrid

_TOPOLOGY_RE = re.compile(rb'"type"\s*:\s*"Topology"')
_PEEK = 1 << 16
#: Coordinates (and quantized positions) beyond this are rejected: doubles lose integers there.
_COORD_LIMIT = 2.0**53
#: GeometryCollections nested deeper than this are rejected.
_MAX_NESTING = 32
_ARC_KINDS = {"Polygon": 2, "MultiPolygon": 3, "LineString": 1, "MultiLineString": 2}
_POINT_KINDS = {"Point": 0, "MultiPoint": 1}


def is_topojson(path: Path) -> bool:
    """Whether a file is a TopoJSON topology, judged by its content.

    The ``"type": "Topology"`` member is looked for in the first 64 KiB (every
    writer we know puts it first); ``.topojson`` files are parsed regardless.
    """
    try:
        with open(path, "rb") as f:
            head = f.read(_PEEK)
    except (IsADirectoryError, PermissionError):
        return False
    if not head.lstrip().startswith(b"{"):
        return False
    return bool(_TOPOLOGY_RE.search(head)) or path.suffix.lower() == ".topojson"


def _crs_member(topo: dict) -> str | None:
    """A ``crs`` member some writers add (not in the TopoJSON spec)."""
    crs = topo.get("crs")
    if isinstance(crs, str):
        return crs
    if isinstance(crs, dict):
        name = crs.get("properties", {}).get("name")
        if isinstance(name, str):
            return name
    return None


def _no_constant(name: str):
    raise ValueError(f"{name} is not JSON (TopoJSON numbers are finite)")


def _column(values: list) -> np.ndarray:
    """A typed column when the values allow it, else an object array."""
    present = [v for v in values if v is not None]
    if len(present) == len(values) and present:
        if all(isinstance(v, bool) for v in present):
            return np.array(values, dtype=bool)
        if all(isinstance(v, int) and not isinstance(v, bool) for v in present):
            if all(-(1 << 63) <= v < (1 << 63) for v in present):
                return np.array(values, dtype=np.int64)
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
            return np.array(values, dtype=np.float64)
    out = np.empty(len(values), dtype=object)
    out[:] = values
    return out


class _Arcs:
    def __init__(self, topo: dict, quantized: bool, flat=None):
        """``flat``: the arcs as `_flat_arcs` gives them, when it did."""
        self.quantized = quantized
        if flat is not None:
            xy, off = flat
            self.arcs = [xy[a:b] for a, b in zip(off[:-1].tolist(), off[1:].tolist())]
            return
        self.arcs = []
        for k, a in enumerate(topo.get("arcs", [])):
            arr = np.asarray(a, dtype=np.int64 if quantized else np.float64)
            if arr.ndim != 2 or arr.shape[0] < 1 or arr.shape[1] < 2:
                raise ValueError(f"TopoJSON arc {k} is malformed")
            arr = arr[:, :2]
            self.arcs.append(np.cumsum(arr, axis=0) if quantized else arr)

    def ring(self, indices: list[int]) -> np.ndarray:
        parts = []
        for i in indices:
            if i >= len(self.arcs) or ~i >= len(self.arcs):
                raise ValueError(f"TopoJSON arc index {i} out of range")
            a = self.arcs[i] if i >= 0 else self.arcs[~i][::-1]
            parts.append(a if not parts else a[1:])
        coords = np.concatenate(parts) if parts else np.empty((0, 2))
        if len(coords) and not np.array_equal(coords[0], coords[-1]):
            coords = np.vstack([coords, coords[:1]])
        # A ring of fewer than four positions cannot be a LinearRing; pad it
        # with its first point so it survives as a zero-area ring that the
        # quantization stage reports as collapsed instead of losing it here.
        while 0 < len(coords) < 4:
            coords = np.vstack([coords, coords[:1]])
        return coords.astype(np.float64)

    def polygon(self, rings: list[list[int]]) -> shapely.Polygon:
        built = [self.ring(r) for r in rings]
        built = [r for r in built if len(r)]
        if not built:
            return shapely.Polygon()
        return shapely.Polygon(built[0], built[1:])


def _geometry(g: dict, arcs: _Arcs):
    kind = g.get("type")
    if kind is None:
        return None
    if kind == "Polygon":
        return arcs.polygon(g.get("arcs", []))
    if kind == "MultiPolygon":
        return shapely.MultiPolygon([arcs.polygon(p) for p in g.get("arcs", []) if p])
    if kind in ("Point", "MultiPoint"):
        # Only built so that the pipeline can name the non-polygon feature.
        c = np.atleast_2d(np.asarray(g.get("coordinates", []), dtype=np.float64))
        return shapely.multipoints(c[:, :2]) if c.size else shapely.MultiPoint()
    if kind in ("LineString", "MultiLineString"):
        lines = g.get("arcs", [])
        lines = [lines] if kind == "LineString" else lines
        return shapely.MultiLineString([_line(arcs, a) for a in lines if a])
    if kind == "GeometryCollection":
        return shapely.GeometryCollection(
            [x for x in (_geometry(c, arcs) for c in g.get("geometries", []))
             if x is not None]
        )
    raise ValueError(f"TopoJSON geometry type {kind!r} is not supported")


def _line(arcs: _Arcs, indices: list[int]) -> np.ndarray:
    parts = []
    for i in indices:
        a = arcs.arcs[i] if i >= 0 else arcs.arcs[~i][::-1]
        parts.append(a if not parts else a[1:])
    return np.concatenate(parts).astype(np.float64)


def _number(v) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _flat_arcs(arcs: list, quantized: bool):
    """Every arc's positions in one array (absolute: quantized deltas summed, int64; else
    float64) and the arcs' offsets, in one pass over the numbers, when every arc is a
    non-empty list of positions of two plain numbers (integers when quantized) whose sums
    stay within ±2^53; else None, and `_arc_problem` looks at each arc to name the one at
    fault."""
    try:
        lens = np.fromiter(map(len, arcs), dtype=np.int64, count=len(arcs))
        positions = list(chain.from_iterable(arcs))
        if not len(lens) or not lens.all() or set(map(type, positions)) != {list}:
            return None
        if (np.fromiter(map(len, positions), dtype=np.int64, count=len(positions)) != 2).any():
            return None
        values = list(chain.from_iterable(positions))
        if not set(map(type, values)) <= ({int} if quantized else {int, float}):
            return None  # bools, strings, nested lists, floats in a quantized topology
        xy = np.fromiter(values, dtype=np.int64 if quantized else np.float64,
                         count=len(values)).reshape(-1, 2)
    except (TypeError, OverflowError):
        return None
    off = np.zeros(len(lens) + 1, dtype=np.int64)
    np.cumsum(lens, out=off[1:])
    mag = np.abs(xy.astype(np.float64))
    if not (mag < _COORD_LIMIT).all():  # NaN and infinities too
        return None
    if quantized:
        # Each arc's partial sums are bounded by its sum of magnitudes: below 2^52 (float
        # rounding aside, below 2^53), the wrapping int64 sums over all arcs, less the sum
        # before each arc, are the exact positions.
        if not (np.add.reduceat(mag, off[:-1], axis=0) < _COORD_LIMIT / 2).all():
            return None
        cs = np.cumsum(xy, axis=0)
        before = np.vstack([np.zeros((1, 2), dtype=np.int64), cs[off[1:-1] - 1]])
        xy = cs - np.repeat(before, lens, axis=0)
    return xy, off


def validate_topology(topo, where: str):
    """Check a whole TopoJSON document before anything is built from it: its members' types,
    every arc's positions (numbers, finite, within ±2^53; integers when quantized), the
    transform, and in every object every geometry's type, arc indices (integers within the
    arcs) and coordinates.

    Returns
    -------
    The arcs as `_flat_arcs` gives them, or None where it does not (then `_Arcs` builds them).

    Raises
    ------
    ValueError
        One line naming `where` (the file), and the arc, or the object and geometry, at fault.
    """
    if not isinstance(topo, dict) or topo.get("type") != "Topology":
        raise ValueError(f"{where}: not a TopoJSON topology")
    transform = topo.get("transform")
    if transform is not None:
        _check_transform(transform, where)
    arcs = topo.get("arcs", [])
    if not isinstance(arcs, list):
        raise ValueError(f"{where}: TopoJSON 'arcs' must be a list, not {type(arcs).__name__}")
    flat = _flat_arcs(arcs, transform is not None)
    for k, a in enumerate(arcs if flat is None else ()):
        problem = _arc_problem(a, transform is not None)
        if problem:
            raise ValueError(f"{where}: TopoJSON arc {k} {problem}")
    objects = topo.get("objects")
    if not isinstance(objects, dict):
        raise ValueError(f"{where}: TopoJSON 'objects' must be an object")
    for name, obj in objects.items():
        stack = [(obj, "", 0)]
        while stack:
            g, label, depth = stack.pop()
            at = f"{where}: TopoJSON object {name!r}" + (f", geometry {label}" if label else "")
            if not isinstance(g, dict):
                raise ValueError(f"{at}: a geometry must be an object")
            if "id" in g and not (g["id"] is None or isinstance(g["id"], str) or _number(g["id"])):
                raise ValueError(f"{at}: id must be a string or a number")
            if not (g.get("properties") is None or isinstance(g.get("properties"), dict)):
                raise ValueError(f"{at}: properties must be an object")
            kind = g.get("type")
            if kind == "GeometryCollection":
                members = g.get("geometries", [])
                if not isinstance(members, list):
                    raise ValueError(f"{at}: geometries must be a list")
                if depth >= _MAX_NESTING:
                    raise ValueError(f"{at}: GeometryCollections nested more than "
                                     f"{_MAX_NESTING} deep")
                stack.extend((m, f"{label}.{i}" if label else str(i), depth + 1)
                             for i, m in enumerate(members))
                continue
            problem = _geometry_problem(g, kind, len(arcs))
            if problem:
                who = f" (id {g['id']!r})" if g.get("id") is not None else ""
                raise ValueError(f"{at}{who}: {problem}")
    return flat


def _check_transform(t, where: str) -> None:
    if not isinstance(t, dict):
        raise ValueError(f"{where}: TopoJSON transform must be an object")
    for key in ("scale", "translate"):
        v = t.get(key)
        if not (isinstance(v, list) and len(v) == 2 and all(_number(x) for x in v)
                and all(abs(x) < _COORD_LIMIT for x in v)):
            raise ValueError(f"{where}: TopoJSON transform {key} must be two finite numbers, "
                             f"got {v!r}")
    if 0 in t["scale"]:
        raise ValueError(f"{where}: TopoJSON transform scale {t['scale']!r} has a zero")


def _arc_problem(a, quantized: bool) -> str | None:
    """Why an arc is malformed, or None."""
    if not isinstance(a, list) or not a:
        return "must be a non-empty list of positions"
    try:
        arr = np.asarray(a)
    except ValueError:
        return "has positions of different lengths"
    if arr.dtype.kind == "O" and arr.ndim == 2 and all(_number(v) for v in arr.flat):
        return "holds a coordinate beyond ±2^53"  # integers too large for int64
    if arr.ndim != 2 or arr.shape[1] < 2 or arr.dtype.kind not in "iuf":
        return "must hold positions of two or more numbers"
    xy = arr[:, :2].astype(np.float64)
    if quantized:
        if arr.dtype.kind == "f" and not np.all(xy == np.round(xy)):
            return "holds a quantized position that is not an integer"
        xy = np.cumsum(xy, axis=0)
    if not np.all(np.abs(xy) < _COORD_LIMIT):
        return "holds a coordinate beyond ±2^53 (or not finite)"
    return None


def _geometry_problem(g: dict, kind, n_arcs: int) -> str | None:
    """Why a (non-collection) geometry is malformed, or None."""
    if kind is None:
        return None
    if kind in _ARC_KINDS:
        return _nested_problem(g.get("arcs"), _ARC_KINDS[kind], "arcs", _index_ok(n_arcs))
    if kind in _POINT_KINDS:
        return _nested_problem(g.get("coordinates"), _POINT_KINDS[kind] + 1, "coordinates",
                               _coordinate_ok)
    return f"geometry type {kind!r} is not supported"


def _index_ok(n_arcs: int):
    def ok(i) -> str | None:
        if type(i) is not int:
            return f"arc index {i!r} is not an integer"
        if not -n_arcs <= i < n_arcs:
            return f"arc index {i} is out of range (the topology has {n_arcs} arcs)"
        return None
    return ok


def _coordinate_ok(v) -> str | None:
    if not _number(v) or not abs(v) < _COORD_LIMIT:
        return f"coordinate {v!r} is not a finite number within ±2^53"
    return None


def _nested_problem(v, depth: int, what: str, leaf) -> str | None:
    """Check lists nested `depth` deep whose leaves pass `leaf` (iteratively)."""
    if v is None:
        return None
    stack = [(v, depth)]
    while stack:
        x, d = stack.pop()
        if d == 0:
            problem = leaf(x)
            if problem:
                return problem
            continue
        if not isinstance(x, list):
            return f"{what} must be lists nested {depth} deep, found {type(x).__name__}"
        stack.extend((y, d - 1) for y in x)
    return None


def read_topojson(path: Path, layer: str | None = None) -> Layer:
    """Read one object of a TopoJSON topology as a layer.

    Parameters
    ----------
    path : Path
        The file.
    layer : str or None
        The object name; required when the topology has more than one object.

    Raises
    ------
    ValueError
        On an unknown object (the message lists the objects), several objects
        and no choice, or malformed TopoJSON.
    """
    with open(path, encoding="utf-8") as f:
        try:
            topo = json.load(f, parse_constant=_no_constant)
        except ValueError as e:  # JSONDecodeError, UnicodeDecodeError, NaN
            raise ValueError(f"{path}: not valid JSON ({e})") from None
        except RecursionError:
            raise ValueError(f"{path}: JSON nested too deep to be TopoJSON") from None
    flat = validate_topology(topo, str(path))
    objects = topo["objects"]
    names = list(objects)
    if layer is None:
        if len(names) != 1:
            raise ValueError(
                f"{path} has {len(names)} TopoJSON objects {names}: choose one with layer=..."
            )
        layer = names[0]
    if layer not in objects:
        raise ValueError(f"{path} has no TopoJSON object {layer!r} (objects: {names})")
    obj = objects[layer]
    members = obj.get("geometries", []) if obj.get("type") == "GeometryCollection" else [obj]

    transform = topo.get("transform")
    arcs = _Arcs(topo, quantized=transform is not None, flat=flat)
    geoms = np.empty(len(members), dtype=object)
    for i, g in enumerate(members):
        geoms[i] = _geometry(g, arcs)

    keys: dict[str, None] = {}
    for g in members:
        for k in (g.get("properties") or {}):
            keys[k] = None
    columns: dict[str, np.ndarray] = {}
    has_ids = any("id" in g for g in members)
    id_values = [g.get("id") for g in members]
    if has_ids:
        columns["id" if "id" not in keys else "topojson_id"] = _column(id_values)
    for k in keys:
        columns[k] = _column([(g.get("properties") or {}).get(k) for g in members])
    topo_ids = None
    if has_ids:
        topo_ids = np.empty(len(members), dtype=object)
        topo_ids[:] = id_values

    grid = None
    if transform is not None:
        s, t = transform["scale"], transform["translate"]
        grid = TopoGrid(translate=(float(t[0]), float(t[1])), scale=(float(s[0]), float(s[1])))
    return Layer(geometries=geoms, columns=columns, crs=_crs_member(topo), source=str(path),
                 layer=layer, topo_grid=grid, topo_ids=topo_ids)
