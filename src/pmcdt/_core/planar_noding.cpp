// Noding on the integer grid (see planar_noding.hpp).  Candidate pairs come
// from a uniform bucket grid: every segment is entered in the cells its
// one-unit neighbourhood crosses, every point in its own cell, so any point
// within one unit (Chebyshev) of a segment and any two intersecting segments
// share a cell.  Every decision is an exact integer predicate.
#include "planar_noding.hpp"

#include "radix.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <tuple>
#include <utility>

namespace pmcdt {
namespace {

using u64 = std::uint64_t;

struct Buckets {
    i64 c = 1;         // cell size in grid units
    u64 n_axis = 1;    // cells per axis
    static constexpr i64 shift = 2;  // keeps x - 1 >= 1

    explicit Buckets(const std::vector<DirSeg>& segs) {
        // Cell size: twice the median segment extent, so a cell holds a few
        // segments and a segment crosses a few cells.
        std::vector<i64> ext;
        ext.reserve(segs.size());
        for (const DirSeg& s : segs)
            ext.push_back(std::max(std::abs(i64(s.b.x) - s.a.x), std::abs(i64(s.b.y) - s.a.y)));
        if (!ext.empty()) {
            std::nth_element(ext.begin(), ext.begin() + ext.size() / 2, ext.end());
            c = std::max<i64>(4, 2 * ext[ext.size() / 2]);
        }
        n_axis = u64(((i64(1) << 31) + 2 * shift) / c + 2);
    }

    u64 key(i64 cx, i64 cy) const { return u64(cx) * n_axis + u64(cy); }
    u64 point_key(Pt p) const { return key((p.x + shift) / c, (p.y + shift) / c); }

