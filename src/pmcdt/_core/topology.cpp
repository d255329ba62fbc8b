// Sorted edges, the canonical triangle order and region labelling.
#include "topology.hpp"

#include <algorithm>
#include <array>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "csr.hpp"

namespace pmcdt {

namespace {

// Sorts edges (a, b), a < b, by (a, b): counting sort on a, then each bucket
// (the few neighbours of one vertex) sorted on b.  Duplicates are dropped.
std::vector<i32> bucket_sort_edges(const std::vector<i32>& lo, const std::vector<i32>& hi, i32 n) {
    const std::size_t m = lo.size();
    Csr<i32> by_lo(std::size_t(n), [&](auto&& add) {
        for (std::size_t e = 0; e < m; ++e) add(std::size_t(lo[e]), hi[e]);
    });
    const std::vector<i32>& start = by_lo.start;
    std::vector<i32>& to = by_lo.items;
    std::vector<i32> out;
    out.reserve(2 * m);
    for (i32 v = 0; v < n; ++v) {
        auto b = to.begin() + start[v], end = to.begin() + start[v + 1];
        std::sort(b, end);
        for (auto it = b; it != end; ++it) {
            if (it != b && *it == *(it - 1)) continue;
            out.push_back(v);
            out.push_back(*it);
        }
    }
    return out;
}

}  // namespace

std::vector<i32> sorted_edges(const i32* tri, std::size_t n_triangles, i32 n) {
    // Interior edges appear twice among the half-edges; the sort drops the copy.
    const std::size_t m = 3 * n_triangles;
    std::vector<i32> lo(m), hi(m);
    for (std::size_t e = 0; e < m; ++e) {
        const i32 a = tri[e], b = tri[e % 3 == 2 ? e - 2 : e + 1];
        lo[e] = std::min(a, b);
        hi[e] = std::max(a, b);
    }
    return bucket_sort_edges(lo, hi, n);
}

std::vector<i32> sorted_edges(const Mesh& mesh, i32 n) {
    // One half-edge per edge: the hull ones and, inside, the one with the larger index.
    std::vector<i32> lo, hi;
    lo.reserve(mesh.tri.size() / 2 + 64);
    hi.reserve(mesh.tri.size() / 2 + 64);
    for (i32 e = 0; e < i32(mesh.tri.size()); ++e) {
        if (mesh.opp[e] > e) continue;
        const i32 a = mesh.tri[e], b = mesh.tri[next_he(e)];
        lo.push_back(std::min(a, b));
        hi.push_back(std::max(a, b));
    }
    return bucket_sort_edges(lo, hi, n);
}

// The triangles rotated to start at their smallest index, sorted, each with its input
// index: a counting sort on that smallest index, then each bucket (the few triangles a
// vertex leads) sorted on the rest.  Two counter-clockwise triangles of one
// triangulation never share a directed edge, so (first, second) is a total order; for a
// set that is not a triangulation the third index breaks ties.
std::vector<CanonicalRow> canonical_rows(const std::vector<i32>& tri) {
    const std::size_t m = tri.size() / 3;
    i32 n = 0;
    for (const i32 v : tri) n = std::max(n, v + 1);
    Csr<CanonicalRow> by_lead(std::size_t(n), [&](auto&& add) {
        for (std::size_t t = 0; t < m; ++t) {
            const i32* v = tri.data() + 3 * t;
            const int r = smallest_first(v);
            add(std::size_t(v[r]), CanonicalRow{v[r], v[(r + 1) % 3], v[(r + 2) % 3], i32(t)});
        }
    });
    auto rest = [](const CanonicalRow& x, const CanonicalRow& y) {
        return std::pair(x.b, x.c) < std::pair(y.b, y.c);
    };
    for (std::size_t v = 0; v < std::size_t(n); ++v)
        if (by_lead.end(v) - by_lead.begin(v) > 1)
            std::sort(by_lead.items.begin() + by_lead.begin(v),
                      by_lead.items.begin() + by_lead.end(v), rest);
    return std::move(by_lead.items);
}

std::vector<i32> canonical_places(const std::vector<i32>& tri) {
    const std::vector<CanonicalRow> rows = canonical_rows(tri);
    std::vector<i32> place(rows.size());
    for (std::size_t k = 0; k < rows.size(); ++k) {
        const std::size_t t = std::size_t(rows[k].t);
        place[t] = i32(3 * k) + smallest_first(tri.data() + 3 * t);
    }
    return place;
}

std::vector<i32> normalized_triangles(const std::vector<i32>& tri, const std::vector<i32>& place) {
    std::vector<i32> out(tri.size());
    for (std::size_t e = 0; e < tri.size(); ++e) out[std::size_t(moved_halfedge(i32(e), place))] = tri[e];
    return out;
}

void normalize_triangles(std::vector<i32>& tri) {
    const std::vector<CanonicalRow> rows = canonical_rows(tri);
    for (std::size_t k = 0; k < rows.size(); ++k) {
        tri[3 * k] = rows[k].a;
        tri[3 * k + 1] = rows[k].b;
        tri[3 * k + 2] = rows[k].c;
    }
}

std::vector<i32> normalized_triangles(const std::vector<i32>& tri) {
    std::vector<i32> out(tri);
    normalize_triangles(out);
    return out;
}

std::vector<i32> normalized_twins(const std::vector<i32>& opp, const std::vector<i32>& place) {
    std::vector<i32> out(opp.size());
    for (std::size_t e = 0; e < opp.size(); ++e)
        out[std::size_t(moved_halfedge(i32(e), place))] =
            opp[e] < 0 ? -1 : moved_halfedge(opp[e], place);
    return out;
}

std::vector<i32> label_regions(const i32* tri, std::size_t n_triangles, const i32* edges,
                               const u8* marked, std::size_t n_edges, i32 n_nodes,
                               i32* n_regions) {
    // Edge index of (a, b): bucket of min(a, b) in the sorted edge list.
    const auto start = edge_offsets(edges, n_edges, std::size_t(n_nodes));
    auto edge_of = [&](i32 a, i32 b) -> i32 {
        const i32 lo = std::min(a, b), hi = std::max(a, b);
        for (std::size_t j = start[lo]; j < start[lo + 1]; ++j)
            if (edges[2 * j + 1] == hi) return i32(j);
        throw std::invalid_argument("triangle edge (" + std::to_string(lo) + ", " +
                                    std::to_string(hi) + ") is not in the edge list");
    };
    // The (at most two) triangles on each edge.
    std::vector<i32> side(2 * n_edges, -1), tedge(3 * n_triangles);
    for (std::size_t t = 0; t < n_triangles; ++t)
        for (int k = 0; k < 3; ++k) {
            const i32 e = edge_of(tri[3 * t + k], tri[3 * t + (k + 1) % 3]);
            tedge[3 * t + k] = e;
            side[2 * e + (side[2 * e] >= 0 ? 1 : 0)] = i32(t);
        }
    // Each triangle's key in the canonical order: rotated to start at its smallest vertex.
    auto key = [&](std::size_t t) {
        const i32* v = tri + 3 * t;
        const int r = smallest_first(v);
        return std::array<i32, 3>{v[r], v[(r + 1) % 3], v[(r + 2) % 3]};
    };
    // Flood fill in index order, keeping each region's least key; then number the regions
    // by it.  That is the numbering of a fill seeded in canonical triangle order (regions
    // are disjoint, so each is first met at its least triangle) without sorting every
    // triangle: there are far fewer regions.
    std::vector<i32> region(n_triangles, -1), stack;
    std::vector<std::array<i32, 3>> least;
    i32 count = 0;
    for (std::size_t seed = 0; seed < n_triangles; ++seed) {
        if (region[seed] >= 0) continue;
        region[seed] = count;
        stack.push_back(i32(seed));
        std::array<i32, 3> lo = key(seed);
        while (!stack.empty()) {
            const i32 t = stack.back();
            stack.pop_back();
            lo = std::min(lo, key(std::size_t(t)));
            for (int k = 0; k < 3; ++k) {
                const i32 e = tedge[3 * t + k];
                if (marked[e]) continue;
                const i32 u = side[2 * e] == t ? side[2 * e + 1] : side[2 * e];
                if (u >= 0 && region[u] < 0) {
                    region[u] = count;
                    stack.push_back(u);
                }
            }
        }
        least.push_back(lo);
        ++count;
    }
    std::vector<i32> by_key(count), rank(count);
    std::iota(by_key.begin(), by_key.end(), 0);
    std::sort(by_key.begin(), by_key.end(), [&](i32 a, i32 b) { return least[a] < least[b]; });
    for (i32 r = 0; r < count; ++r) rank[by_key[r]] = r;
    for (auto& r : region) r = rank[r];
    *n_regions = count;
    return region;
}

}  // namespace pmcdt
