// The conformer's results (conforming_output.hpp).
#include "conforming_output.hpp"

#include "constrained.hpp"
#include "topology.hpp"

namespace pmcdt {

ConformingResult chains_result(const DynamicDelaunay& dt, const Chains& c,
                               const std::vector<char>& constrained, i64 inserted) {
    ConformingResult r;
    r.inserted = inserted;
    const i32 N = c.N, K = i32(c.nxt.size());
    std::vector<i32> id(std::size_t(N) + K, -1);
    r.points.assign(dt.P.begin(), dt.P.begin() + N);
    for (i32 i = 0; i < N; ++i) id[i] = i;
    for (i32 k = 0; k < K; ++k)
        if (c.alive[k]) {
            id[N + k] = i32(r.points.size());
            r.points.push_back(dt.P[N + k]);
            r.steiner_segment.push_back(c.sseg[k]);
        }
    std::vector<i32> tri;
    tri.reserve(dt.m.tri.size());
    dt.for_each_triangle([&](i32 a, i32 b, i32 d) {
        tri.push_back(id[a]);
        tri.push_back(id[b]);
        tri.push_back(id[d]);
    });
    r.triangles = normalized_triangles(tri);
    r.chain_offsets.reserve(std::size_t(c.S) + 1);
    r.chain_offsets.push_back(0);
    for (i32 s = 0; s < c.S; ++s) {
        r.chain_nodes.push_back(c.first(s));
        c.for_each_piece(s, [&](i32, i32 z) { r.chain_nodes.push_back(id[z]); });
        r.chain_offsets.push_back(i32(r.chain_nodes.size()));
        if (constrained[s]) r.constrained.push_back(s);
    }
    return r;
}

ConformingResult without_steiner(const std::vector<Pt>& P, Mesh m, const std::vector<i32>& seg,
                                 const std::vector<char>& on_mesh) {
    const i32 S = i32(seg.size() / 2);
    ConformingResult r;
    r.points = P;
    r.chain_offsets.resize(std::size_t(S) + 1);
    r.chain_nodes.assign(seg.begin(), seg.end());
    std::vector<i32> C;
    for (i32 s = 0; s < S; ++s) {
        r.chain_offsets[s] = 2 * s;
        if (on_mesh[s]) continue;
        r.constrained.push_back(s);
        C.push_back(seg[2 * s]);
        C.push_back(seg[2 * s + 1]);
    }
    r.chain_offsets[S] = 2 * S;
    if (!C.empty()) constrain_mesh(m, r.points, C);
    r.triangles = normalized_triangles(m.tri);
    return r;
}

}  // namespace pmcdt
