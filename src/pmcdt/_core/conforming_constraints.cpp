// The constraint fall-back of the conforming triangulation: segments kept as
// explicit constraints, and the chains that cross them made constraints too.
#include <algorithm>
#include <unordered_set>

#include "bucket_grid.hpp"
#include "conforming_detail.hpp"
#include "constrained.hpp"
#include "pslg.hpp"
#include "topology.hpp"

namespace pmcdt {

// The chain pieces of the constrained segments.
std::vector<i32> constraint_edges(const ConformingResult& r, const std::vector<char>& cons) {
    std::vector<i32> e;
    for (i32 s = 0; s + 1 < i32(r.chain_offsets.size()); ++s)
        if (cons[s])
            for (i32 i = r.chain_offsets[s]; i + 1 < r.chain_offsets[s + 1]; ++i) {
                e.push_back(r.chain_nodes[i]);
                e.push_back(r.chain_nodes[i + 1]);
            }
    return e;
}

namespace {

// The result without the Steiner points of the segments marked in `drop`.
ConformingResult drop_steiner(const ConformingResult& r, const std::vector<i32>& seg, i32 n_input,
                              const std::vector<char>& drop) {
    const i32 S = i32(seg.size() / 2), n = i32(r.points.size());
    std::vector<i32> id(n, -1);
    ConformingResult q;
    q.inserted = r.inserted;
    q.constrained = r.constrained;
    for (i32 i = 0; i < n; ++i) {
        if (i >= n_input && drop[r.steiner_segment[i - n_input]]) continue;
        id[i] = i32(q.points.size());
        q.points.push_back(r.points[i]);
        if (i >= n_input) q.steiner_segment.push_back(r.steiner_segment[i - n_input]);
    }
    q.chain_offsets.push_back(0);
    for (i32 s = 0; s < S; ++s) {
        for (i32 i = r.chain_offsets[s]; i < r.chain_offsets[s + 1]; ++i)
            if (id[r.chain_nodes[i]] >= 0) q.chain_nodes.push_back(id[r.chain_nodes[i]]);
        q.chain_offsets.push_back(i32(q.chain_nodes.size()));
    }
    return q;
}

}  // namespace

// With constrained segments, the triangles are the canonical constrained
// Delaunay triangulation of all points with those segments.  Every chain
// edge of a conformed segment is a Delaunay edge, hence an edge of that
// triangulation unless it crosses a constraint; a segment whose chain does
// becomes a constraint too (its Steiner points are dropped: deleting points
// keeps the other chains Delaunay), until all chains are edges.
void apply_constraints(ConformingResult& r, const std::vector<i32>& seg, i32 n_input) {
    const i32 S = i32(seg.size() / 2);
    std::vector<char> cons(S, 0);
    for (const i32 s : r.constrained) cons[s] = 1;
    if (r.steiner_segment.empty()) {
        // No Steiner point (a budget of 0, the compact profile's default): every chain is
        // its own segment, which crosses no constraint (the input's segments do not cross),
        // and the constrained triangulation keeps every Delaunay edge that crosses no
        // constraint: no propagation, no chain can fail (check_chain_edges still checks).
        r.triangles = normalized_triangles(constrained_mesh(r.points, constraint_edges(r, cons)).tri);
        r.constrained.clear();
        for (i32 s = 0; s < S; ++s)
            if (cons[s]) r.constrained.push_back(s);
        return;
    }
    {
        // Propagate first, without triangulating: a chain edge that crosses a
        // constraint makes its segment a constraint, whose straight segment
        // may cross further chains.  Chain edges per cell, CSR.
        const std::vector<Pt>& P = r.points;
        BucketGrid g;
        g.init(P, P.size());
        std::vector<i32> owner(r.chain_nodes.size(), -1);
        for (i32 s = 0; s < S; ++s)
            for (i32 i = r.chain_offsets[s]; i + 1 < r.chain_offsets[s + 1]; ++i) owner[i] = s;
        auto each_piece = [&](auto&& f) {
            for (i32 i = 0; i + 1 < i32(r.chain_nodes.size()); ++i)
                if (owner[i] >= 0 && !cons[owner[i]]) f(i);
        };
        const Csr<i32> cells = strip_index(g, 0.5, [&](auto&& add) {
            each_piece([&](i32 i) { add(P[r.chain_nodes[i]], P[r.chain_nodes[i + 1]], i); });
        });
        std::vector<i32> queue(r.constrained.begin(), r.constrained.end());
        while (!queue.empty()) {
            const i32 t = queue.back();
            queue.pop_back();
            const Pt A = P[seg[2 * t]], B = P[seg[2 * t + 1]];
            g.visit_strip(A, B, 0.5, [&](std::size_t c) {
                for (i32 j = cells.begin(c); j < cells.end(c); ++j) {
                    const i32 i = cells.items[j], s = owner[i];
                    if (cons[s]) continue;
                    const Pt X = P[r.chain_nodes[i]], Y = P[r.chain_nodes[i + 1]];
                    if (sign(orient(A, B, X)) * sign(orient(A, B, Y)) < 0 &&
                        sign(orient(X, Y, A)) * sign(orient(X, Y, B)) < 0) {
                        cons[s] = 1;
                        queue.push_back(s);
                    }
                }
            });
        }
        // Drop the Steiner points of the segments made constraints here.
        bool dropped = false;
        for (i32 k = 0; k < i32(r.steiner_segment.size()) && !dropped; ++k)
            dropped = cons[r.steiner_segment[k]];
        if (dropped) r = drop_steiner(r, seg, n_input, cons);
    }
    for (;;) {
        const Mesh cm = constrained_mesh(r.points, constraint_edges(r, cons));
        std::vector<i32> tri = normalized_triangles(cm.tri);
        std::unordered_set<u64> edges;
        edges.reserve(tri.size());
        for (std::size_t e = 0; e < tri.size(); ++e)
            edges.insert(edge_key(tri[e], tri[e % 3 == 2 ? e - 2 : e + 1]));
        std::vector<char> fail(S, 0);
        bool any = false;
        for (i32 s = 0; s < S; ++s) {
            if (cons[s]) continue;
            for (i32 i = r.chain_offsets[s]; i + 1 < r.chain_offsets[s + 1]; ++i)
                if (!edges.count(edge_key(r.chain_nodes[i], r.chain_nodes[i + 1]))) {
                    fail[s] = 1;
                    any = true;
                    break;
                }
        }
        if (!any) {
            r.triangles = std::move(tri);
            r.constrained.clear();
            for (i32 s = 0; s < S; ++s)
                if (cons[s]) r.constrained.push_back(s);
            return;
        }
        for (i32 s = 0; s < S; ++s)
            if (fail[s]) cons[s] = 1;
        r = drop_steiner(r, seg, n_input, cons);
    }
}

}  // namespace pmcdt
