// The conformer's removal pass (conforming_removal.hpp).
#include "conforming_removal.hpp"

namespace pmcdt {

// Deleting p re-triangulates its cavity with the Delaunay triangulation of its
// link vertices and changes nothing else, so uv must cross the cavity (no link
// edge in the way) and, among the link vertices, the apex on each side of uv
// (the one whose circle through u, v holds no other vertex of that side) must
// not lie in the other apex's circle.  The canonical perturbation decides
// ties; the deletion that follows confirms it anyway.
bool removable(const DynamicDelaunay& dt, i32 p, i32 u, i32 v, std::vector<i32>& ring) {
    const std::vector<Pt>& P = dt.P;
    const Mesh& m = dt.m;
    ring.clear();
    const i32 h0 = m.vhe[p];
    i32 h = h0;
    do {
        if (m.opp[h] < 0) return false;  // hull vertex
        ring.push_back(m.tri[next_he(h)]);
        h = m.opp[prev_he(h)];
        if (h < 0) return false;
    } while (h != h0);
    const Pt U = P[u], V = P[v];
    i32 l = -1, r = -1;
    const std::size_t d = ring.size();
    for (std::size_t i = 0; i < d; ++i) {
        const i32 x = ring[i], y = ring[(i + 1) % d];
        if (x != u && x != v) {
            const i64 o = orient(U, V, P[x]);
            if (o == 0) {
                if (on_interior(U, V, P[x])) return false;
            } else if (o > 0) {
                if (l < 0 || incircle_perturbed(U, V, P[l], P[x])) l = x;
            } else {
                if (r < 0 || incircle_perturbed(V, U, P[r], P[x])) r = x;
            }
        }
        if (x == u || x == v || y == u || y == v) continue;
        // Link edge x-y must not cross uv.
        const i64 o1 = orient(U, V, P[x]), o2 = orient(U, V, P[y]);
        const i64 o3 = orient(P[x], P[y], U), o4 = orient(P[x], P[y], V);
        if (sign(o1) * sign(o2) <= 0 && sign(o3) * sign(o4) <= 0) return false;
    }
    if (l < 0 || r < 0) return false;
    return !incircle_perturbed(U, V, P[l], P[r]);
}

// removable(p) depends only on the star of p (and its chain neighbours, which
// are in it); a deletion changes the stars of the deleted point's link vertices
// only.  So a point that failed that test is not tested again until a
// neighbour goes: the same answers, once.
void removal_pass(DynamicDelaunay& dt, Chains& c, PieceIndex& index) {
    const i32 K = i32(c.nxt.size()), N = c.N;
    std::vector<char> settled(K, 0);
    std::vector<i32> ring;
    for (int pass = 0; pass < 3; ++pass) {
        i32 removed = 0;
        for (i32 k = 0; k < K; ++k) {
            if (!c.alive[k] || settled[k]) continue;
            const i32 p = N + k, s = c.sseg[k], u = c.prv[k], v = c.nxt[k];
            if (!removable(dt, p, u, v, ring)) {
                settled[k] = 1;
                continue;
            }
            if (!index.quad_empty(s, u, v, p)) continue;
            if (!dt.remove(p)) continue;
            if (!dt.has_edge(u, v)) {
                // Put it back: the canonical triangulation is unique, so this
                // restores exactly the triangles before the deletion.
                dt.insert(p, dt.locate(dt.P[p], dt.m.vhe[u]), [](i32, i32) {});
                continue;
            }
            c.alive[k] = 0;
            ++removed;
            for (const i32 x : ring)
                if (x >= N) settled[x - N] = 0;
            c.join(s, u, v);
            index.remove_vertex(p);
            index.register_piece(s, u, v);
        }
        if (removed == 0) break;
    }
}

}  // namespace pmcdt
