// Canonical constrained Delaunay triangulation by segment insertion.
//
// Start from the canonical Delaunay triangulation and insert the constraints
// one at a time.  For a constraint ab that is not already an edge, walk from
// a towards b through the triangles the open segment crosses (exact orient
// tests; a vertex on the open segment or a crossed constraint is an input
// error, found before anything changes).  The crossed triangles form a cavity:
// on each side of ab, the polygon between ab and the cavity's vertices there.
// Each is retriangulated as its own constrained Delaunay triangulation
// (Shewchuk and Brown's randomized cavity algorithm: expected time linear in
// the crossed edges), in the same triangle slots; nothing outside changes.
// When a vertex hangs into the cavity on a single edge (the polygon repeats a
// vertex) the crossed edges are flipped away instead (Sloan: flip any crossed
// edge whose quadrilateral is strictly convex), then Lawson flips with the
// canonical in-circle test, never flipping a constraint, restore local
// Delaunayness from every edge of the region.
//
// Why this is the canonical answer: a constrained triangulation in which
// every non-constraint edge is locally Delaunay is the constrained Delaunay
// triangulation (the constrained Delaunay lemma), and the canonical in-circle
// test (incircle_perturbed) is the sign of the paraboloid lifting under a
// symbolic perturbation of the heights, i.e. a consistent lifting of points
// in general position.  Lawson flips lower the lifted surface, so they end,
// and the CDT under such a lifting is unique.  Hence the result does not
// depend on the order of insertion, of the flips or of the cavity algorithm.
//
// Constraints are inserted in an order defined by their coordinates (then a
// fixed pseudo-random permutation of it), each from its lexicographically
// smaller end, so the output (triangle order included) depends only on the
// geometry.
#include "constrained.hpp"

#include <algorithm>
#include <array>
#include <cstdint>
#include <numeric>
#include <stdexcept>
#include <string>
#include <unordered_map>

#include "delaunay.hpp"
#include "pslg.hpp"  // edge_key

namespace pmcdt {

namespace {

std::string pt_str(const std::vector<Pt>& P, i32 v) {
    return "point " + std::to_string(v) + " at (" + std::to_string(P[v].x) + ", " +
           std::to_string(P[v].y) + ")";
}

std::string cons_str(const std::vector<i32>& C, i32 ci) {
    return "constraint " + std::to_string(ci) + " (joining points " + std::to_string(C[2 * ci]) +
           " and " + std::to_string(C[2 * ci + 1]) + ")";
}

[[noreturn]] void throw_through(const std::vector<Pt>& P, const std::vector<i32>& C, i32 ci,
                                i32 v) {
    throw std::invalid_argument(cons_str(C, ci) + " passes through " + pt_str(P, v));
}

// Is v strictly inside the segment a -> b, given that orient(a, b, v) == 0?
// (v cannot be beyond b from a fan of a: the edge a-v would pass through b.)
inline bool ahead(Pt a, Pt b, Pt v) {
    return (i64(v.x) - a.x) * (i64(b.x) - a.x) + (i64(v.y) - a.y) * (i64(b.y) - a.y) > 0;
}

class Inserter {
   public:
    Inserter(const std::vector<Pt>& P, const std::vector<i32>& C, Mesh& M, InsertionWork& work)
        : P_(P), C_(C), M_(M), work_(work), cid_(M.tri.size(), -1), qpos_(M.tri.size(), -1) {
        if (M.vhe.size() != P.size()) M.index_vertices(i32(P.size()));
    }

