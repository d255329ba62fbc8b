// The PSLG validator: indices, duplicates, crossings, overlaps and points on
// segments, found on a bucket grid and decided by exact orientation tests.
#include "pslg.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "bucket_grid.hpp"
#include "csr.hpp"
#include "delaunay.hpp"

namespace pmcdt {

void check_index_pairs(i32 n, const std::vector<i32>& pairs, const std::string& what) {
    if (pairs.size() % 2) throw std::invalid_argument(what + "s: odd number of point indices");
    const i32 S = i32(pairs.size() / 2);
    auto named = [&](i32 s) {
        return what + " " + std::to_string(s) + " (joining points " + std::to_string(pairs[2 * s]) +
               " and " + std::to_string(pairs[2 * s + 1]) + ")";
    };
    for (i32 s = 0; s < S; ++s)
        for (int k = 0; k < 2; ++k)
            if (pairs[2 * s + k] < 0 || pairs[2 * s + k] >= n)
                throw std::invalid_argument(named(s) + ": point index " +
                                            std::to_string(pairs[2 * s + k]) + " outside [0, " +
                                            std::to_string(n) + ")");
    for (i32 s = 0; s < S; ++s)
        if (pairs[2 * s] == pairs[2 * s + 1])
            throw std::invalid_argument(named(s) + " has zero length");
    std::vector<std::pair<u64, i32>> keys(S);
    for (i32 s = 0; s < S; ++s) keys[s] = {edge_key(pairs[2 * s], pairs[2 * s + 1]), s};
    std::sort(keys.begin(), keys.end());
    for (i32 i = 1; i < S; ++i)
        if (keys[i].first == keys[i - 1].first) {
            const i32 s = keys[i].second, a = std::min(pairs[2 * s], pairs[2 * s + 1]);
            throw std::invalid_argument(
                what + "s " + std::to_string(keys[i - 1].second) + " and " + std::to_string(s) +
                " are duplicates: both join points " + std::to_string(a) + " and " +
                std::to_string(pairs[2 * s] + pairs[2 * s + 1] - a));
        }
}

void check_crossings(const std::vector<Pt>& P, const std::vector<i32>& seg,
                     const std::vector<i32>& which, const std::vector<char>* safe) {
    if (which.size() < 2) return;
    BucketGrid g;
    std::vector<Pt> ends;
    for (const i32 s : which) {
        ends.push_back(P[seg[2 * s]]);
        ends.push_back(P[seg[2 * s + 1]]);
    }
    g.init(ends, ends.size());
    const Csr<i32> cells = strip_index(g, 0.5, [&](auto&& add) {
        for (const i32 s : which) add(P[seg[2 * s]], P[seg[2 * s + 1]], s);
    });
    auto is_safe = [&](i32 s) { return safe && (*safe)[s]; };
    for_each_pair_in_cells(cells, [&](i32 s, i32 t) {
        if (is_safe(s) && is_safe(t)) return;
        i32 a = seg[2 * s], b = seg[2 * s + 1], c = seg[2 * t], d = seg[2 * t + 1];
        int kind = 0;
        if (a == c || a == d || b == c || b == d) {
            // Common endpoint: overlapping when the other ends go the same way.
            if (b == c || b == d) std::swap(a, b);
            if (d == a) std::swap(c, d);
            if (orient(P[a], P[b], P[d]) == 0 &&
                (i64(P[b].x) - P[a].x) * (i64(P[d].x) - P[a].x) +
                        (i64(P[b].y) - P[a].y) * (i64(P[d].y) - P[a].y) >
                    0)
                kind = 2;
        } else {
            kind = segment_conflict(P[a], P[b], P[c], P[d]);
        }
        if (kind)
            throw std::invalid_argument("segments " + std::to_string(std::min(s, t)) + " and " +
                                        std::to_string(std::max(s, t)) +
                                        (kind == 1 ? " cross" : " overlap") +
                                        " (use node_segments to node them)");
    });
}

namespace {

// Distinct points (unless `safe` is given: the triangulation has checked
// them), no crossing or overlapping segments, no point on a segment.
void check_geometry(const std::vector<Pt>& P, const std::vector<i32>& seg,
                    const std::vector<char>* safe) {
    const i32 n = i32(P.size()), S = i32(seg.size() / 2);
    if (!safe) check_distinct(P);
    if (S == 0) return;
    BucketGrid g;
    g.init(P, std::size_t(n) + S);
    // Points per cell.
    const Csr<i32> cells(g.size(), [&](auto&& add) {
        for (i32 i = 0; i < n; ++i) add(g.cell(P[i]), i);
    });
    auto is_safe = [&](i32 s) { return safe && (*safe)[s]; };
    // A segment that is an edge of a triangulation of the points has no point
    // on its interior and crosses no other such edge: only the others are checked.
    for (i32 s = 0; s < S; ++s) {
        if (is_safe(s)) continue;
        const i32 a = seg[2 * s], b = seg[2 * s + 1];
        g.visit_strip(P[a], P[b], 0.5, [&](std::size_t c) {
            for (i32 j = cells.begin(c); j < cells.end(c); ++j) {
                const i32 i = cells.items[j];
                if (i != a && i != b && on_interior(P[a], P[b], P[i]))
                    throw std::invalid_argument("point " + std::to_string(i) + " " + pt_str(P[i]) +
                                                " lies on the interior of segment " +
                                                std::to_string(s) + " (points " + std::to_string(a) +
                                                " and " + std::to_string(b) + ")");
            }
        });
    }
    std::vector<i32> all(S);
    for (i32 s = 0; s < S; ++s) all[s] = s;
    check_crossings(P, seg, all, safe);
}

}  // namespace

void validate_pslg(const std::vector<Pt>& P, const std::vector<i32>& seg,
                   const std::vector<char>* safe) {
    check_index_pairs(i32(P.size()), seg, "segment");
    check_geometry(P, seg, safe);
}

}  // namespace pmcdt
