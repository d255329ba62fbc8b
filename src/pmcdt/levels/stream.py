"""Encoding a hierarchy of levels as one progressive stream (docs/format.md, section 10).

The format, its refinements and the decoder are `pmcdt.codec.progressive`; this module
derives, from the hierarchy of `build_levels`, what each refinement says: per edge of a level
the vertices that come back on it, the chains of the faces that split back, and the true
feature of every face for the encoder's side of `refine` to code.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import replace

import numpy as np
from numpy.typing import NDArray

from ..codec import container
from ..codec.attributes import encode_table
from ..codec.progressive import (
    BASE_TAGS,
    MAX_INFLATED,
    MAX_NODES,
    LevelState,
    _pack,
    _Writer,
    base_state,
    decode_progressive,
    refine,
    write_levels,
)
from ..codec.stream import _feature_table, attribute_payload, encode, read_header
from ..conforming import conforming_delaunay
from ..embed import embed, triangle_features
from ..geometry import edge_keys, keys_in, point_keys, unique_keys
from .chains import find_chains
from .hierarchy import build_levels


def _exact_ids(exact_keys: NDArray[np.int64], points: NDArray) -> NDArray[np.int64]:
    """Index of each point among the exact map's (sorted) vertices."""
    k = point_keys(points)
    i = np.searchsorted(exact_keys, k)
    if not np.array_equal(exact_keys[np.minimum(i, len(exact_keys) - 1)], k):
        raise AssertionError("a level vertex is not a vertex of the exact map")
    return i


def encode_progressive(pm, levels: int | None = None, tolerances=None, verify: bool = True,
                       progress: bool | None = None, hierarchy: list | None = None) -> bytes:
    """Encode a planar map as a progressive stream of its `pmcdt.levels` hierarchy.

    Parameters
    ----------
    pm : PlanarMap
    levels, tolerances :
        As `pmcdt.levels.build_levels` (default: its default tolerances).
    hierarchy : list of Level, optional
        ``build_levels(pm, ...)`` when already at hand.
    verify : bool
        Decode every level again: each must have exactly its level's map edges, and
        the last exactly the triangulation and features of the single-level stream.

    Returns
    -------
    bytes
    """
    if hierarchy is None:
        hierarchy = build_levels(pm, tolerances=tolerances, levels=levels, progress=progress)
    exact_keys = point_keys(pm.points)
    tm_exact = embed(pm, conforming_delaunay(pm.points, pm.segments, budget=0))
    lv0 = hierarchy[0]
    tm0 = embed(lv0.map, conforming_delaunay(lv0.map.points, lv0.map.segments, budget=0))
    tf = np.where(tm0.triangle_feature >= 0,
                  lv0.feature_index[np.maximum(tm0.triangle_feature, 0)], -1)
    tm0 = replace(tm0, triangle_feature=tf, features=tm_exact.features,
                  column_types=tm_exact.column_types)
    single = container.unpack(encode(tm0, "compact", verify=verify))
    base = {t: single[t] for t in BASE_TAGS}
    header = read_header(base["HEAD"])
    st = base_state(base, header, MAX_NODES, MAX_INFLATED)
    # Stream feature numbers: level 0's from its FACE section, matched triangle by triangle.
    stream_of = np.full(pm.n_features, -1, dtype=np.int64)
    ta = _triangle_keys(_exact_ids(exact_keys, st.points)[st.triangles])
    tb = _triangle_keys(_exact_ids(exact_keys, lv0.map.points)[tm0.triangles])
    ia, ib = np.argsort(ta), np.argsort(tb)
    fa, fb = st.triangle_face[ia], tf[ib]
    stream_of[fb[fb >= 0]] = fa[fb >= 0]
    tol = [lv.tolerance for lv in hierarchy]
    refs = []
    for k in range(len(hierarchy) - 1):
        values, truth = _refinement_values(pm, hierarchy[k], hierarchy[k + 1], st, exact_keys)
        w = _Writer(values, _face_symbols(truth, stream_of))
        st = refine(st, w.get, pm.n_features)
        refs.append(w.enc.finish())
        if verify:
            _check_edges(st, hierarchy[k + 1].map, exact_keys)
    # Features never shown (no geometry at any level) come last, in the exact map's order.
    unseen = np.flatnonzero(stream_of < 0)
    stream_of[unseen] = st.seen + np.arange(len(unseen))
    order = np.argsort(stream_of)
    attr = attribute_payload(encode_table(_feature_table(tm_exact.features, order,
                                                         tm_exact.column_types)))
    parts = [(t, base[t]) for t in BASE_TAGS] + [("LEVS", write_levels(tol))]
    data = _pack(parts + [("REFN", r) for r in refs] + [("ATTR", attr)])
    if verify:
        _verify_last(data, tm_exact, stream_of, exact_keys)
    return data


