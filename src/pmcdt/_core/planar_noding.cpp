// Noding on the integer grid (see planar_noding.hpp).  Candidate pairs come
// from a uniform bucket grid: every segment is entered in the cells its
// one-unit neighbourhood crosses, every point in its own cell, so any point
// within one unit (Chebyshev) of a segment and any two intersecting segments
// share a cell.  Every decision is an exact integer predicate.
#include "planar_noding.hpp"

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

inline bool lex_lt(Pt a, Pt b) { return lex_less(a, b); }

std::vector<Pt> unique_points(std::vector<Pt> p) {
    std::sort(p.begin(), p.end(), lex_lt);
    p.erase(std::unique(p.begin(), p.end()), p.end());
    return p;
}

struct Pass {
    std::vector<DirSeg> out;
    bool changed = false;  // some segment was split
    bool moved = false;    // some segment was routed through a point not on it
};

// One pass: crossings among segs, then every segment split at the points
// (`snap`: hot pixels it touches; else: points exactly inside it).
Pass node_pass(const std::vector<DirSeg>& segs, bool snap, bool& non_grid_crossing) {
    const Buckets B(segs);
    std::vector<std::pair<u64, std::int32_t>> sc;
    sc.reserve(segs.size() * 3);
    for (std::size_t i = 0; i < segs.size(); ++i)
        B.segment_cells(segs[i].a, segs[i].b,
                        [&](u64 k) { sc.emplace_back(k, std::int32_t(i)); });
    std::sort(sc.begin(), sc.end());

    // Crossings (each cell's pairs; a pair seen in several cells repeats).
    std::vector<Pt> pts;
    pts.reserve(2 * segs.size());
    for (const DirSeg& s : segs) pts.push_back(s.a), pts.push_back(s.b);
    non_grid_crossing = false;
    for (std::size_t lo = 0; lo < sc.size();) {
        std::size_t hi = lo;
        while (hi < sc.size() && sc[hi].first == sc[lo].first) ++hi;
        for (std::size_t i = lo; i < hi; ++i)
            for (std::size_t j = i + 1; j < hi; ++j) {
                const DirSeg &s = segs[sc[i].second], &t = segs[sc[j].second];
                if (!box_overlap(s, t) || !proper_cross(s, t)) continue;
                bool exact = false;
                pts.push_back(crossing_point(s, t, exact));
                non_grid_crossing |= !exact;
            }
        lo = hi;
    }
    Pass r;
    if (non_grid_crossing && !snap) return r;  // the caller switches to snap rounding
    pts = unique_points(std::move(pts));

    std::vector<std::pair<u64, std::int32_t>> pc(pts.size());
    for (std::size_t i = 0; i < pts.size(); ++i) pc[i] = {B.point_key(pts[i]), std::int32_t(i)};
    std::sort(pc.begin(), pc.end());

    // Hits: (segment, point) with the point inside / its pixel touched.
    std::vector<std::pair<std::int32_t, std::int32_t>> hits;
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
            for (std::size_t j = p0; j < p1; ++j) {
                const Pt p = pts[pc[j].second];
                if (p == s.a || p == s.b) continue;
                if (snap ? touches_pixel(s, p) : on_interior(s, p))
                    hits.emplace_back(sc[i].second, pc[j].second);
            }
        }
        lo = hi;
    }
    std::vector<std::pair<u64, std::int32_t>>().swap(sc);
    std::sort(hits.begin(), hits.end());
    hits.erase(std::unique(hits.begin(), hits.end()), hits.end());

    r.out.reserve(segs.size() + hits.size());
    std::vector<Pt> route;
    std::size_t h = 0;
    for (std::size_t i = 0; i < segs.size(); ++i) {
        const DirSeg& s = segs[i];
        std::size_t h1 = h;
        while (h1 < hits.size() && hits[h1].first == std::int32_t(i)) ++h1;
        if (h1 == h) {
            r.out.push_back(s);
            continue;
        }
        r.changed = true;
        const i64 dx = i64(s.b.x) - s.a.x, dy = i64(s.b.y) - s.a.y;
        auto along = [&](Pt p) { return i128(i64(p.x) - s.a.x) * dx + i128(i64(p.y) - s.a.y) * dy; };
        route.clear();
        bool moved = s.moved;
        for (std::size_t j = h; j < h1; ++j) {
            const Pt p = pts[hits[j].second];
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
            if (!(p == prev)) r.out.push_back({prev, p, s.feature, moved});
            prev = p;
        }
        if (!(prev == s.b)) r.out.push_back({prev, s.b, s.feature, moved});
        h = h1;
    }
    return r;
}

}  // namespace

Noded node_segments(std::vector<DirSeg> segs, bool snap) {
    Noded N;
    segs.erase(std::remove_if(segs.begin(), segs.end(), [](const DirSeg& s) { return s.a == s.b; }),
               segs.end());
    bool non_grid = false;
    Pass p = node_pass(segs, false, non_grid);
    if (!non_grid && !snap) {
        segs = std::move(p.out);
    } else {
        // Snap rounding (one pass, as Hobby's), then exact splitting at any
        // hot pixel centre a fragment passes through; should a fragment still
        // cross another, snap rounding again on the fragments.
        N.snapped = true;
        p = node_pass(segs, true, non_grid);
        segs = std::move(p.out);
        for (int rounds = 0;; ++rounds) {
            if (rounds == 32) throw std::runtime_error("snap rounding did not settle in 32 rounds");
            p = node_pass(segs, false, non_grid);
            if (non_grid) p = node_pass(segs, true, non_grid);
            else if (!p.changed) break;
            segs = std::move(p.out);
        }
    }

    // Distinct points and edges; the winding delta of each feature per edge.
    std::vector<Pt> pts;
    pts.reserve(2 * segs.size());
    for (const DirSeg& s : segs) pts.push_back(s.a), pts.push_back(s.b);
    N.points = unique_points(std::move(pts));
    auto index = [&](Pt p) {
        return std::int32_t(std::lower_bound(N.points.begin(), N.points.end(), p, lex_lt) -
                            N.points.begin());
    };
    struct Run {
        std::int32_t a, b, feature, w;
        bool moved;
    };
    std::vector<Run> runs;
    runs.reserve(segs.size());
    for (const DirSeg& s : segs) {
        const std::int32_t ia = index(s.a), ib = index(s.b);
        if (ia < ib) runs.push_back({ia, ib, s.feature, 1, s.moved});
        else runs.push_back({ib, ia, s.feature, -1, s.moved});
    }
    std::vector<DirSeg>().swap(segs);
    std::sort(runs.begin(), runs.end(), [](const Run& u, const Run& v) {
        return std::tie(u.a, u.b, u.feature) < std::tie(v.a, v.b, v.feature);
    });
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
