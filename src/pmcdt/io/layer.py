"""The layer record every reader returns, and the choice of the feature ids."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

_MAX_LISTED = 5
#: Column names tried, in order, for the default feature id.
ID_CANDIDATES = ("id", "ID", "fid")


@dataclass
class TopoGrid:
    """The quantization grid of a TopoJSON topology (its ``transform``).

    Attributes
    ----------
    translate : tuple of float
        ``transform.translate``: the CRS coordinates of grid point ``(0, 0)``.
    scale : tuple of float
        ``transform.scale``: the cell size along x and y.
    """

    translate: tuple[float, float]
    scale: tuple[float, float]


@dataclass
class Layer:
    """One polygon layer as read from a source, before any quantization.

    Attributes
    ----------
    geometries : ndarray of shapely geometries
        One geometry per input row (``None`` for a missing geometry).  In CRS
        coordinates, except for quantized TopoJSON, where they are in the
        topology's integer coordinates (see ``topo_grid``).
    columns : dict of str to ndarray
        Every attribute column, one value per input row, in source order.
    crs : str or None
        ``"EPSG:<code>"`` when the source names an EPSG code, else WKT, else None.
    source : str
        A description of where the layer came from (path or ``"GeoDataFrame"``).
    layer : str or None
        The layer (GDAL) or object (TopoJSON) name read.
    topo_grid : TopoGrid or None
        Set when ``geometries`` are integer TopoJSON coordinates.
    topo_ids : ndarray or None
        The TopoJSON ``id`` members (None where absent), or None.
    notes : list of str
        Facts worth reporting (e.g. a CRS that was discarded and why).
    """

    geometries: NDArray[np.object_]
    columns: dict[str, NDArray]
    crs: str | None
    source: str
    layer: str | None = None
    topo_grid: TopoGrid | None = None
    topo_ids: NDArray[np.object_] | None = None
    notes: list[str] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.geometries)


def data_bounds(geoms: NDArray[np.object_]) -> tuple[float, float, float, float] | None:
    """``(xmin, ymin, xmax, ymax)`` of the geometries that are neither missing nor empty, or
    None when there is none."""
    import shapely

    b = shapely.bounds(geoms).reshape(-1, 4)
    b = b[~np.isnan(b[:, 0])]
    if not len(b):
        return None
    return (float(b[:, 0].min()), float(b[:, 1].min()), float(b[:, 2].max()),
            float(b[:, 3].max()))


def _listed(values) -> str:
    values = list(values)
    text = ", ".join(repr(v) for v in values[:_MAX_LISTED])
    if len(values) > _MAX_LISTED:
        text += f" and {len(values) - _MAX_LISTED} more"
    return text


def _is_missing(v) -> bool:
    return v is None or (isinstance(v, float) and np.isnan(v))


def _as_python(v):
    """Plain Python scalars for ids (numpy scalars print and hash awkwardly)."""
    return v.item() if isinstance(v, np.generic) else v


def _plain_kind(values) -> bool:
    """Whether the values are a numpy array of integers or fixed-width strings (vectorised)."""
    return isinstance(values, np.ndarray) and values.dtype.kind in "iuU"


def as_ids(values: NDArray) -> NDArray[np.object_]:
    """The values as an object array of plain Python scalars."""
    if _plain_kind(values):
        return values.astype(object)  # Python ints / strs, without a loop in Python
    return np.array([_as_python(v) for v in values], dtype=object)


def _missing_rows(values) -> list[int]:
    if _plain_kind(values):
        return []
    return [i for i, v in enumerate(values) if _is_missing(v)]


def duplicate_ids(values: NDArray) -> list:
    """The values that occur more than once, in the order their second copies come."""
    if _plain_kind(values):
        order = np.argsort(values, kind="stable")
        v = values[order]
        again = np.flatnonzero(v[1:] == v[:-1]) + 1  # the later copies, sorted by value
        if not len(again):
            return []
        second = again[np.r_[True, v[again[1:]] != v[again[:-1]]]]  # each value's second copy
        return [_as_python(x) for x in values[np.sort(order[second])]]
    seen: set = set()
    dup: dict = {}
    for v in values:
        v = _as_python(v)
        if v in seen:
            dup[v] = None
        seen.add(v)
    return list(dup)


def select_ids(layer: Layer, id_field: str | None) -> tuple[NDArray[np.object_], str]:
    """Choose the feature ids of a layer.

    Parameters
    ----------
    layer : Layer
        The layer read.
    id_field : str or None
        A column name.  None picks the default: the TopoJSON ``id`` members if
        every geometry has a distinct one, else the first of the columns
        ``id``, ``ID``, ``fid`` whose values are complete and distinct, else the
        row index.

    Returns
    -------
    ids : ndarray of object
        One id per input row (Python ints or strings).
    source : str
        How the ids were chosen, for the report.

    Raises
    ------
    ValueError
        If ``id_field`` is not a column, or its values are missing or not
        unique (the message names the duplicate ids or the rows).

    Examples
    --------
    >>> import numpy as np
    >>> lay = Layer(np.array([None, None]), {"code": np.array(["a", "a"], dtype=object)}, None, "x")
    >>> select_ids(lay, None)[1]
    'row index'
    >>> select_ids(lay, "code")
    Traceback (most recent call last):
    ...
    ValueError: id field 'code' is not unique: duplicate ids 'a'
    """
    n = len(layer)
    if id_field is not None:
        if id_field not in layer.columns:
            raise ValueError(
                f"id field {id_field!r} is not a column of {layer.source}"
                f" (columns: {_listed(layer.columns)})"
            )
        values = layer.columns[id_field]
        missing = _missing_rows(values)
        if missing:
            raise ValueError(f"id field {id_field!r} has no value at rows {_listed(missing)}")
        dup = duplicate_ids(values)
        if dup:
            raise ValueError(f"id field {id_field!r} is not unique: duplicate ids {_listed(dup)}")
        return as_ids(values), f"column {id_field!r}"

    candidates: list[tuple[str, NDArray]] = []
    if layer.topo_ids is not None:
        candidates.append(("TopoJSON id", layer.topo_ids))
    candidates += [(f"column {c!r}", layer.columns[c]) for c in ID_CANDIDATES if c in layer.columns]
    for name, values in candidates:
        if _missing_rows(values) or duplicate_ids(values):
            layer.notes.append(f"{name} not used as feature id: missing or duplicate values")
            continue
        return as_ids(values), name
    return np.arange(n).astype(object), "row index"