    void insert(i32 ci) {
        // Walk from the lexicographically smaller end: with the geometric
        // insertion order this makes the output independent of input order.
        i32 a = C_[2 * ci], b = C_[2 * ci + 1];
        if (lex_less(P_[b], P_[a])) std::swap(a, b);
        // Search the fans of both ends in lockstep: the cost is that of the
        // smaller fan (hubs where many map edges meet are common).
        Star fa(M_.vhe[a]), fb(M_.vhe[b]);
        i32 start = -1;
        for (;;) {
            const i32 ea = fa.next(M_);
            if (ea >= 0) {
                const int r = probe(ci, a, b, ea);
                if (r == 1) return;
                if (r == 2) {
                    start = ea;
                    break;
                }
            }
            const i32 eb = fb.next(M_);
            if (eb >= 0) {
                const int r = probe(ci, b, a, eb);
                if (r == 1) return;
                if (r == 2) {
                    start = eb;
                    std::swap(a, b);
                    break;
                }
            }
            if (ea < 0 && eb < 0) throw std::logic_error("pmcdt: constraint end fans exhausted");
        }
        cavity(ci, a, b, start);
    }

    std::vector<i32>& cid() { return cid_; }

   private:
    // Looks at the triangle of half-edge e leaving v, for the segment v -> t.
    // Returns 1 when v-t is already an edge (now marked), 2 when the open
    // segment leaves the triangle through its edge opposite v, 0 otherwise.
    int probe(i32 ci, i32 v, i32 t, i32 e) {
        ++work_.probed;
        const i32 u = M_.tri[next_he(e)], w = M_.tri[prev_he(e)];
        if (u == t) {
            mark(e, ci);
            return 1;
        }
        if (w == t) {
            mark(prev_he(e), ci);
            return 1;
        }
        const i64 ou = orient(P_[v], P_[u], P_[t]);
        const i64 ow = orient(P_[v], P_[w], P_[t]);
        if (ou == 0 && ahead(P_[v], P_[t], P_[u])) throw_through(P_, C_, ci, u);
        if (ow == 0 && ahead(P_[v], P_[t], P_[w])) throw_through(P_, C_, ci, w);
        return ou > 0 && ow < 0 ? 2 : 0;
    }

    void mark(i32 e, i32 ci) {
        cid_[e] = ci;
        if (M_.opp[e] >= 0) cid_[M_.opp[e]] = ci;
    }

    // Walks a -> b from the triangle of half-edge e (leaving a), collecting
    // the edges the open segment crosses, then removes them by flips.
    void cavity(i32 ci, i32 a, i32 b, i32 e) {
        slots_.clear();
        queue_.clear();
        slots_.push_back(e / 3);
        i32 h = next_he(e);  // crossed: u -> w, from the right of a -> b to the left
        for (;;) {
            if (cid_[h] >= 0) throw_cross(ci, cid_[h]);
            enqueue(h);
            ++work_.crossed;
            const i32 o = M_.opp[h];
            if (o < 0) throw std::logic_error("pmcdt: constraint walk left the hull");
            slots_.push_back(o / 3);
            const i32 v = M_.tri[prev_he(o)];  // o runs w -> u; v is the apex beyond
            if (v == b) break;
            const i64 s = orient(P_[a], P_[b], P_[v]);
            if (s == 0) throw_through(P_, C_, ci, v);
            h = s > 0 ? next_he(o)   // v is left: cross u -> v
                      : prev_he(o);  // v is right: cross v -> w
        }

        if (retriangulate(ci, a, b)) return;
        ++work_.fallbacks;

        // Sloan's segment insertion: flip a crossed edge whenever its
        // quadrilateral is strictly convex; the new diagonal goes back into the
        // queue while it still crosses a -> b.  Some edge in the queue always
        // has a convex quadrilateral, so this ends.  Flips stay inside the
        // triangles the segment crossed (slots_), and the triangulation is
        // valid throughout: unlike retriangulating the cavity as two polygons,
        // nothing here assumes the cavity is a simple polygon (it need not be:
        // a vertex can hang into it on a single edge).
        std::size_t head = 0;
        while (head < queue_.size()) {
            const i32 x = queue_[head++];
            qpos_[x] = -1;
            const i32 f = M_.opp[x];
            const i32 c = M_.tri[prev_he(x)], d = M_.tri[prev_he(f)];
            const int sx = sign(orient(P_[c], P_[d], P_[M_.tri[x]]));
            const int sy = sign(orient(P_[c], P_[d], P_[M_.tri[f]]));
            if (sx * sy < 0) {
                ++work_.flips;
                flip(x);  // the new diagonal c -> d sits at prev_he(x)
                const int sc = sign(orient(P_[a], P_[b], P_[c]));
                const int sd = sign(orient(P_[a], P_[b], P_[d]));
                if (sc * sd < 0) enqueue(prev_he(x));
            } else {
                enqueue(x);
            }
            if (head > 4096 && 2 * head > queue_.size()) {  // drop the consumed front
                queue_.erase(queue_.begin(), queue_.begin() + std::ptrdiff_t(head));
                head = 0;
                for (std::size_t q = 0; q < queue_.size(); ++q) qpos_[queue_[q]] = i32(q);
            }
        }

        // Mark the new edge, then restore local Delaunayness (Lawson, never
        // flipping a constraint) starting from every edge of the flipped region.
        stack_.clear();
        bool marked = false;
        for (const i32 t : slots_)
            for (i32 k = 0; k < 3; ++k) {
                const i32 g = 3 * t + k;
                if (M_.tri[g] == a && M_.tri[next_he(g)] == b) {
                    mark(g, ci);
                    marked = true;
                }
                stack_.push_back(g);
            }
        if (!marked) throw std::logic_error("pmcdt: inserted constraint edge not found");
        legalize();
    }