def _triangle_keys(t: NDArray) -> NDArray:
    """One sortable key per triangle from its three (exact) vertex ids."""
    s = np.sort(t.astype(np.int64), axis=1)
    n = int(s.max(initial=0)) + 1
    return (s[:, 0] * n + s[:, 1]) * n + s[:, 2]


def _refinement_values(pm, coarse, fine, st: LevelState, exact_keys):
    """The symbols of the refinement from level `coarse` to `fine` but its faces'."""
    N = len(pm.points)
    ids = _exact_ids(exact_keys, st.points)      # decoder node -> exact vertex
    alive_c = np.zeros(N, dtype=bool)
    alive_c[_exact_ids(exact_keys, coarse.map.points)] = True
    alive_f = np.zeros(N, dtype=bool)
    alive_f[_exact_ids(exact_keys, fine.map.points)] = True
    shown = coarse.face_shown_as
    sid = pm.segment_face_ids
    side = np.where(sid >= 0, shown[np.maximum(sid, 0)], -1)
    chains = find_chains(N, pm.segments, side[:, 0] != side[:, 1], anchor_ok=alive_c)
    inserted: dict[tuple[int, int], list[int]] = {}
    seq, offs = chains.seq.tolist(), chains.offsets.tolist()
    ac, af = alive_c.tolist(), alive_f.tolist()
    for c in range(len(chains)):
        prev, run = seq[offs[c]], []
        for v in seq[offs[c] + 1: offs[c + 1]]:
            if ac[v]:
                inserted[(prev, v)] = run
                prev, run = v, []
            elif af[v]:
                run.append(v)
    P = st.points
    a, b = st.segments[:, 0], st.segments[:, 1]
    ea, eb = ids[a].tolist(), ids[b].tolist()
    counts, runs, pieces = [], [], []
    for u, w in zip(ea, eb, strict=True):
        run = inserted.get((u, w))
        if run is None:
            run = inserted[(w, u)][::-1]
        counts.append(len(run))
        runs += run
        path = [u] + run + [w]
        pieces += list(zip(path[:-1], path[1:], strict=True))
    if len(inserted) != len(st.segments):
        raise AssertionError("progressive encoder: the level's edges are not its chains' pieces")
    # Chains coming back: the finer level's edges that no edge of this level becomes.
    fine_ids = _exact_ids(exact_keys, fine.map.points)
    fs = fine_ids[fine.map.segments]
    done = unique_keys(edge_keys(np.array(pieces, dtype=np.int64).reshape(-1, 2)))
    rest = fs[~keys_in(edge_keys(fs), done)]
    ch = _nearest_order(find_chains(N, rest), pm.points) if len(rest) else None
    values: dict[str, NDArray] = {
        "counts": np.array(counts, dtype=np.int64),
        "inserted nodes": _offsets(P[a], P[b], np.array(counts, dtype=np.int64),
                                   pm.points[np.array(runs, dtype=np.int64)])}
    if ch is None:
        values.update({"chain count": np.array([0]), "chain lengths": np.empty(0, np.int64),
                       "chain x": np.empty(0, np.int64), "chain y": np.empty(0, np.int64)})
    else:
        seqs = ch
        lens = np.array([len(q) for q in seqs], dtype=np.int64)
        xy = pm.points[np.concatenate(seqs)]
        d = np.diff(np.concatenate([[[0, 0]], xy]), axis=0)
        values.update({"chain count": np.array([len(lens)]), "chain lengths": lens - 2,
                       "chain x": d[:, 0], "chain y": d[:, 1]})
    # The truth for the faces: the feature (exact index) on each side of the finer level's edges.
    sf = fine.map.segment_faces
    faces = np.where(sf >= 0, fine.feature_index[np.maximum(sf, 0)], -1)
    truth = (pm.points[fs], faces)
    return values, truth


