// Checks of a conforming result: the cheap one always run (chains on triangle
// edges), and verify_conforming, every guarantee exactly.
#include <algorithm>
#include <stdexcept>
#include <string>
#include <unordered_set>

#include "bucket_grid.hpp"
#include "conforming_detail.hpp"
#include "constrained.hpp"
#include "delaunay.hpp"
#include "pslg.hpp"
#include "topology.hpp"

namespace pmcdt {

// The cheap half of verify_conforming, always run before a result is
// returned: every pair of consecutive chain nodes is an edge of the output
// triangles.  Linear, and light: the triangles are normalized (each starts at
// its smallest vertex, sorted), so the edges (a, b) and (a, c) of a triangle
// (a, b, c) are found among the triangles starting at a, a contiguous run;
// only the third edges (b, c) are bucketed by their smaller vertex (CSR).
void check_chain_edges(const ConformingResult& r) {
    const i32 n = i32(r.points.size()), S = i32(r.chain_offsets.size()) - 1;
    const std::vector<i32>& T = r.triangles;
    const i32 m = i32(T.size() / 3);
    std::vector<i32> first(std::size_t(n) + 1, 0), start(std::size_t(n) + 1, 0), other(m);
    for (i32 t = 0; t < m; ++t) {
        ++first[T[3 * t] + 1];
        ++start[std::min(T[3 * t + 1], T[3 * t + 2]) + 1];
    }
    for (i32 v = 0; v < n; ++v) {
        first[v + 1] += first[v];
        start[v + 1] += start[v];
    }
    for (i32 t = 0; t < m; ++t) {
        const i32 b = T[3 * t + 1], c = T[3 * t + 2];
        other[start[std::min(b, c)]++] = std::max(b, c);
    }
    // start[v] now ends v's bucket, which begins at start[v - 1].
    auto joined = [&](i32 x, i32 y) {  // x < y
        for (i32 t = first[x]; t < first[x + 1]; ++t)
            if (T[3 * t + 1] == y || T[3 * t + 2] == y) return true;
        for (i32 k = x > 0 ? start[x - 1] : 0; k < start[x]; ++k)
            if (other[k] == y) return true;
        return false;
    };
    for (i32 s = 0; s < S; ++s)
        for (i32 i = r.chain_offsets[s]; i + 1 < r.chain_offsets[s + 1]; ++i) {
            const i32 x = r.chain_nodes[i], y = r.chain_nodes[i + 1];
            if (!joined(std::min(x, y), std::max(x, y)))
                throw std::runtime_error(
                    "conforming: internal error, segment " + std::to_string(s) + ": chain nodes " +
                    std::to_string(x) + " and " + std::to_string(y) +
                    " are not joined by a triangle edge (please report this input)");
        }
}

void verify_conforming(const ConformingResult& r, const std::vector<i32>& seg, i32 n_input) {
    auto fail = [](const std::string& what) {
        throw std::runtime_error("conforming verify: " + what);
    };
    const std::vector<Pt>& P = r.points;
    const i32 n = i32(P.size()), S = i32(seg.size() / 2), K = n - n_input;
    // 0. Shapes and index ranges (the result may come from outside).
    if (K < 0 || i32(r.steiner_segment.size()) != K) fail("steiner_segment has the wrong length");
    for (const i32 v : seg)
        if (v < 0 || v >= n_input) fail("segment index out of range");
    for (const i32 s : r.steiner_segment)
        if (s < 0 || s >= S) fail("steiner_segment out of range");
    for (const i32 v : r.triangles)
        if (v < 0 || v >= n) fail("triangle vertex out of range");
    if (r.triangles.size() % 3) fail("triangles are not triples");
    if (i32(r.chain_offsets.size()) != S + 1 || r.chain_offsets[0] != 0 ||
        r.chain_offsets[S] != i32(r.chain_nodes.size()))
        fail("chain_offsets do not describe chain_nodes");
    for (i32 s = 0; s < S; ++s)
        if (r.chain_offsets[s + 1] < r.chain_offsets[s]) fail("chain_offsets decrease");
    for (const i32 v : r.chain_nodes)
        if (v < 0 || v >= n) fail("chain node out of range");
    // 1. The triangles are the canonical Delaunay triangulation of the points.
    std::vector<char> cons(S, 0);
    for (const i32 s : r.constrained) {
        if (s < 0 || s >= S) fail("constrained segment out of range");
        cons[s] = 1;
    }
    // Compared as sets of counter-clockwise triangles (rotations and order free).
    const std::vector<i32> mine = normalized_triangles(r.triangles);
    if (r.constrained.empty()) {
        const Mesh ref = delaunay_mesh(P);
        if (normalized_triangles(ref.tri) != mine)
            fail("triangles differ from the canonical Delaunay triangulation of the points");
    } else {
        const Mesh ref = constrained_mesh(P, constraint_edges(r, cons));
        if (normalized_triangles(ref.tri) != mine)
            fail("triangles differ from the canonical constrained Delaunay triangulation");
    }
    // 2. Chains: endpoints, every Steiner point on exactly its own chain, strictly
    //    advancing along the segment, within one cell of it, consecutive nodes
    //    joined by a triangle edge.
    std::unordered_set<u64> edges;
    edges.reserve(r.triangles.size());
    for (std::size_t e = 0; e < r.triangles.size(); ++e)
        edges.insert(edge_key(r.triangles[e], r.triangles[e % 3 == 2 ? e - 2 : e + 1]));
    std::vector<char> used(std::max(K, 0), 0);
    if (i32(r.chain_offsets.size()) != S + 1) fail("chain_offsets has the wrong length");
    for (i32 s = 0; s < S; ++s) {
        const i32 lo = r.chain_offsets[s], hi = r.chain_offsets[s + 1];
        const std::string name = "segment " + std::to_string(s);
        if (hi - lo < 2 || r.chain_nodes[lo] != seg[2 * s] || r.chain_nodes[hi - 1] != seg[2 * s + 1])
            fail(name + ": chain does not run from its first to its second endpoint");
        const Pt A = P[seg[2 * s]], B = P[seg[2 * s + 1]];
        const Frame f{A, i64(B.x) - A.x, i64(B.y) - A.y};
        i64 lastD = -1;
        for (i32 i = lo; i < hi; ++i) {
            const i32 x = r.chain_nodes[i];
            if (x < 0 || x >= n) fail(name + ": chain node out of range");
            if (i > lo && i < hi - 1) {
                if (x < n_input) fail(name + ": an input point inside the chain");
                if (used[x - n_input]++) fail(name + ": Steiner point on two chains");
                if (r.steiner_segment[x - n_input] != s) fail(name + ": steiner_segment mismatch");
                const i64 H = f.H(P[x]);
                if (i128(H) * H > i128(f.L2()))
                    fail(name + ": Steiner point " + std::to_string(x) +
                         " farther than one cell from the segment");
            }
            const i64 D = f.D(P[x]);
            if (D <= lastD) fail(name + ": chain does not advance along the segment");
            lastD = D;
            if (i > lo && !edges.count(edge_key(r.chain_nodes[i - 1], x)))
                fail(name + ": chain nodes " + std::to_string(r.chain_nodes[i - 1]) + " and " +
                     std::to_string(x) + " are not joined by a triangle edge");
        }
    }
    for (i32 k = 0; k < K; ++k)
        if (!used[k]) fail("Steiner point " + std::to_string(n_input + k) + " is on no chain");
    // 3. No vertex in the region between a segment and its chain.
    BucketGrid g;
    g.init(P, std::size_t(n));
    std::vector<std::vector<i32>> cells(g.size());
    for (i32 i = 0; i < n; ++i) cells[g.cell(P[i])].push_back(i);
    for (i32 s = 0; s < S; ++s) {
        const Pt A = P[seg[2 * s]], B = P[seg[2 * s + 1]];
        const Frame f{A, i64(B.x) - A.x, i64(B.y) - A.y};
        for (i32 i = r.chain_offsets[s]; i + 1 < r.chain_offsets[s + 1]; ++i) {
            const i32 x = r.chain_nodes[i], y = r.chain_nodes[i + 1];
            g.visit_strip(P[x], P[y], 2.0, [&](std::size_t c) {
                for (const i32 w : cells[c])
                    if (w != x && w != y && in_quad(f, P[x], P[y], P[w]))
                        fail("point " + std::to_string(w) + " " + pt_str(P[w]) +
                             " lies between segment " + std::to_string(s) + " and its chain");
            });
        }
    }
}

}  // namespace pmcdt