    void enqueue(i32 h) {
        qpos_[h] = i32(queue_.size());
        queue_.push_back(h);
    }

    // The cavity of the crossed triangles (slots_, crossed half-edges in
    // queue_) retriangulated directly: on each side of a -> b the constrained
    // Delaunay triangulation of the polygon between the segment and the chain of
    // cavity vertices on that side (polygon_cdt), written into the same slots
    // and linked to the unchanged triangles around.  Returns false, changing
    // nothing, when a chain repeats a vertex (one hangs into the cavity on a
    // single edge): the flips handle that.
    bool retriangulate(i32 ci, i32 a, i32 b) {
        upper_.assign({a});
        lower_.assign({a});
        for (const i32 h : queue_) {  // h runs from the right of a -> b to its left
            const i32 r = M_.tri[h], l = M_.tri[next_he(h)];
            if (lower_.back() != r) lower_.push_back(r);
            if (upper_.back() != l) upper_.push_back(l);
        }
        upper_.push_back(b);
        lower_.push_back(b);
        if (upper_.size() + lower_.size() - 4 != slots_.size()) return false;
        seen_.clear();
        for (const i32 v : upper_) seen_.push_back(v);
        for (std::size_t k = 1; k + 1 < lower_.size(); ++k) seen_.push_back(lower_[k]);
        std::sort(seen_.begin(), seen_.end());
        if (std::adjacent_find(seen_.begin(), seen_.end()) != seen_.end()) return false;
        // The cavity's outer edges: per directed edge (x, y) of a cavity triangle that
        // is not crossed, its twin outside and its mark.
        outer_.clear();
        for (const i32 t : slots_) qpos_[3 * t] = qpos_[3 * t + 1] = qpos_[3 * t + 2] = -2;
        for (const i32 h : queue_) qpos_[h] = qpos_[M_.opp[h]] = -3;
        for (const i32 t : slots_)
            for (i32 k = 0; k < 3; ++k) {
                const i32 g = 3 * t + k;
                if (qpos_[g] == -3) continue;
                const i32 o = M_.opp[g];
                if (o >= 0 && qpos_[o] == -2) return restore_qpos();  // an inner edge left
                outer_.push_back({edge_key(M_.tri[g], M_.tri[next_he(g)]), M_.tri[g], o, cid_[g]});
            }
        std::sort(outer_.begin(), outer_.end(),
                  [](const Outer& x, const Outer& y) { return x.key < y.key; });
        // New triangles (ccw), upper polygon from base a -> b, lower from b -> a.
        tris_.clear();
        std::reverse(lower_.begin(), lower_.end());
        polygon_cdt(upper_);
        polygon_cdt(lower_);
        if (tris_.size() != slots_.size()) throw std::logic_error("pmcdt: cavity triangle count");
        // Write them into the slots, then link: inner twins by a sorted list of
        // directed edges, outer edges to the twins recorded above.
        inner_.clear();
        for (std::size_t n = 0; n < tris_.size(); ++n) {
            const i32 t = slots_[n];
            M_.set_triangle(t, tris_[n][0], tris_[n][1], tris_[n][2]);
            for (i32 k = 0; k < 3; ++k) {
                const i32 g = 3 * t + k;
                qpos_[g] = -1;
                cid_[g] = -1;
                M_.opp[g] = -1;
                inner_.push_back({edge_key(M_.tri[g], M_.tri[next_he(g)]), M_.tri[g], g, -1});
            }
        }
        std::sort(inner_.begin(), inner_.end(), [](const Outer& x, const Outer& y) {
            return x.key < y.key || (x.key == y.key && x.from < y.from);
        });
        std::size_t q = 0;
        for (std::size_t n = 0; n < inner_.size(); ++n) {
            const Outer& g = inner_[n];
            if (n + 1 < inner_.size() && inner_[n + 1].key == g.key) {  // two new triangles
                M_.link(g.he, inner_[n + 1].he);
                ++n;
                continue;
            }
            while (q < outer_.size() && outer_[q].key < g.key) ++q;
            if (q == outer_.size() || outer_[q].key != g.key || outer_[q].from != g.from)
                throw std::logic_error("pmcdt: cavity edge without its outer twin");
            M_.link(g.he, outer_[q].he);
            cid_[g.he] = outer_[q].mark;
        }
        bool marked = false;
        for (const Outer& g : inner_)
            if (M_.tri[g.he] == a && M_.tri[next_he(g.he)] == b) {
                mark(g.he, ci);
                marked = true;
            }
        if (!marked) throw std::logic_error("pmcdt: inserted constraint edge not found");
        return true;
    }

