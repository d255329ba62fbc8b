"""Stitching decoded tiles back into whole features, exactly (docs/tiles.md).

Per feature, the boundary edges of its pieces (the feature on their left) are gathered from
every tile; an edge along a tile line that the neighbour walks the other way lies inside the
feature and cancels; every cut node left on the boundary has one edge in and one out, and is
straightened away, as the decoder straightens Steiner chains.  What remains is exactly the
feature's boundary in the whole map, made into polygons by `shapely.polygonize`.
"""

from __future__ import annotations

from collections import defaultdict
from collections.abc import Callable, Iterable
from itertools import chain
from typing import Any

import numpy as np
import shapely
from numpy.typing import NDArray

from ..codec import DecodedMap


class StitchError(ValueError):
    """Tiles that do not fit together (not of one map, or a seam that disagrees)."""


def _key(xy: NDArray[np.int64]) -> NDArray[np.int64]:
    return (xy[..., 0].astype(np.int64) << 31) | xy[..., 1].astype(np.int64)


def _xy(key: int) -> tuple[int, int]:
    return (key >> 31, key & ((1 << 31) - 1))


class Stitcher:
    """Collects decoded tiles; `features` gives each feature's geometry in grid coordinates.

    A feature found in one tile only, touching no cut node, is taken as that tile decoded it.
    """

    def __init__(self) -> None:
        self.edges: dict[Any, list[NDArray[np.int64]]] = defaultdict(list)
        self.whole: dict[Any, Any] = {}
        self.tiles_of: dict[Any, int] = defaultdict(int)
        self.properties: dict[Any, dict] = {}
        self.cuts: set[int] = set()
        self.lines: tuple[set, set] = (set(), set())  # the x and the y of every tile line
        # Per feature, its edges along a tile's border (not map edges): the neighbouring
        # tile across must walk them back, each with the (z, x, y) of that neighbour.
        self.open: dict[Any, dict[tuple[int, int], tuple[int, int, int]]] = defaultdict(dict)
        self.grid = None

    def add(self, dm: DecodedMap) -> None:
        """Add one decoded tile."""
        if dm.tile is None:
            raise StitchError("a stream without a tile member is not a tile")
        if self.grid is None:
            self.grid = dm.grid
        elif (tuple(dm.grid.origin), tuple(dm.grid.scale)) != (tuple(self.grid.origin),
                                                               tuple(self.grid.scale)):
            raise StitchError(f"tile {dm.tile['z']}/{dm.tile['x']}/{dm.tile['y']} is on another"
                              " grid than the tiles before it")
        x0, y0, x1, y1 = dm.tile["box"]
        self.lines[0].update((x0, x1))
        self.lines[1].update((y0, y1))
        cuts = _key(np.asarray(dm.tile["cuts"], dtype=np.int64).reshape(-1, 2))
        self.cuts.update(cuts.tolist())
        b = np.asarray(dm.tile.get("border", []), dtype=np.int64).reshape(-1, 4)
        bk = _key(b.reshape(-1, 2, 2))
        border = {(int(u), int(v)) for u, v in bk} | {(int(v), int(u)) for u, v in bk}
        keys = _key(dm.points)
        rings = dm._rings()
        e, feat_of_edge = _ring_edges(rings, keys)
        nf = len(rings)
        # Per feature: whether a vertex is a cut node, and its edges along the tile's border
        # (both ends on the box's sides first, the few of those then looked up).
        cut_count = np.bincount(feat_of_edge[np.isin(e[:, 0], cuts)], minlength=nf)
        xy = np.stack([e >> 31, e & ((1 << 31) - 1)], axis=-1)
        on_box = ((xy[..., 0] == x0) | (xy[..., 0] == x1) | (xy[..., 1] == y0)
                  | (xy[..., 1] == y1)).all(axis=1)
        on_border: dict[int, list[tuple[int, int]]] = defaultdict(list)
        for k in np.flatnonzero(on_box).tolist():
            u, v = int(e[k, 0]), int(e[k, 1])
            if (u, v) in border:
                on_border[int(feat_of_edge[k])].append((u, v))
        side = _side_of_tile(dm.tile)
        bounds = np.searchsorted(feat_of_edge, np.arange(nf + 1))
        ids = dm.features.ids if hasattr(dm.features, "ids") else [f["id"] for f in dm.features]
        whole = []
        for f, fid in enumerate(ids):
            if fid not in self.properties:
                self.properties[fid] = dm.features[f].get("properties", {})
            self.tiles_of[fid] += 1
            edges_here = on_border.get(f)
            if edges_here:
                for u, v in edges_here:
                    self.open[fid][(u, v)] = side(u, v)
            elif self.tiles_of[fid] == 1 and not cut_count[f]:
                whole.append(f)
                continue
            if fid in self.whole:  # a second tile: the first one's piece becomes edges too
                self.edges[fid].append(_edges_of(self.whole.pop(fid)))
            self.edges[fid].append(e[bounds[f]:bounds[f + 1]])
        if whole:
            from ..codec.decoded import _assign_holes, _shapely_polygons

            polys = []
            for f in whole:
                shells = [r for r, sign in rings[f] if sign > 0]
                holes = [r for r, sign in rings[f] if sign < 0]
                polys.append(_assign_holes(dm.points, shells, holes))
            geoms = _shapely_polygons(dm.points.astype(np.float64), polys)
            for f, g in zip(whole, geoms):
                self.whole[ids[f]] = g

    def feature(self, fid) -> Any:
        """The geometry of one feature (grid coordinates)."""
        if fid in self.whole:
            return self.whole[fid]
        e = _cancel(np.concatenate(self.edges[fid]))
        left = [self.open[fid][(a, b)] for a, b in e.tolist() if (a, b) in self.open[fid]]
        if left:
            z, x, y = left[0]
            raise StitchError(f"feature {fid!r} goes on into tile {z}/{x}/{y}, which is not "
                              "given")
        return _polygons(_straighten(e, self.cuts, self.lines, fid))

    def needed(self, features=None) -> set[tuple[int, int, int]]:
        """The tiles the features (default: all) go on into, given or not."""
        fids = self.tiles_of if features is None else features
        return {t for f in fids for t in self.open.get(f, {}).values()}

    def features(self, only=None) -> dict[Any, Any]:
        """Every feature's geometry (grid coordinates), by id (or those of `only`)."""
        return {fid: self.feature(fid) for fid in self.tiles_of
                if only is None or fid in only}


