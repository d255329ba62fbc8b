"""OGC API Features items: parameter parsing, bbox filtering and paging.

Answers are assembled from the features' pre-serialized GeoJSON (see
:mod:`pmcdt.server.collections`), so a request costs an STRtree query, a sort
and a join.
"""

from __future__ import annotations

import json
import math
from datetime import datetime, timezone
from urllib.parse import urlencode

import numpy as np
import shapely

from ..codec.attributes import json_value
from .collections import Collection
from .errors import ApiError

DEFAULT_LIMIT = 10
MAX_LIMIT = 10_000
#: limit and offset beyond this many digits are refused (no collection holds 10^15 features).
MAX_DIGITS = 15


def parse_bbox(text: str | None, geographic: bool = True
               ) -> tuple[float, float, float, float] | None:
    """The ``bbox`` parameter: 4 (or 6, with heights) numbers in CRS84.

    ``geographic=False`` (a collection in unknown planar coordinates) skips
    the latitude range check.

    Raises
    ------
    ApiError
        400 on anything that is not 4 or 6 finite numbers with min <= max and
        latitudes within [-90, 90].

    Examples
    --------
    >>> parse_bbox("1,2,3,4")
    (1.0, 2.0, 3.0, 4.0)
    >>> parse_bbox("-10,20,0,5,60,100")
    (-10.0, 20.0, 5.0, 60.0)
    >>> parse_bbox("1,2,3")
    Traceback (most recent call last):
    ...
    pmcdt.server.errors.ApiError: bbox must be 4 (or 6) comma-separated numbers, got '1,2,3'
    """
    if text is None:
        return None
    parts = text.split(",")
    try:
        vals = [float(v) for v in parts]
    except ValueError:
        vals = []
    if len(vals) not in (4, 6) or not all(math.isfinite(v) for v in vals):
        raise ApiError(400, f"bbox must be 4 (or 6) comma-separated numbers, got {text!r}")
    if len(vals) == 6:
        vals = [vals[0], vals[1], vals[3], vals[4]]
    x0, y0, x1, y1 = vals
    if y0 > y1:
        raise ApiError(400, f"bbox has its lower latitude {y0} above its upper latitude {y1}")
    if x0 > x1:
        raise ApiError(400, f"bbox crosses the antimeridian (xmin {x0} > xmax {x1}); "
                            "this server does not support that: send two boxes")
    if geographic and (y0 < -90 or y1 > 90):
        raise ApiError(400, f"bbox latitudes must lie within [-90, 90], got {y0}, {y1}")
    if geographic and (x0 < -180 or x1 > 180):
        raise ApiError(400, f"bbox longitudes must lie within [-180, 180], got {x0}, {x1}")
    return (x0, y0, x1, y1)


def parse_int(name: str, text: str | None, default: int, minimum: int) -> int:
    """A non-negative integer parameter (``limit``, ``offset``).

    Examples
    --------
    >>> parse_int("limit", None, 10, 1), parse_int("offset", "20", 0, 0)
    (10, 20)
    >>> parse_int("limit", "2.5", 10, 1)
    Traceback (most recent call last):
    ...
    pmcdt.server.errors.ApiError: limit must be an integer >= 1, got '2.5'
    """
    if text is None:
        return default
    t = text.strip()
    shown = text if len(text) <= 40 else text[:40] + "..."
    if not (t.isdigit() or (t.startswith("+") and t[1:].isdigit())):
        raise ApiError(400, f"{name} must be an integer >= {minimum}, got {shown!r}")
    if len(t.lstrip("+0")) > MAX_DIGITS:
        raise ApiError(400, f"{name} {shown!r} is too large (at most {MAX_DIGITS} digits)")
    if int(t) < minimum:
        raise ApiError(400, f"{name} must be an integer >= {minimum}, got {shown!r}")
    return int(t)


def parse_limit(text: str | None) -> int:
    """``limit``: default 10; above the maximum it is clamped (OGC API Features 7.15.3)."""
    return min(parse_int("limit", text, DEFAULT_LIMIT, 1), MAX_LIMIT)


def matching(c: Collection, bbox: tuple[float, float, float, float] | None,
             filters: dict[str, str] | None = None) -> np.ndarray:
    """Indices (ascending) of the features whose geometry intersects ``bbox``.

    ``filters`` maps property names to a value their text must equal (the
    simple property filters of OGC API Features Part 1, 7.15.5).
    """
    if bbox is None:
        idx = np.arange(len(c))
    else:
        idx = np.sort(c.tree84.query(shapely.box(*bbox), predicate="intersects"))
    for name, value in (filters or {}).items():
        col = c.columns[name]
        idx = idx[np.array([str(json_value(col[k])) == value for k in idx], dtype=bool)]
    return idx


def _now() -> str:
    return datetime.now(timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")


def items_body(c: Collection, base_url: str, query: dict[str, str],
               bbox: tuple[float, float, float, float] | None, limit: int, offset: int,
               filters: dict[str, str] | None = None) -> bytes:
    """The GeoJSON FeatureCollection of one page of ``/items``.

    ``query`` holds the request's other parameters, kept in the paging links.
    """
    idx = matching(c, bbox, filters)
    page = idx[offset:offset + limit]
    n = len(idx)

    def link(rel: str, off: int | None, title: str) -> dict:
        q = dict(query)
        q["limit"] = str(limit)
        if off is not None:
            q["offset"] = str(off)
        else:
            q.pop("offset", None)
        return {"href": f"{base_url}?{urlencode(q)}", "rel": rel,
                "type": "application/geo+json", "title": title}

    links = [link("self", offset if offset else None, "this page")]
    if offset + limit < n:
        links.append(link("next", offset + limit, "next page"))
    if offset > 0:
        links.append(link("prev", max(offset - limit, 0), "previous page"))
    links.append({"href": base_url.rsplit("/items", 1)[0], "rel": "collection",
                  "type": "application/json", "title": c.title})
    head = json.dumps({"type": "FeatureCollection", "numberMatched": n,
                       "numberReturned": int(len(page)), "timeStamp": _now(),
                       "links": links}, separators=(",", ":"))
    feats = b",".join(c.feature_json[k] for k in page)
    return head[:-1].encode() + b',"features":[' + feats + b"]}"