def _nearest_order(chains, points: NDArray) -> list[NDArray[np.int64]]:
    """The chains in a greedy nearest-end order from (0, 0), each turned to start at the end
    nearest the previous chain's last point (short jumps cost few bits)."""
    seqs = [chains.seq[chains.offsets[c]: chains.offsets[c + 1]] for c in range(len(chains))]
    ends = np.array([[q[0], q[-1]] for q in seqs], dtype=np.int64)
    A, B = points[ends[:, 0]], points[ends[:, 1]]
    left = np.ones(len(seqs), dtype=bool)
    here = np.zeros(2, dtype=np.int64)
    out = []
    for _ in range(len(seqs)):
        da = np.abs(A - here).sum(axis=1)
        db = np.abs(B - here).sum(axis=1)
        d = np.where(left, np.minimum(da, db), np.iinfo(np.int64).max)
        c = int(np.argmin(d))
        left[c] = False
        q = seqs[c] if da[c] <= db[c] else seqs[c][::-1]
        out.append(q)
        here = points[q[-1]]
    return out


def _offsets(A: NDArray, B: NDArray, counts: NDArray, X: NDArray) -> NDArray[np.int64]:
    """(along, across) of the points X coming back on the edges A -> B, `counts[s]` of them on
    edge s, in order from A (section 10.3, step 1)."""
    seg = np.repeat(np.arange(len(A)), counts)
    i = np.arange(len(seg), dtype=np.int64) - (np.cumsum(counts) - counts)[seg] + 1
    D = (B - A)[seg]
    Aseg = A[seg]
    m = np.where(np.abs(D[:, 0]) >= np.abs(D[:, 1]), 0, 1)
    o = 1 - m
    r = np.arange(len(seg))
    L = np.abs(D[r, m])
    c1 = counts[seg] + 1
    t = (X[r, m] - Aseg[r, m]) * np.sign(D[r, m])
    along = t - (i * L) // c1
    across = X[r, o] - (Aseg[r, o] + (2 * t * D[r, o] + L) // (2 * L))
    return np.stack([along, across], axis=1)


def _face_symbols(truth, stream_of: NDArray[np.int64]) -> Callable:
    """The encoder's face symbols, given what `refine` predicts (section 10.3, step 3)."""
    seg_xy, seg_faces = truth

    def faces(prediction, has, state, region, **_):
        order = np.argsort(point_keys(state.points))
        sk = point_keys(state.points)[order]
        node = order[np.searchsorted(sk, point_keys(seg_xy.reshape(-1, 2)))].reshape(-1, 2)
        tf = triangle_features(state.points, state.triangles, node, seg_faces)
        n_regions = len(prediction)
        rtruth = np.full(n_regions, -1, dtype=np.int64)
        rtruth[region] = tf
        sym = np.empty(n_regions, dtype=np.int64)
        seen = state.seen
        for r, f in enumerate(rtruth.tolist()):
            s = -1 if f < 0 else int(stream_of[f])
            if f >= 0 and s < 0:  # a feature shown for the first time: the next number
                stream_of[f] = seen
                seen += 1
                sym[r] = 1
            elif has[r] and prediction[r] == s:
                sym[r] = 0
            else:
                sym[r] = 2 if s < 0 else 3 + s
        return sym

    return faces


def _check_edges(st: LevelState, level_map, exact_keys) -> None:
    got = unique_keys(edge_keys(_exact_ids(exact_keys, st.points)[st.segments]))
    want = unique_keys(edge_keys(_exact_ids(exact_keys, level_map.points)[level_map.segments]))
    if not np.array_equal(got, want):
        raise AssertionError("pmcdt progressive encoder self-check failed: a level decodes to "
                             "other map edges (please report this as a bug)")


def _verify_last(data: bytes, tm, stream_of: NDArray, exact_keys) -> None:
    d = decode_progressive(data)
    ok = len(d.points) == len(tm.points)
    if ok:
        ta = _triangle_keys(_exact_ids(exact_keys, d.points)[d.triangles])
        tb = _triangle_keys(np.asarray(tm.triangles, dtype=np.int64))
        fa = d.triangle_face[np.argsort(ta)]
        fb = np.where(tm.triangle_feature >= 0, stream_of[np.maximum(tm.triangle_feature, 0)],
                      -1)[np.argsort(tb)]
        ok = np.array_equal(np.sort(ta), np.sort(tb)) and np.array_equal(fa, fb)
    if not ok:
        raise AssertionError("pmcdt progressive encoder self-check failed: the last level is "
                             "not the single-level map (please report this as a bug)")