    // The constrained Delaunay triangulation of the polygon V[0] -> V[last] (the
    // base) back along V, V lying left of the base, appended to tris_: Shewchuk
    // and Brown's cavity algorithm.  The chain vertices are removed from a linked
    // list in a random order, then put back in the opposite order, each by digging
    // out the triangles whose circle holds it (or that it would overlap) from the
    // list edge it returns to; expected time linear in the chain.
    void polygon_cdt(const std::vector<i32>& V) {
        const i32 m = i32(V.size());
        if (m < 3) return;
        nxt_.resize(m);
        prv_.resize(m);
        perm_.resize(m - 2);
        for (i32 i = 0; i < m; ++i) nxt_[i] = i + 1, prv_[i] = i - 1;
        for (i32 i = 0; i < m - 2; ++i) perm_[i] = i + 1;
        for (i32 k = m - 3; k > 0; --k) std::swap(perm_[k], perm_[std::size_t(random() % u64(k + 1))]);
        for (i32 k = m - 3; k > 0; --k) {
            const i32 u = perm_[k];
            nxt_[prv_[u]] = nxt_[u];
            prv_[nxt_[u]] = prv_[u];
        }
        apex_.clear();
        add(0, m - 1, perm_[0]);
        for (i32 k = 1; k < m - 2; ++k) {
            const i32 u = perm_[k];
            dig(V, u, prv_[u], nxt_[u]);
        }
        // Collected by a walk from the base (deterministic, linear).
        span_.assign({{0, m - 1}});
        while (!span_.empty()) {
            const auto [x, y] = span_.back();
            span_.pop_back();
            const auto it = apex_.find(edge_dir(x, y));
            if (it == apex_.end()) continue;
            const i32 c = it->second;
            tris_.push_back({V[x], V[y], V[c]});
            span_.push_back({c, y});  // the triangles across (y, c) and (c, x)
            span_.push_back({x, c});
        }
    }

