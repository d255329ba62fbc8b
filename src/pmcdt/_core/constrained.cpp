// Canonical constrained Delaunay triangulation by segment insertion.
//
// Start from the canonical Delaunay triangulation and insert the constraints
// one at a time.  For a constraint ab that is not already an edge, walk from
// a towards b through the triangles the open segment crosses (exact orient
// tests; a vertex on the open segment or a crossed constraint is an input
// error).  The crossed edges are then removed by Sloan's flips (flip any
// crossed edge whose quadrilateral is strictly convex, until none crosses),
// and Lawson flips with the canonical in-circle test, never flipping a
// constraint, restore local Delaunayness from every edge of the region.
//
// Why this is the canonical answer: a constrained triangulation in which
// every non-constraint edge is locally Delaunay is the constrained Delaunay
// triangulation (the constrained Delaunay lemma), and the canonical in-circle
// test (incircle_perturbed) is the sign of the paraboloid lifting under a
// symbolic perturbation of the heights, i.e. a consistent lifting of points
// in general position.  Lawson flips lower the lifted surface, so they end,
// and the CDT under such a lifting is unique.  Hence the result does not
// depend on the order of insertion or of the flips.
//
// (Retriangulating the crossed region as two pseudo-polygons, Anglada's
// recursion, is faster in theory but assumes the region is a simple polygon
// on each side; in a CDT a vertex can hang into it on a single edge, which the
// flip-based insertion handles without special cases.)
//
// Constraints are inserted in an order defined by their coordinates, each
// from its lexicographically smaller end, so the output (triangle order
// included) depends only on the geometry.
#include "constrained.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>

#include "delaunay.hpp"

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
    Inserter(const std::vector<Pt>& P, const std::vector<i32>& C, Mesh& M)
        : P_(P), C_(C), M_(M), cid_(M.tri.size(), -1), qpos_(M.tri.size(), -1) {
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
                        carry_flip(M_, cid_, e, -1);
                        carry_flip(M_, qpos_, e, -1);
                    });
    }

    const std::vector<Pt>& P_;
    const std::vector<i32>& C_;
    Mesh& M_;
    std::vector<i32> cid_;  // constraint id per half-edge, -1 when none
    std::vector<i32> qpos_;  // position of a half-edge in queue_, -1 when not queued
    // Scratch, reused across insertions.
    std::vector<i32> slots_, queue_, stack_;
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

void check_indices(const std::vector<i32>& C, i32 n) {
    if (C.size() % 2) throw std::invalid_argument("constraints: odd number of vertex indices");
    const i32 S = i32(C.size() / 2);
    for (i32 ci = 0; ci < S; ++ci) {
        for (i32 k = 0; k < 2; ++k)
            if (C[2 * ci + k] < 0 || C[2 * ci + k] >= n)
                throw std::invalid_argument(cons_str(C, ci) + ": vertex index " +
                                            std::to_string(C[2 * ci + k]) + " outside [0, " +
                                            std::to_string(n) + ")");
        if (C[2 * ci] == C[2 * ci + 1])
            throw std::invalid_argument(cons_str(C, ci) + " has zero length");
    }
}

// constrain_mesh once the constraints' indices are checked.
void insert_constraints(Mesh& M, const std::vector<Pt>& P, const std::vector<i32>& C,
                        std::vector<char>* is_constraint_he) {
    const i32 S = i32(C.size() / 2);

    // Canonical insertion order: by the coordinates of the lexicographically
    // smaller end, then of the larger end.  Duplicates become adjacent.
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
    for (i32 k = 1; k < S; ++k)
        if (lo(order[k]) == lo(order[k - 1]) && hi(order[k]) == hi(order[k - 1]))
            throw std::invalid_argument(
                "constraints " + std::to_string(order[k - 1]) + " and " + std::to_string(order[k]) +
                " are duplicates: both join points " + std::to_string(lo(order[k])) + " and " +
                std::to_string(hi(order[k])));

    if (M.tri.empty()) {
        check_collinear(P, C);
        if (is_constraint_he) is_constraint_he->clear();
        return;
    }

    Inserter ins(P, C, M);
    for (const i32 ci : order) ins.insert(ci);
    if (is_constraint_he) {
        const std::vector<i32>& cid = ins.cid();
        is_constraint_he->assign(cid.size(), 0);
        for (std::size_t e = 0; e < cid.size(); ++e) (*is_constraint_he)[e] = cid[e] >= 0;
    }
}

}  // namespace

Mesh constrained_mesh(const std::vector<Pt>& P, const std::vector<i32>& C,
                      std::vector<char>* is_constraint_he) {
    check_indices(C, i32(P.size()));  // before the triangulation names duplicate points
    Mesh M = delaunay_mesh(P);
    insert_constraints(M, P, C, is_constraint_he);
    return M;
}

void constrain_mesh(Mesh& M, const std::vector<Pt>& P, const std::vector<i32>& C,
                    std::vector<char>* is_constraint_he) {
    check_indices(C, i32(P.size()));
    insert_constraints(M, P, C, is_constraint_he);
}

}  // namespace pmcdt