    // Calls emit(key) for every cell the segment's one-unit neighbourhood meets.
    template <class Emit>
    void segment_cells(Pt a, Pt b, Emit&& emit) const {
        const double ax = double(a.x) + shift, ay = double(a.y) + shift;
        const double bx = double(b.x) + shift, by = double(b.y) + shift;
        const double xmin = std::min(ax, bx), xmax = std::max(ax, bx);
        const double ymin = std::min(ay, by), ymax = std::max(ay, by);
        const double m = 1.01;  // one unit plus slack for the rounding of y(x)
        const i64 cx0 = i64(std::floor(xmin - m)) / c, cx1 = i64(std::floor(xmax + m)) / c;
        for (i64 cx = cx0; cx <= cx1; ++cx) {
            const double xl = std::clamp(double(cx * c) - m, xmin, xmax);
            const double xr = std::clamp(double((cx + 1) * c) + m, xmin, xmax);
            double ylo = ymin, yhi = ymax;
            if (bx != ax) {
                const double yl = ay + (xl - ax) * (by - ay) / (bx - ax);
                const double yr = ay + (xr - ax) * (by - ay) / (bx - ax);
                ylo = std::max(ymin, std::min(yl, yr));
                yhi = std::min(ymax, std::max(yl, yr));
            }
            const i64 cy0 = i64(std::floor(ylo - m)) / c, cy1 = i64(std::floor(yhi + m)) / c;
            for (i64 cy = cy0; cy <= cy1; ++cy) emit(key(cx, cy));
        }
    }
};

inline bool box_overlap(const DirSeg& s, const DirSeg& t) {
    return std::max(s.a.x, s.b.x) >= std::min(t.a.x, t.b.x) &&
           std::max(t.a.x, t.b.x) >= std::min(s.a.x, s.b.x) &&
           std::max(s.a.y, s.b.y) >= std::min(t.a.y, t.b.y) &&
           std::max(t.a.y, t.b.y) >= std::min(s.a.y, s.b.y);
}

// floor(n / d) for d > 0.
inline i128 floor_div(i128 n, i128 d) {
    i128 q = n / d;
    if ((n % d != 0) && (n < 0)) --q;
    return q;
}

// The crossing point of two properly crossing segments, rounded to the nearest
// grid point (halves up); `exact` tells whether it is a grid point itself.
Pt crossing_point(const DirSeg& s, const DirSeg& t, bool& exact) {
    const i64 dx = i64(s.b.x) - s.a.x, dy = i64(s.b.y) - s.a.y;
    const i64 ex = i64(t.b.x) - t.a.x, ey = i64(t.b.y) - t.a.y;
    i128 d = i128(dx) * ey - i128(dy) * ex;
    i128 n = i128(i64(t.a.x) - s.a.x) * ey - i128(i64(t.a.y) - s.a.y) * ex;
    if (d < 0) d = -d, n = -n;
    // point = a + (n / d) * (dx, dy)
    const i128 nx = i128(s.a.x) * d + n * dx, ny = i128(s.a.y) * d + n * dy;
    exact = (nx % d == 0) && (ny % d == 0);
    return {std::int32_t(floor_div(2 * nx + d, 2 * d)), std::int32_t(floor_div(2 * ny + d, 2 * d))};
}

inline bool proper_cross(const DirSeg& s, const DirSeg& t) {
    const int o1 = sign(orient(s.a, s.b, t.a)), o2 = sign(orient(s.a, s.b, t.b));
    if (o1 * o2 >= 0) return false;
    const int o3 = sign(orient(t.a, t.b, s.a)), o4 = sign(orient(t.a, t.b, s.b));
    return o3 * o4 < 0;
}

// p strictly inside segment s (exactly on it, not an endpoint).
inline bool on_interior(const DirSeg& s, Pt p) {
    if (p == s.a || p == s.b || orient(s.a, s.b, p) != 0) return false;
    return std::min(s.a.x, s.b.x) <= p.x && p.x <= std::max(s.a.x, s.b.x) &&
           std::min(s.a.y, s.b.y) <= p.y && p.y <= std::max(s.a.y, s.b.y);
}

// Segment s meets the hot pixel of p: the unit square centred on p without
// its top and right sides, so that every point of the plane lies in exactly
// one pixel (the JTS / GEOS convention, which makes adjacent pixels never both
// claim a segment through their shared corner).  Exact, in doubled coordinates.
inline bool touches_pixel(const DirSeg& s, Pt p) {
    i64 ax = 2 * i64(s.a.x), ay = 2 * i64(s.a.y), bx = 2 * i64(s.b.x), by = 2 * i64(s.b.y);
    if (ax > bx) std::swap(ax, bx), std::swap(ay, by);  // left to right
    const i64 lo_x = 2 * i64(p.x) - 1, hi_x = 2 * i64(p.x) + 1;
    const i64 lo_y = 2 * i64(p.y) - 1, hi_y = 2 * i64(p.y) + 1;
    if (ax >= hi_x || bx < lo_x || std::min(ay, by) >= hi_y || std::max(ay, by) < lo_y) return false;
    if (ax == bx || ay == by) return true;  // axis-parallel: inside, or on the left / bottom side
    auto side = [&](i64 cx, i64 cy) {
        const i128 o = i128(bx - ax) * (cy - ay) - i128(by - ay) * (cx - ax);
        return (o > 0) - (o < 0);
    };
    const bool up = ay < by;
    // Through a corner: only the lower-left one belongs to the pixel; through the
    // upper-left or lower-right one the segment enters the pixel only when it
    // runs downwards, through the upper-right one only when it runs upwards.
    const int ul = side(lo_x, hi_y);
    if (ul == 0) return !up;
    const int ur = side(hi_x, hi_y);
    if (ur == 0) return up;
    if (ul != ur) return true;  // crosses the top side
    const int ll = side(lo_x, lo_y);
    if (ll == 0 || ll != ul) return true;  // the lower-left corner, or the left side
    const int lr = side(hi_x, lo_y);
    if (lr == 0) return !up;
    return ll != lr || lr != ur;  // the bottom or the right side
}

// A point's 64-bit key in lexicographic (x, y) order.
inline u64 lex_key(Pt p) {
    return (u64(std::uint32_t(p.x) ^ 0x80000000u) << 32) | (std::uint32_t(p.y) ^ 0x80000000u);
}

// A candidate point: `fresh` when it is a crossing found in this pass.
struct Cand {
    Pt p;
    bool fresh;
};

// Distinct candidates in lexicographic order, fresh when any copy is.
std::vector<Cand> unique_candidates(std::vector<Cand> c) {
    radix_sort(c, [](const Cand& x) { return lex_key(x.p); });
    std::size_t n = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
        if (n > 0 && c[n - 1].p == c[i].p) c[n - 1].fresh |= c[i].fresh;
        else c[n++] = c[i];
    }
    c.resize(n);
    return c;
}

struct Pass {
    std::vector<DirSeg> out;
    std::vector<char> split;  // per output segment: a fragment of a segment split in this pass
    bool changed = false;     // some segment was split
    bool moved = false;       // some segment was routed through a point not on it
    bool snapped = false;     // this pass snap-rounded
    bool off_grid = false;    // a crossing off the grid was found where snapping was not allowed
};

// One pass over segs: their crossings, then every segment split at the points
// (snap rounding: the hot pixels it touches; else the points exactly inside it).
// The first pass decides: exact when every crossing is a grid point (and
// `force_snap` is off), else snap rounding, on the same crossings.
//
// `clean` (optional) marks segments the previous pass left whole: they cross no
// other clean segment and no point of the previous pass lies on them, so only
// pairs with a dirty segment are tested, and clean segments only against this
// pass's crossings.  Only the cells of dirty segments are bucketed then.
Pass node_pass(const std::vector<DirSeg>& segs, bool may_snap, bool force_snap,
               const std::vector<char>* clean) {
    const Buckets B(segs);
    auto is_clean = [&](std::size_t i) { return clean != nullptr && (*clean)[i]; };
    std::vector<std::pair<u64, std::int32_t>> sc;
    std::vector<u64> dirty_cells;
    if (clean != nullptr) {
        for (std::size_t i = 0; i < segs.size(); ++i)
            if (!is_clean(i)) B.segment_cells(segs[i].a, segs[i].b, [&](u64 k) { dirty_cells.push_back(k); });
        radix_sort(dirty_cells, [](u64 k) { return k; });
        dirty_cells.erase(std::unique(dirty_cells.begin(), dirty_cells.end()), dirty_cells.end());
    }
    auto wanted = [&](u64 k) {
        return clean == nullptr || std::binary_search(dirty_cells.begin(), dirty_cells.end(), k);
    };
    sc.reserve(clean == nullptr ? segs.size() * 3 : 64);
    for (std::size_t i = 0; i < segs.size(); ++i)
        B.segment_cells(segs[i].a, segs[i].b, [&](u64 k) {
            if (!is_clean(i) || wanted(k)) sc.emplace_back(k, std::int32_t(i));
        });
    radix_sort(sc, [](const std::pair<u64, std::int32_t>& x) { return x.first; });

    // Candidate points: the endpoints of the bucketed segments (once each), and the crossings
    // (each cell's pairs; a pair seen in several cells repeats).
    std::vector<char> bucketed(clean == nullptr ? 0 : segs.size(), 0);
    for (const auto& [k, i] : sc)
        if (clean != nullptr) bucketed[std::size_t(i)] = 1;
    std::vector<Cand> pts;
    pts.reserve(2 * segs.size());
    for (std::size_t i = 0; i < segs.size(); ++i)
        if (clean == nullptr || bucketed[i])
            pts.push_back({segs[i].a, false}), pts.push_back({segs[i].b, false});
    bool non_grid = false;
    for (std::size_t lo = 0; lo < sc.size();) {
        std::size_t hi = lo;
        while (hi < sc.size() && sc[hi].first == sc[lo].first) ++hi;
        for (std::size_t i = lo; i < hi; ++i)
            for (std::size_t j = i + 1; j < hi; ++j) {
                if (is_clean(std::size_t(sc[i].second)) && is_clean(std::size_t(sc[j].second))) continue;
                const DirSeg &s = segs[sc[i].second], &t = segs[sc[j].second];
                if (!box_overlap(s, t) || !proper_cross(s, t)) continue;
                bool exact = false;
                pts.push_back({crossing_point(s, t, exact), true});
                non_grid |= !exact;
            }
        lo = hi;
    }
    Pass r;
    r.snapped = force_snap || (non_grid && may_snap);
    r.off_grid = non_grid && !r.snapped;
    if (r.off_grid) return r;  // the caller snap-rounds every segment
    const bool snap = r.snapped;
    pts = unique_candidates(std::move(pts));

    std::vector<std::pair<u64, std::int32_t>> pc;
    pc.reserve(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const u64 k = B.point_key(pts[i].p);
        if (wanted(k)) pc.emplace_back(k, std::int32_t(i));
    }
    radix_sort(pc, [](const std::pair<u64, std::int32_t>& x) { return x.first; });

    // Hits: (segment, point) with the point inside / its pixel touched.
    std::vector<u64> hits;
    std::size_t p0 = 0;
    for (std::size_t lo = 0; lo < sc.size();) {
        std::size_t hi = lo;
        while (hi < sc.size() && sc[hi].first == sc[lo].first) ++hi;
        const u64 k = sc[lo].first;
        while (p0 < pc.size() && pc[p0].first < k) ++p0;
        std::size_t p1 = p0;
        while (p1 < pc.size() && pc[p1].first == k) ++p1;
        for (std::size_t i = lo; i < hi; ++i) {
            const DirSeg& s = segs[sc[i].second];
            const bool only_fresh = is_clean(std::size_t(sc[i].second));
            for (std::size_t j = p0; j < p1; ++j) {
                const Cand& c = pts[pc[j].second];
                if ((only_fresh && !c.fresh) || c.p == s.a || c.p == s.b) continue;
                if (snap ? touches_pixel(s, c.p) : on_interior(s, c.p))
                    hits.push_back((u64(std::uint32_t(sc[i].second)) << 32) | std::uint32_t(pc[j].second));
            }
        }
        lo = hi;
    }
    std::vector<std::pair<u64, std::int32_t>>().swap(sc);
    radix_sort(hits, [](u64 h) { return h; });
    hits.erase(std::unique(hits.begin(), hits.end()), hits.end());
    auto hit_seg = [&](std::size_t j) { return std::int32_t(hits[j] >> 32); };

    r.out.reserve(segs.size() + hits.size());
    r.split.reserve(segs.size() + hits.size());
    std::vector<Pt> route;
    std::size_t h = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) {
        const DirSeg& s = segs[i];
        std::size_t h1 = h;
        while (h1 < hits.size() && hit_seg(h1) == std::int32_t(i)) ++h1;
        if (h1 == h) {
            r.out.push_back(s);
            r.split.push_back(0);
            continue;
        }
        r.changed = true;
        const i64 dx = i64(s.b.x) - s.a.x, dy = i64(s.b.y) - s.a.y;
        auto along = [&](Pt p) { return i128(i64(p.x) - s.a.x) * dx + i128(i64(p.y) - s.a.y) * dy; };
        route.clear();
        bool moved = s.moved;
        for (std::size_t j = h; j < h1; ++j) {
            const Pt p = pts[std::uint32_t(hits[j])].p;
            route.push_back(p);
            moved |= orient(s.a, s.b, p) != 0;
        }
        r.moved |= moved;
        std::sort(route.begin(), route.end(), [&](Pt p, Pt q) {
            const i128 u = along(p), v = along(q);
            return u < v || (u == v && lex_less(p, q));
        });
        Pt prev = s.a;
        for (const Pt p : route) {
            if (!(p == prev)) r.out.push_back({prev, p, s.feature, moved}), r.split.push_back(1);
            prev = p;
        }
        if (!(prev == s.b)) r.out.push_back({prev, s.b, s.feature, moved}), r.split.push_back(1);
        h = h1;
    }
    return r;
}