    static u64 edge_dir(i32 x, i32 y) { return (u64(u32(x)) << 32) | u32(y); }
    void add(i32 x, i32 y, i32 c) {  // triangle (x, y, c), ccw
        apex_[edge_dir(x, y)] = c;
        apex_[edge_dir(y, c)] = x;
        apex_[edge_dir(c, x)] = y;
    }
    // u returns to the polygon beyond the edge x -> y (u on its left, unless the
    // polygon so far overlaps itself there).
    void dig(const std::vector<i32>& V, i32 u, i32 x, i32 y) {
        const auto it = apex_.find(edge_dir(y, x));
        if (it != apex_.end()) {
            const i32 z = it->second;  // the triangle (y, x, z) across
            ++work_.tests;
            if (orient(P_[V[x]], P_[V[y]], P_[V[u]]) <= 0 ||
                incircle_perturbed(P_[V[y]], P_[V[x]], P_[V[z]], P_[V[u]])) {
                apex_.erase(edge_dir(y, x));
                apex_.erase(edge_dir(x, z));
                apex_.erase(edge_dir(z, y));
                dig(V, u, x, z);
                dig(V, u, z, y);
                return;
            }
        }
        add(x, y, u);
    }
    u64 random() {
        u64 z = (rng_ += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }

    bool restore_qpos() {
        for (const i32 t : slots_) qpos_[3 * t] = qpos_[3 * t + 1] = qpos_[3 * t + 2] = -1;
        for (std::size_t q = 0; q < queue_.size(); ++q) qpos_[queue_[q]] = i32(q);
        return false;
    }

    [[noreturn]] void throw_cross(i32 ci, i32 cj) const {
        if (cj < ci) std::swap(ci, cj);
        throw std::invalid_argument("constraints " + std::to_string(ci) + " (joining points " +
                                    std::to_string(C_[2 * ci]) + " and " +
                                    std::to_string(C_[2 * ci + 1]) + ") and " +
                                    std::to_string(cj) + " (joining points " +
                                    std::to_string(C_[2 * cj]) + " and " +
                                    std::to_string(C_[2 * cj + 1]) + ") cross");
    }

    // Flips the edge of e0, carrying the constraint marks and queue positions
    // of the two outer half-edges that change slot (Mesh::flip).  e0 and its
    // opposite are never queued when flipped.
    void flip(i32 e0) {
        carry_flip(M_, cid_, e0, -1);
        carry_flip(M_, qpos_, e0, -1);
        if (qpos_[e0] >= 0) queue_[qpos_[e0]] = e0;
        if (qpos_[M_.opp[e0]] >= 0) queue_[qpos_[M_.opp[e0]]] = M_.opp[e0];
        M_.flip(e0);
    }

    void legalize() {
        M_.legalize(P_, stack_, Legalize::All, [this](i32 e) { return cid_[e] >= 0; },
                    [this](i32 e) {
                        ++work_.legal;
                        carry_flip(M_, cid_, e, -1);
                        carry_flip(M_, qpos_, e, -1);
                    });
    }

    const std::vector<Pt>& P_;
    const std::vector<i32>& C_;
    Mesh& M_;
    InsertionWork& work_;
    std::vector<i32> cid_;  // constraint id per half-edge, -1 when none
    std::vector<i32> qpos_;  // position of a half-edge in queue_, -1 when not queued
    // Scratch, reused across insertions.
    std::vector<i32> slots_, queue_, stack_, upper_, lower_, seen_;
    struct Outer {
        u64 key;
        i32 from, he, mark;
    };
    std::vector<Outer> outer_, inner_;
    std::vector<std::array<i32, 3>> tris_;
    std::vector<i32> nxt_, prv_, perm_;
    std::vector<std::pair<i32, i32>> span_;
    std::unordered_map<u64, i32> apex_;  // per directed edge of a cavity triangle: its apex
    u64 rng_ = 0;
};

// All points collinear (or fewer than three): no triangles, and a constraint
// is valid exactly when it joins two consecutive points along the line.
void check_collinear(const std::vector<Pt>& P, const std::vector<i32>& C) {
    const i32 n = i32(P.size());
    std::vector<i32> order(n), rank(n);
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](i32 a, i32 b) { return lex_less(P[a], P[b]); });
    for (i32 r = 0; r < n; ++r) rank[order[r]] = r;
    for (i32 ci = 0; ci < i32(C.size() / 2); ++ci) {
        const i32 ra = rank[C[2 * ci]], rb = rank[C[2 * ci + 1]];
        if (std::abs(ra - rb) > 1) throw_through(P, C, ci, order[std::min(ra, rb) + 1]);
    }
}

// constrain_mesh once the constraints' indices are checked.
void insert_constraints(Mesh& M, const std::vector<Pt>& P, const std::vector<i32>& C,
                        std::vector<char>* is_constraint_he, InsertionWork* work) {
    const i32 S = i32(C.size() / 2);

    // Canonical insertion order: by the coordinates of the lexicographically
    // smaller end, then of the larger end.
    std::vector<i32> order(S);
    std::iota(order.begin(), order.end(), 0);
    auto lo = [&](i32 ci) {
        const i32 a = C[2 * ci], b = C[2 * ci + 1];
        return lex_less(P[a], P[b]) ? a : b;
    };
    auto hi = [&](i32 ci) { return C[2 * ci] + C[2 * ci + 1] - lo(ci); };
    std::sort(order.begin(), order.end(), [&](i32 x, i32 y) {
        const Pt ax = P[lo(x)], ay = P[lo(y)];
        if (!(ax == ay)) return lex_less(ax, ay);
        const Pt bx = P[hi(x)], by = P[hi(y)];
        if (!(bx == by)) return lex_less(bx, by);
        return x < y;
    });

    // Then a fixed pseudo-random permutation of that order (Fisher-Yates with a
    // SplitMix64 stream of a fixed seed: the same on every platform).  Inserted
    // in sorted order, nearly parallel constraints can each cross edges the one
    // before created, quadratic in all; in random order the expected total is
    // near linear, as in randomized incremental construction.  The result does
    // not depend on the order, and the order still depends only on the geometry.
    std::uint64_t state = 0x9e3779b97f4a7c15ull;
    for (i32 k = S - 1; k > 0; --k) {
        std::uint64_t z = (state += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        z ^= z >> 31;
        std::swap(order[k], order[std::size_t(z % std::uint64_t(k + 1))]);
    }

    if (M.tri.empty()) {
        check_collinear(P, C);
        if (is_constraint_he) is_constraint_he->clear();
        return;
    }

    InsertionWork ignored;
    Inserter ins(P, C, M, work ? *work : ignored);
    for (const i32 ci : order) ins.insert(ci);
    if (is_constraint_he) {
        const std::vector<i32>& cid = ins.cid();
        is_constraint_he->assign(cid.size(), 0);
        for (std::size_t e = 0; e < cid.size(); ++e) (*is_constraint_he)[e] = cid[e] >= 0;
    }
}

}  // namespace

Mesh constrained_mesh(const std::vector<Pt>& P, const std::vector<i32>& C,
                      std::vector<char>* is_constraint_he, InsertionWork* work) {
    check_index_pairs(i32(P.size()), C, "constraint");  // before duplicate points are named
    Mesh M = delaunay_mesh(P);
    insert_constraints(M, P, C, is_constraint_he, work);
    return M;
}

void constrain_mesh(Mesh& M, const std::vector<Pt>& P, const std::vector<i32>& C,
                    std::vector<char>* is_constraint_he, InsertionWork* work) {
    check_index_pairs(i32(P.size()), C, "constraint");
    insert_constraints(M, P, C, is_constraint_he, work);
}

}  // namespace pmcdt