def _ring_edges(rings: list, keys: NDArray[np.int64]):
    """The directed edges ``(u, v)`` (point keys) of every ring of every feature, grouped by
    feature in order, and the feature of each edge."""
    flat_rings = [r for rs in rings for r, _sign in rs]
    lens = np.fromiter(map(len, flat_rings), dtype=np.int64, count=len(flat_rings))
    per_feature = np.fromiter(map(len, rings), dtype=np.int64, count=len(rings))
    verts = np.fromiter(chain.from_iterable(flat_rings), dtype=np.int64, count=int(lens.sum()))
    start = np.cumsum(lens) - lens
    nxt = np.arange(1, len(verts) + 1)
    nxt[start + lens - 1] = start  # each ring closes on its first vertex
    feat_of_edge = np.repeat(np.repeat(np.arange(len(rings)), per_feature), lens)
    e = np.stack([keys[verts], keys[verts[nxt]]], axis=1).reshape(-1, 2)
    return e, feat_of_edge


def _side_of_tile(tile: dict):
    """The neighbour across the side of a tile that an edge along its border lies on."""
    z, x, y = tile["z"], tile["x"], tile["y"]
    x0, y0, x1, y1 = tile["box"]

    def side(u: int, v: int) -> tuple[int, int, int]:
        (ux, uy), (vx, _vy) = _xy(u), _xy(v)
        if ux == vx:
            return (z, x - 1, y) if ux == x0 else (z, x + 1, y)
        return (z, x, y - 1) if uy == y0 else (z, x, y + 1)

    return side


def _edges_of(geom) -> NDArray[np.int64]:
    """The directed boundary edges of a polygonal geometry, its inside on their left."""
    rings = shapely.get_rings(shapely.get_parts(shapely.orient_polygons(geom, exterior_cw=False)))
    out = []
    for r in rings:
        k = _key(np.asarray(shapely.get_coordinates(r), dtype=np.int64))
        out.append(np.stack([k[:-1], k[1:]], axis=1))
    return np.concatenate(out)


def _cancel(e: NDArray[np.int64]) -> NDArray[np.int64]:
    """Directed edges minus the pairs walked both ways (seams inside the feature)."""
    fwd = {(int(a), int(b)) for a, b in e}
    return np.array([(a, b) for a, b in fwd if (b, a) not in fwd], dtype=np.int64).reshape(-1, 2)