// The copies of one segment (the border two neighbours share, a ring entered both ways
// round) node alike: each distinct segment is noded once, from its lower endpoint, its
// `feature` the index of its group of copies.  Per group, the copies' features and
// directions (+1: from the lower endpoint).
struct Copies {
    std::vector<std::int64_t> off{0};
    std::vector<std::int32_t> feature, w;
};

std::vector<DirSeg> distinct_segments(const std::vector<DirSeg>& segs, Copies& C) {
    struct Key {
        u64 lo, hi;
        std::uint32_t i;
    };
    std::vector<Key> keys(segs.size());
    for (std::size_t i = 0; i < segs.size(); ++i) {
        const u64 a = lex_key(segs[i].a), b = lex_key(segs[i].b);
        keys[i] = {std::min(a, b), std::max(a, b), std::uint32_t(i)};
    }
    radix_sort(keys, [](const Key& k) { return k.hi; });
    radix_sort(keys, [](const Key& k) { return k.lo; });
    std::vector<DirSeg> out;
    out.reserve(segs.size());
    C.feature.reserve(segs.size()), C.w.reserve(segs.size());
    for (std::size_t k = 0; k < keys.size(); ++k) {
        const DirSeg& s = segs[keys[k].i];
        const bool up = lex_less(s.a, s.b);
        if (k == 0 || keys[k].lo != keys[k - 1].lo || keys[k].hi != keys[k - 1].hi) {
            if (k > 0) C.off.push_back(std::int64_t(C.feature.size()));
            out.push_back(up ? DirSeg{s.a, s.b, std::int32_t(out.size())}
                             : DirSeg{s.b, s.a, std::int32_t(out.size())});
        }
        C.feature.push_back(s.feature), C.w.push_back(up ? 1 : -1);
    }
    if (!keys.empty()) C.off.push_back(std::int64_t(C.feature.size()));
    return out;
}

}  // namespace

