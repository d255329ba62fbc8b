// Labels of triangles from labelled directed edges (sides.hpp): one pass over the
// half-edges, bucketed by their origin, instead of sorting and searching edge keys.
#include "sides.hpp"

#include <stdexcept>
#include <string>

namespace pmcdt {

namespace {

using i32 = std::int32_t;
using i64 = std::int64_t;

// The half-edges 3 t + k (tri[3 t + k] -> tri[3 t + (k + 1) % 3]) grouped by origin, with
// their destinations alongside (a lookup scans one short contiguous run).
struct Origins {
    std::vector<i32> start, halfedge, to;

    Origins(const i32* tri, std::size_t n_halfedges, i32 n_nodes)
        : start(std::size_t(n_nodes) + 1, 0), halfedge(n_halfedges), to(n_halfedges) {
        for (std::size_t h = 0; h < n_halfedges; ++h) ++start[std::size_t(tri[h]) + 1];
        for (std::size_t v = 0; v < std::size_t(n_nodes); ++v) start[v + 1] += start[v];
        std::vector<i32> fill(start.begin(), start.end() - 1);
        for (std::size_t h = 0; h < n_halfedges; ++h) {
            const std::size_t j = std::size_t(fill[std::size_t(tri[h])]++);
            halfedge[j] = i32(h);
            to[j] = tri[h % 3 == 2 ? h - 2 : h + 1];
        }
    }

    // The half-edge a -> b, or -1.
    i32 find(i64 a, i64 b) const {
        for (i32 j = start[std::size_t(a)]; j < start[std::size_t(a) + 1]; ++j)
            if (to[std::size_t(j)] == b) return halfedge[std::size_t(j)];
        return -1;
    }
};

}  // namespace

std::vector<i64> side_labels(const i32* tri, std::size_t n_triangles, i32 n_nodes,
                             const i64* pairs, const i64* left, const i64* right,
                             std::size_t n_pairs) {
    const std::size_t nh = 3 * n_triangles;
    const Origins by(tri, nh, n_nodes);
    constexpr i64 NONE = -2;
    // The label each pair gives the triangle of a half-edge, and the half-edges no flood crosses.
    std::vector<i64> label(nh, NONE);
    std::vector<std::uint8_t> wall(nh, 0);
    for (std::size_t k = 0; k < n_pairs; ++k) {
        const i64 a = pairs[2 * k], b = pairs[2 * k + 1];
        if (a < 0 || b < 0 || a >= n_nodes || b >= n_nodes)
            throw std::invalid_argument("side_labels: pair " + std::to_string(k) +
                                        " refers to a node that does not exist");
        const i32 fwd = by.find(a, b), bwd = by.find(b, a);
        if (fwd >= 0) label[std::size_t(fwd)] = left[k], wall[std::size_t(fwd)] = 1;
        if (bwd >= 0) label[std::size_t(bwd)] = right[k], wall[std::size_t(bwd)] = 1;
    }
    // Flood fill across the half-edges that are no wall (a wall's twin is one too).
    std::vector<i32> region(n_triangles, -1), stack;
    std::vector<i64> rlabel;
    for (std::size_t seed = 0; seed < n_triangles; ++seed) {
        if (region[seed] >= 0) continue;
        const i32 r = i32(rlabel.size());
        rlabel.push_back(NONE);
        region[seed] = r;
        stack.push_back(i32(seed));
        while (!stack.empty()) {
            const i32 t = stack.back();
            stack.pop_back();
            for (int k = 0; k < 3; ++k) {
                const i32 h = 3 * t + k;
                if (wall[std::size_t(h)]) continue;
                const i32 twin = by.find(tri[h % 3 == 2 ? h - 2 : h + 1], tri[h]);
                if (twin < 0 || wall[std::size_t(twin)]) continue;
                const i32 u = twin / 3;
                if (region[std::size_t(u)] < 0) {
                    region[std::size_t(u)] = r;
                    stack.push_back(u);
                }
            }
        }
    }
    for (std::size_t h = 0; h < nh; ++h) {
        const i64 f = label[h];
        if (f == NONE) continue;
        i64& have = rlabel[std::size_t(region[h / 3])];
        if (have == NONE) {
            have = f;
        } else if (have != f) {
            throw std::invalid_argument(
                "inconsistent planar map: one face is bounded by edges that give it features " +
                std::to_string(have) + " and " + std::to_string(f));
        }
    }
    std::vector<i64> out(n_triangles);
    for (std::size_t t = 0; t < n_triangles; ++t) {
        const i64 f = rlabel[std::size_t(region[t])];
        out[t] = f == NONE ? -1 : f;
    }
    return out;
}

}  // namespace pmcdt