def _straighten(e: NDArray[np.int64], cuts: set[int], lines: tuple[set, set], fid
                ) -> list[tuple[int, int]]:
    """Edges with every cut node removed: a -> c -> b becomes a -> b."""
    succ: dict[int, int] = {}
    pred: dict[int, int] = {}
    plain = []
    for a, b in e.tolist():
        if a in cuts:
            if a in succ:
                raise StitchError(f"feature {fid!r}: cut node {_xy(a)} leads two ways")
            succ[a] = b
        if b in cuts:
            if b in pred:
                raise StitchError(f"feature {fid!r}: cut node {_xy(b)} is reached two ways")
            pred[b] = a
        if a not in cuts:
            if b not in cuts:
                plain.append((a, b))
    if set(succ) != set(pred):
        bad = next(iter(set(succ) ^ set(pred)))
        raise StitchError(f"feature {fid!r}: the tiles disagree at cut node {_xy(bad)}")
    for a, b in e.tolist():
        if a in cuts or b not in cuts:
            continue
        chain = [b]
        while chain[-1] in cuts:
            chain.append(succ[chain[-1]])
            if len(chain) > len(succ) + 1:
                raise StitchError(f"feature {fid!r}: a ring of cut nodes only")
        _straight(a, chain, lines, fid)
        plain.append((a, chain[-1]))
    return plain


def _straight(a: int, chain: list[int], lines: tuple[set, set], fid) -> None:
    """A chain a -> c1 -> ... -> b straightens into the segment a -> b only if no link runs
    along a tile line unless a -> b does (a straight segment crosses a line once: a link
    along it is the border of a tile whose neighbour is missing)."""
    p = [_xy(a)] + [_xy(c) for c in chain]
    for u, v in zip(p[:-1], p[1:]):
        for axis in (0, 1):
            if u[axis] == v[axis] and u[axis] in lines[axis] and not (
                    p[0][axis] == p[-1][axis] == u[axis]):
                raise StitchError(f"feature {fid!r}: its boundary runs along a tile's border "
                                  f"from {u} to {v}: a tile it covers is missing")


def _polygons(edges: list[tuple[int, int]]):
    """The polygon(s) left of the directed edges."""
    if not edges:
        return shapely.Polygon()
    xy = np.array([[_xy(a), _xy(b)] for a, b in edges], dtype=np.float64)
    directed = set(edges)
    faces = shapely.get_parts(shapely.polygonize(shapely.linestrings(xy)))
    faces = shapely.orient_polygons(faces, exterior_cw=False)
    keep = []
    for face in faces:
        c = np.asarray(face.exterior.coords, dtype=np.int64)
        k = _key(c)
        if (int(k[0]), int(k[1])) in directed:
            keep.append(face)
    if len(keep) == 1:
        return keep[0]
    return shapely.MultiPolygon(keep)


def stitch_around(fetch: Callable[[int, int, int], DecodedMap | None],
                  first: Iterable[tuple[int, int, int]],
                  held: Iterable[tuple[int, int, int]]) -> tuple[Stitcher, set]:
    """The tiles `first` stitched, with every tile of `held` that their features go on into
    (and the tiles those go on into): the features of `first`, whole.

    Parameters
    ----------
    fetch : callable
        ``fetch(z, x, y)``: the decoded tile.
    first, held : iterable of (z, x, y)
        The tiles asked for; every tile the map has.

    Returns
    -------
    stitcher : Stitcher
    wanted : set
        The ids of the features of the tiles `first` (whole in `stitcher`).
    """
    held = set(held)
    st, got = Stitcher(), set()
    for zxy in first:
        got.add(tuple(zxy))
        st.add(fetch(*zxy))
    wanted = set(st.tiles_of)
    while more := sorted((st.needed(wanted) & held) - got):
        for zxy in more:
            got.add(zxy)
            st.add(fetch(*zxy))
    return st, wanted


def stitch(tiles: Iterable[DecodedMap | bytes]) -> tuple[list[Any], NDArray[np.object_], Any]:
    """Whole features from their tiles.

    Parameters
    ----------
    tiles : iterable of DecodedMap or bytes
        Decoded tiles (or their streams) of one tiled map, any subset of it: a feature is
        whole when every tile it touches is given.

    Returns
    -------
    ids : list
    geometries : ndarray of shapely geometries, in CRS coordinates
    properties : list of dict
    """
    from ..codec import decode

    st = Stitcher()
    for t in tiles:
        st.add(decode(t) if isinstance(t, (bytes, bytearray, memoryview)) else t)
    feats = st.features()
    ids = list(feats)
    geoms = np.empty(len(ids), dtype=object)
    geoms[:] = [feats[i] for i in ids]
    if st.grid is not None and len(ids):
        g = st.grid
        geoms = shapely.transform(geoms, lambda c: g.to_crs_coords(c))
    return ids, geoms, [st.properties[i] for i in ids]