Noded node_segments(std::vector<DirSeg> segs, bool snap) {
    Noded N;
    segs.erase(std::remove_if(segs.begin(), segs.end(), [](const DirSeg& s) { return s.a == s.b; }),
               segs.end());
    Copies copies;
    segs = distinct_segments(segs, copies);
    // The first pass nodes exactly, or snap-rounds (one pass, as Hobby's) when a
    // crossing is off the grid.  Then exact splitting of the fragments at any
    // point on them (hot pixel centres they pass through), testing only what the
    // previous pass changed; should a fragment still cross another off the grid
    // (never seen), the fragments are snap rounded again, all of them.
    // Exact splitting needs one pass (every crossing and every point on a segment
    // is a grid point the pass splits at).
    Pass p = node_pass(segs, true, snap, nullptr);
    N.snapped = p.snapped;
    for (int rounds = 0; N.snapped && p.changed; ++rounds) {
        if (rounds == 32) throw std::runtime_error("snap rounding did not settle in 32 rounds");
        segs = std::move(p.out);
        std::vector<char> clean(p.split.size());
        for (std::size_t i = 0; i < clean.size(); ++i) clean[i] = !p.split[i];
        p = node_pass(segs, false, false, &clean);
        if (p.off_grid) p = node_pass(segs, true, true, nullptr);
    }
    segs = std::move(p.out);

    // Distinct points and edges; the winding delta of each feature per edge.
    const std::size_t S = segs.size();
    std::vector<std::pair<u64, std::uint32_t>> ends(2 * S);
    for (std::size_t i = 0; i < S; ++i)
        ends[2 * i] = {lex_key(segs[i].a), std::uint32_t(2 * i)},
        ends[2 * i + 1] = {lex_key(segs[i].b), std::uint32_t(2 * i + 1)};
    radix_sort(ends, [](const std::pair<u64, std::uint32_t>& e) { return e.first; });
    std::vector<std::int32_t> end_id(2 * S);
    for (std::size_t k = 0; k < ends.size(); ++k) {
        if (k == 0 || ends[k].first != ends[k - 1].first) {
            const std::uint32_t e = ends[k].second;
            N.points.push_back(e & 1 ? segs[e / 2].b : segs[e / 2].a);
        }
        end_id[ends[k].second] = std::int32_t(N.points.size() - 1);
    }
    std::vector<std::pair<u64, std::uint32_t>>().swap(ends);
    struct Run {
        std::int32_t a, b, feature, w;
        bool moved;
    };
    std::vector<Run> runs;
    runs.reserve(S);
    for (std::size_t i = 0; i < S; ++i) {
        const std::int32_t ia = end_id[2 * i], ib = end_id[2 * i + 1];
        const DirSeg& s = segs[i];
        const std::int32_t d = ia < ib ? 1 : -1;
        for (std::int64_t c = copies.off[s.feature]; c < copies.off[s.feature + 1]; ++c)
            runs.push_back({std::min(ia, ib), std::max(ia, ib), copies.feature[c], d * copies.w[c],
                            s.moved});
    }
    std::vector<DirSeg>().swap(segs);
    std::vector<std::int32_t>().swap(end_id);
    // By (a, b, feature): feature first, then (a, b), both stable.
    radix_sort(runs, [](const Run& u) { return u64(std::uint32_t(u.feature) ^ 0x80000000u); });
    radix_sort(runs, [](const Run& u) { return (u64(std::uint32_t(u.a)) << 32) | std::uint32_t(u.b); });
    N.edge_off.push_back(0);
    for (std::size_t i = 0; i < runs.size();) {
        std::size_t j = i;
        N.edges.push_back(runs[i].a);
        N.edges.push_back(runs[i].b);
        bool moved = false;
        while (j < runs.size() && runs[j].a == runs[i].a && runs[j].b == runs[i].b) {
            std::size_t k = j;
            std::int32_t w = 0;
            while (k < runs.size() && runs[k].a == runs[j].a && runs[k].b == runs[j].b &&
                   runs[k].feature == runs[j].feature)
                moved |= runs[k].moved, w += runs[k++].w;
            if (w != 0) N.delta_feature.push_back(runs[j].feature), N.delta_w.push_back(w);
            j = k;
        }
        N.edge_off.push_back(std::int64_t(N.delta_w.size()));
        N.moved.push_back(moved);
        i = j;
    }
    return N;
}

}  // namespace pmcdt
