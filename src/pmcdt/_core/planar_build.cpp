// The planar map of noded rings (see planar_build.hpp).  The constrained
// Delaunay triangulation of the noded segments is the face decomposition:
// flood fill across non-constraint edges gives every face, holes included,
// without point location; crossing a constraint edge changes each feature's
// winding number by the edge's delta, so one pass from the outside gives the
// features covering every face.
#include "planar_build.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "constrained.hpp"

namespace pmcdt {
namespace {

struct UnionFind {
    std::vector<std::int32_t> parent;
    explicit UnionFind(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
    std::int32_t find(std::int32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(std::int32_t a, std::int32_t b) {
        a = find(a), b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

inline double length(Pt a, Pt b) { return std::hypot(double(b.x) - a.x, double(b.y) - a.y); }

// Per fine face, its winding numbers as sorted (feature, count) runs in a pool.
struct Windings {
    std::vector<std::pair<std::int32_t, std::int32_t>> pool;
    std::vector<std::int64_t> off;
    std::vector<std::int32_t> len;
    explicit Windings(std::size_t faces) : off(faces, -1), len(faces, 0) {}
    bool known(std::int32_t f) const { return f < 0 || off[f] >= 0; }

    // face `to` = face `from` (-1: outside, no windings) + s * the edge's deltas.
    void derive(std::int32_t to, std::int32_t from, int s, const Noded& N, std::int32_t edge) {
        const std::int64_t start = std::int64_t(pool.size());
        std::int64_t i = from < 0 ? 0 : off[from];
        const std::int64_t iend = from < 0 ? 0 : off[from] + len[from];
        std::int64_t j = N.edge_off[edge];
        const std::int64_t jend = N.edge_off[edge + 1];
        while (i < iend || j < jend) {
            std::int32_t f, w;
            if (j >= jend || (i < iend && pool[i].first < N.delta_feature[j])) {
                f = pool[i].first, w = pool[i].second, ++i;
            } else if (i >= iend || N.delta_feature[j] < pool[i].first) {
                f = N.delta_feature[j], w = s * N.delta_w[j], ++j;
            } else {
                f = pool[i].first, w = pool[i].second + s * N.delta_w[j], ++i, ++j;
            }
            if (w != 0) pool.emplace_back(f, w);
        }
        off[to] = start;
        len[to] = std::int32_t(std::int64_t(pool.size()) - start);
    }
};

}  // namespace

Arrangement arrange_rings(std::vector<DirSeg> segs, bool snap) {
    Arrangement A;
    A.N = node_segments(std::move(segs), snap);
    const Noded& N = A.N;
    const std::size_t E = N.edges.size() / 2;
    A.left.assign(E, -1);
    A.right.assign(E, -1);
    A.cover_off.assign(1, 0);
    if (N.points.size() < 3) return A;
    Mesh M;
    std::vector<char> on;  // per half-edge: on a noded segment
    try {
        M = constrained_mesh(N.points, N.edges, &on);
    } catch (const std::invalid_argument& e) {
        throw std::runtime_error(std::string("noding left the segments unnoded: ") + e.what());
    }
    const std::size_t H = M.tri.size(), T = H / 3;
    if (T == 0) return A;

    // Edge index of every constraint half-edge (-1 elsewhere).
    std::vector<std::int32_t> he_edge(H, -1);
    // The edges are sorted by (a, b): those from point a are a short run.
    std::vector<std::int64_t> from(N.points.size() + 1, 0);
    for (std::size_t e = 0; e < E; ++e) ++from[std::size_t(N.edges[2 * e]) + 1];
    for (std::size_t v = 0; v < N.points.size(); ++v) from[v + 1] += from[v];
    auto edge_of = [&](std::int32_t a, std::int32_t b) {
        std::int64_t k = from[std::size_t(a)];
        while (N.edges[2 * k + 1] != b) ++k;
        return std::int32_t(k);
    };
    for (std::size_t e = 0; e < H; ++e) {
        if (!on[e]) continue;
        const std::int32_t a = M.tri[e], b = M.tri[next_he(std::int32_t(e))];
        he_edge[e] = edge_of(std::min(a, b), std::max(a, b));
    }

    // Fine faces: flood fill between constraint edges; regions reaching a
    // non-constraint hull edge are the outside (-1).
    std::vector<std::int32_t> tface(T, -2);
    std::vector<std::int32_t> stack;
    std::int32_t& F = A.F;
    for (std::size_t t0 = 0; t0 < T; ++t0) {
        if (tface[t0] != -2) continue;
        std::vector<std::int32_t> comp{std::int32_t(t0)};
        tface[t0] = -3;
        bool outside = false;
        for (std::size_t k = 0; k < comp.size(); ++k) {
            const std::int32_t t = comp[k];
            for (int i = 0; i < 3; ++i) {
                const std::int32_t e = 3 * t + i;
                if (on[e]) continue;
                const std::int32_t o = M.opp[e];
                if (o < 0) { outside = true; continue; }
                if (tface[o / 3] == -2) tface[o / 3] = -3, comp.push_back(o / 3);
            }
        }
        const std::int32_t id = outside ? -1 : F++;
        for (const std::int32_t t : comp) tface[t] = id;
    }

    // Windings: from the outside inwards across constraint edges.  Half-edge
    // e of triangle t runs with t on its left; for the edge a -> b (a < b)
    // the left side's winding is the right side's plus the delta.
    Windings W(F);
    std::vector<char> seen(T, 0);
    auto sign_into_left = [&](std::int32_t e) { return M.tri[e] < M.tri[next_he(e)] ? 1 : -1; };
    for (std::size_t t = 0; t < T; ++t) {
        if (tface[t] == -1) { seen[t] = 1, stack.push_back(std::int32_t(t)); continue; }
        for (int i = 0; i < 3; ++i) {
            const std::int32_t e = 3 * std::int32_t(t) + i;
            if (M.opp[e] >= 0 || W.known(tface[t])) continue;
            W.derive(tface[t], -1, sign_into_left(e), N, he_edge[e]);
            seen[t] = 1, stack.push_back(std::int32_t(t));
        }
    }
    while (!stack.empty()) {
        const std::int32_t t = stack.back();
        stack.pop_back();
        for (int i = 0; i < 3; ++i) {
            const std::int32_t e = 3 * t + i, o = M.opp[e];
            if (o < 0 || seen[o / 3]) continue;
            const std::int32_t u = o / 3;
            if (!W.known(tface[u])) W.derive(tface[u], tface[t], sign_into_left(o), N, he_edge[o]);
            seen[u] = 1, stack.push_back(u);
        }
    }

    // Areas, perimeters, covering features; fine faces next to moved edges.
    A.fine_area2.assign(F, 0);
    A.fine_perimeter.assign(F, 0.0);
    for (std::size_t t = 0; t < T; ++t)
        if (tface[t] >= 0)
            A.fine_area2[tface[t]] += orient(N.points[M.tri[3 * t]], N.points[M.tri[3 * t + 1]],
                                             N.points[M.tri[3 * t + 2]]);
    for (std::int32_t f = 0; f < F; ++f) {
        for (std::int32_t k = 0; k < W.len[f]; ++k)
            if (W.pool[W.off[f] + k].second > 0) A.cover_feature.push_back(W.pool[W.off[f] + k].first);
        A.cover_off.push_back(std::int64_t(A.cover_feature.size()));
    }
    for (std::size_t e = 0; e < H; ++e) {
        if (he_edge[e] < 0) continue;
        (sign_into_left(std::int32_t(e)) > 0 ? A.left : A.right)[he_edge[e]] = tface[e / 3];
    }
    A.suspect.assign(F, 0);
    for (std::size_t k = 0; k < E; ++k) {
        if (A.left[k] == A.right[k]) continue;
        const double len = length(N.points[N.edges[2 * k]], N.points[N.edges[2 * k + 1]]);
        for (const std::int32_t f : {A.left[k], A.right[k]})
            if (f >= 0) A.fine_perimeter[f] += len, A.suspect[f] |= N.moved[k];
    }
    // ... and their neighbours, which the region between a moved segment and its
    // snapped route may reach.
    std::vector<char> near(A.suspect);
    for (std::size_t k = 0; k < E; ++k)
        if (A.left[k] >= 0 && A.right[k] >= 0 && (A.suspect[A.left[k]] || A.suspect[A.right[k]]))
            near[A.left[k]] = near[A.right[k]] = 1;
    A.suspect.swap(near);
    return A;
}

PlanarBuild dissolve(const Arrangement& A, const std::vector<std::int32_t>& fine_winner) {
    PlanarBuild R;
    const Noded& N = A.N;
    const std::size_t E = N.edges.size() / 2;
    const std::int32_t F = A.F;
    const std::vector<std::int32_t>&left = A.left, &right = A.right;
    if (fine_winner.size() != std::size_t(F))
        throw std::invalid_argument("one winner per fine face expected");
    auto win = [&](std::int32_t f) { return f < 0 ? -1 : fine_winner[f]; };
    // Dissolve: fine faces joined across edges with one winner on both sides.
    UnionFind U(std::size_t(F) + 1);  // F stands for the outside
    auto node = [&](std::int32_t f) { return f < 0 ? F : f; };
    std::vector<char> is_map(E, 0);
    for (std::size_t k = 0; k < E; ++k) {
        is_map[k] = win(left[k]) != win(right[k]);
        if (!is_map[k]) U.unite(node(left[k]), node(right[k]));
    }
    std::vector<std::int32_t> final_id(std::size_t(F) + 1, -2);
    const std::int32_t out_root = U.find(F);
    for (std::int32_t f = 0; f < F; ++f) {
        const std::int32_t r = U.find(f);
        if (r == out_root) continue;
        if (final_id[r] == -2) {
            final_id[r] = std::int32_t(R.face_feature.size());
            R.face_feature.push_back(fine_winner[f]);
            R.face_area2.push_back(0);
            R.face_perimeter.push_back(0.0);
        }
        R.face_area2[final_id[r]] += A.fine_area2[f];
    }
    auto final_of = [&](std::int32_t f) {
        const std::int32_t r = U.find(node(f));
        return r == out_root ? -1 : final_id[r];
    };

    // The map's points and segments.
    std::vector<std::int32_t> remap(N.points.size(), -1);
    for (std::size_t k = 0; k < E; ++k)
        if (is_map[k]) remap[N.edges[2 * k]] = remap[N.edges[2 * k + 1]] = 0;
    for (std::size_t i = 0; i < N.points.size(); ++i)
        if (remap[i] == 0) remap[i] = std::int32_t(R.points.size()), R.points.push_back(N.points[i]);
    for (std::size_t k = 0; k < E; ++k) {
        if (!is_map[k]) { ++R.dissolved; continue; }
        const std::int32_t a = N.edges[2 * k], b = N.edges[2 * k + 1];
        const std::int32_t fl = final_of(left[k]), fr = final_of(right[k]);
        R.segments.push_back(remap[a]), R.segments.push_back(remap[b]);
        R.segment_features.push_back(win(left[k])), R.segment_features.push_back(win(right[k]));
        R.segment_faces.push_back(fl), R.segment_faces.push_back(fr);
        const double len = length(N.points[a], N.points[b]);
        if (fl >= 0) R.face_perimeter[fl] += len;
        if (fr >= 0) R.face_perimeter[fr] += len;
    }
    return R;
}

FaceRings face_rings(const std::vector<Pt>& P, const std::vector<std::int32_t>& segments,
                     const std::vector<std::int32_t>& left_face, std::int32_t n_faces) {
    // Half-edge h = 2 s + d runs a -> b (d = 0) or b -> a (d = 1) of segment s.
    const std::size_t S = segments.size() / 2, Hn = 2 * S;
    auto from = [&](std::size_t h) { return segments[2 * (h / 2) + (h & 1)]; };
    auto to = [&](std::size_t h) { return segments[2 * (h / 2) + 1 - (h & 1)]; };
    std::vector<std::int64_t> first(P.size() + 1, 0);
    for (std::size_t h = 0; h < Hn; ++h) ++first[from(h) + 1];
    for (std::size_t v = 0; v < P.size(); ++v) first[v + 1] += first[v];
    std::vector<std::int32_t> out(Hn);
    {
        std::vector<std::int64_t> fill(first.begin(), first.end() - 1);
        for (std::size_t h = 0; h < Hn; ++h) out[fill[from(h)]++] = std::int32_t(h);
    }
    // Counter-clockwise order of the outgoing half-edges around each vertex.
    auto half = [](i64 dx, i64 dy) { return dy < 0 || (dy == 0 && dx < 0); };
    std::vector<std::int32_t> pos(Hn);
    for (std::size_t v = 0; v < P.size(); ++v) {
        const Pt o = P[v];
        std::sort(out.begin() + first[v], out.begin() + first[v + 1], [&](std::int32_t g, std::int32_t h) {
            const Pt a = P[to(g)], b = P[to(h)];
            const i64 ax = i64(a.x) - o.x, ay = i64(a.y) - o.y, bx = i64(b.x) - o.x, by = i64(b.y) - o.y;
            const bool ha = half(ax, ay), hb = half(bx, by);
            if (ha != hb) return hb;
            return ax * by - ay * bx > 0;
        });
        for (std::int64_t k = first[v]; k < first[v + 1]; ++k) pos[out[k]] = std::int32_t(k - first[v]);
    }
    auto next = [&](std::size_t h) {
        const std::int32_t v = to(h);
        const std::int64_t deg = first[v + 1] - first[v];
        return std::size_t(out[first[v] + (pos[h ^ 1] + deg - 1) % deg]);
    };

    // Walk every face boundary; split each walk at repeated vertices into simple loops.
    std::vector<std::vector<std::int32_t>> loops_of(n_faces);  // loop indices per face
    std::vector<std::vector<std::int32_t>> loops;
    std::vector<char> done(Hn, 0);
    std::vector<std::int32_t> at(P.size(), -1), walk;
    for (std::size_t h0 = 0; h0 < Hn; ++h0) {
        const std::int32_t f = left_face[h0];
        if (done[h0] || f < 0) continue;
        if (f >= n_faces) throw std::invalid_argument("segment_face_ids: face index out of range");
        walk.clear();
        for (std::size_t h = h0; !done[h]; h = next(h)) {
            if (left_face[h] != f)
                throw std::invalid_argument("face " + std::to_string(f) + ": its boundary walk meets face " +
                                            std::to_string(left_face[h]));
            done[h] = 1;
            const std::int32_t v = from(h);
            if (at[v] >= 0) {  // close the loop since the last visit of v
                const std::int32_t p = at[v];
                std::vector<std::int32_t> loop(walk.begin() + p, walk.end());
                for (const std::int32_t u : loop) at[u] = -1;
                walk.resize(std::size_t(p));
                loops_of[f].push_back(std::int32_t(loops.size()));
                loops.push_back(std::move(loop));
            }
            at[v] = std::int32_t(walk.size());
            walk.push_back(v);
        }
        for (const std::int32_t u : walk) at[u] = -1;
        loops_of[f].push_back(std::int32_t(loops.size()));
        loops.push_back(walk);
    }

    FaceRings R;
    R.ring_off.push_back(0);
    R.face_off.push_back(0);
    for (std::int32_t f = 0; f < n_faces; ++f) {
        std::vector<std::int32_t> shells, holes;
        for (const std::int32_t l : loops_of[f]) {
            const auto& L = loops[l];
            i128 a2 = 0;
            for (std::size_t k = 0; k < L.size(); ++k)
                a2 += i128(orient(P[L[0]], P[L[k]], P[L[(k + 1) % L.size()]]));
            (a2 > 0 ? shells : holes).push_back(l);
        }
        if (shells.size() != 1)
            throw std::invalid_argument("face " + std::to_string(f) + " has " + std::to_string(shells.size()) +
                                        " outer rings, not one");
        shells.insert(shells.end(), holes.begin(), holes.end());
        for (const std::int32_t l : shells) {
            R.ring_vertex.insert(R.ring_vertex.end(), loops[l].begin(), loops[l].end());
            R.ring_off.push_back(std::int64_t(R.ring_vertex.size()));
        }
        R.face_off.push_back(std::int64_t(R.ring_off.size() - 1));
    }
    return R;
}

}  // namespace pmcdt
