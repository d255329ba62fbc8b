// Canonical constrained Delaunay triangulation by segment insertion.
//
// Start from the canonical Delaunay triangulation and insert the constraints
// one at a time.  For a constraint ab that is not already an edge, walk from
// a towards b through the triangles the open segment crosses (exact orient
// tests; a vertex on the open segment or a crossed constraint is an input
// error).  Those triangles form a cavity; the segment splits it into two
// pseudo-polygons, one on each side, which are retriangulated by Anglada's
// recursion: on the base edge (u, v) of a pseudo-polygon, the apex is the
// chain vertex c whose circumcircle with u and v contains no other chain
// vertex, and the two sub-polygons left and right of c recurse.  Under a
// consistent lifting the result is the constrained Delaunay triangulation of
// each pseudo-polygon, and inserting a segment changes only the triangles it
// crosses (Shewchuk and Brown, "Fast segment insertion and incremental
// construction of constrained Delaunay triangulations", 2015), so after every
// insertion the mesh is the canonical CDT of the constraints so far.
//
// The canonical in-circle test (incircle_perturbed) is the sign of the
// paraboloid lifting under a symbolic perturbation of the heights, i.e. a
// consistent lifting of points in general position: "w is inside the circle
// (u, v, c)" orders the chain vertices totally, so the apex scan below is well
// defined, and the constrained Delaunay triangulation under it is unique.  A
// Lawson pass over the new triangles (never flipping a constraint) follows
// each insertion as a safety net; by the argument above it finds nothing to
// flip, but it makes local Delaunayness hold by construction.
//
// Constraints are inserted in an order defined by their coordinates, so the
// output (triangle order included) depends only on the geometry.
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

// Iterates the half-edges leaving one vertex, one per incident triangle:
// counter-clockwise from the start, and, when the vertex is on the hull,
// clockwise from the start after reaching the hull.
struct Fan {
    i32 start, cur;
    bool cw = false, done = false;
    explicit Fan(i32 s) : start(s), cur(s) {}
    i32 next(const Mesh& M) {
        if (done) return -1;
        const i32 e = cur;
        if (!cw) {
            const i32 n = M.opp[prev_he(e)];
            if (n == start) {
                done = true;
            } else if (n >= 0) {
                cur = n;
            } else {
                const i32 o = M.opp[start];
                if (o < 0) done = true;
                else {
                    cw = true;
                    cur = next_he(o);
                }
            }
        } else {
            const i32 o = M.opp[e];
            if (o < 0) done = true;
            else cur = next_he(o);
        }
        return e;
    }
};

class Inserter {
   public:
    Inserter(const std::vector<Pt>& P, const std::vector<i32>& C, Mesh& M)
        : P_(P), C_(C), M_(M), vhe_(P.size(), -1), cid_(M.tri.size(), -1) {
        for (i32 e = 0; e < i32(M.tri.size()); ++e) vhe_[M.tri[e]] = e;
    }

    void insert(i32 ci) {
        i32 a = C_[2 * ci], b = C_[2 * ci + 1];
        // Search the fans of both ends in lockstep: the cost is that of the
        // smaller fan (hubs where many map edges meet are common).
        Fan fa(vhe_[a]), fb(vhe_[b]);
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

    // Walks a -> b from the triangle of half-edge e (leaving a), removes the
    // crossed triangles and retriangulates both sides.
    void cavity(i32 ci, i32 a, i32 b, i32 e) {
        slots_.clear();
        R_.assign(1, a);
        L_.assign(1, a);
        Rout_.clear();
        Rcid_.clear();
        Lout_.clear();
        Lcid_.clear();
        // Right chain R = a, r1, ..., b: its cavity half-edges run R[j] -> R[j+1].
        // Left chain L = a, l1, ..., b: its cavity half-edges run L[j+1] -> L[j].
        auto push_right = [&](i32 v, i32 he) {
            R_.push_back(v);
            Rout_.push_back(M_.opp[he]);
            Rcid_.push_back(cid_[he]);
        };
        auto push_left = [&](i32 v, i32 he) {
            L_.push_back(v);
            Lout_.push_back(M_.opp[he]);
            Lcid_.push_back(cid_[he]);
        };
        slots_.push_back(e / 3);
        push_right(M_.tri[next_he(e)], e);   // a -> u, u right of a -> b
        push_left(M_.tri[prev_he(e)], prev_he(e));  // w -> a, w left
        i32 h = next_he(e);                  // crossed: u -> w, right end to left end
        for (;;) {
            if (cid_[h] >= 0) {
                const i32 cj = cid_[h];
                throw std::invalid_argument("constraints " + std::to_string(std::min(ci, cj)) +
                                            " (joining points " +
                                            std::to_string(C_[2 * std::min(ci, cj)]) + " and " +
                                            std::to_string(C_[2 * std::min(ci, cj) + 1]) +
                                            ") and " + std::to_string(std::max(ci, cj)) +
                                            " (joining points " +
                                            std::to_string(C_[2 * std::max(ci, cj)]) + " and " +
                                            std::to_string(C_[2 * std::max(ci, cj) + 1]) +
                                            ") cross");
            }
            const i32 o = M_.opp[h];
            if (o < 0) throw std::logic_error("pmcdt: constraint walk left the hull");
            slots_.push_back(o / 3);
            const i32 v = M_.tri[prev_he(o)];  // o runs w -> u; v is the apex beyond
            if (v == b) {
                push_right(b, next_he(o));  // u -> b
                push_left(b, prev_he(o));   // b -> w
                break;
            }
            const i64 s = orient(P_[a], P_[b], P_[v]);
            if (s == 0) throw_through(P_, C_, ci, v);
            if (s > 0) {
                push_left(v, prev_he(o));  // v -> w
                h = next_he(o);            // u -> v
            } else {
                push_right(v, next_he(o));  // u -> v
                h = prev_he(o);             // v -> w
            }
        }

        next_slot_ = 0;
        // Right polygon a, r1, ..., b (counter-clockwise) on base b -> a.
        const i32 base = fill(R_, Rout_, Rcid_, -1);
        // Left polygon b, ..., l1, a (counter-clockwise) on base a -> b.
        std::reverse(L_.begin(), L_.end());
        std::reverse(Lout_.begin(), Lout_.end());
        std::reverse(Lcid_.begin(), Lcid_.end());
        const i32 base2 = fill(L_, Lout_, Lcid_, base);
        cid_[base] = cid_[base2] = ci;
        if (next_slot_ != slots_.size())
            throw std::logic_error("pmcdt: cavity triangle count mismatch");

        // Safety net (see the header comment): Lawson flips over the new triangles.
        stack_.clear();
        for (const i32 t : slots_)
            for (i32 k = 0; k < 3; ++k) stack_.push_back(3 * t + k);
        legalize();
    }

    // Triangulates the polygon V[0], ..., V[m-1] (counter-clockwise) whose edge
    // V[i] -> V[i+1] has outside half-edge out[i] (constraint id ocid[i]); the
    // base half-edge V[m-1] -> V[0] is linked to `parent`.  Returns the base.
    i32 fill(const std::vector<i32>& V, const std::vector<i32>& out, const std::vector<i32>& ocid,
             i32 parent) {
        tasks_.clear();
        tasks_.push_back({0, i32(V.size()) - 1, parent});
        i32 base = -1;
        while (!tasks_.empty()) {
            const Task k = tasks_.back();
            tasks_.pop_back();
            if (k.j == k.i + 1) {  // a cavity boundary edge: relink it
                M_.link(k.par, out[k.i]);
                cid_[k.par] = ocid[k.i];
                continue;
            }
            // Apex: the chain vertex whose circle with the base holds no other.
            const Pt pu = P_[V[k.j]], pv = P_[V[k.i]];
            i32 c = k.i + 1;
            for (i32 q = k.i + 2; q < k.j; ++q)
                if (incircle_perturbed(pu, pv, P_[V[c]], P_[V[q]])) c = q;
            const i32 t = slots_[next_slot_++];
            const i32 e = 3 * t;
            M_.tri[e] = V[k.j];
            M_.tri[e + 1] = V[k.i];
            M_.tri[e + 2] = V[c];
            cid_[e] = cid_[e + 1] = cid_[e + 2] = -1;
            M_.opp[e + 1] = M_.opp[e + 2] = -1;
            M_.link(e, k.par);
            vhe_[V[k.j]] = e;
            vhe_[V[k.i]] = e + 1;
            vhe_[V[c]] = e + 2;
            if (base < 0) base = e;
            tasks_.push_back({k.i, c, e + 1});
            tasks_.push_back({c, k.j, e + 2});
        }
        return base;
    }

    // Flips the edge of e0, carrying the constraint marks of the two outer
    // half-edges that change slot and keeping vhe_ valid (Mesh::flip layout).
    void flip(i32 e0) {
        const i32 f0 = M_.opp[e0];
        const i32 e2 = prev_he(e0), f2 = prev_he(f0);
        const i32 a = M_.tri[e0], b = M_.tri[f0];
        const i32 ce2 = cid_[e2], cf2 = cid_[f2];
        M_.flip(e0);
        cid_[e0] = cf2;
        cid_[f0] = ce2;
        cid_[e2] = cid_[f2] = -1;
        vhe_[a] = next_he(f0);
        vhe_[b] = next_he(e0);
    }

    void legalize() {
        while (!stack_.empty()) {
            const i32 e = stack_.back();
            stack_.pop_back();
            const i32 o = M_.opp[e];
            if (o < 0 || cid_[e] >= 0) continue;
            if (!incircle_perturbed(P_[M_.tri[e]], P_[M_.tri[next_he(e)]], P_[M_.tri[prev_he(e)]],
                                    P_[M_.tri[prev_he(o)]]))
                continue;
            flip(e);
            stack_.push_back(e);
            stack_.push_back(next_he(e));
            stack_.push_back(o);
            stack_.push_back(next_he(o));
        }
    }

    const std::vector<Pt>& P_;
    const std::vector<i32>& C_;
    Mesh& M_;
    std::vector<i32> vhe_;  // a half-edge leaving each vertex
    std::vector<i32> cid_;  // constraint id per half-edge, -1 when none
    // Scratch, reused across insertions.
    std::vector<i32> slots_, R_, L_, Rout_, Rcid_, Lout_, Lcid_, stack_;
    std::size_t next_slot_ = 0;
    // Polygon V[i..j] on base V[j] -> V[i], whose base links to par.
    struct Task {
        i32 i, j, par;
    };
    std::vector<Task> tasks_;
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

}  // namespace

Mesh constrained_mesh(const std::vector<Pt>& P, const std::vector<i32>& C,
                      std::vector<char>* is_constraint_he) {
    if (C.size() % 2) throw std::invalid_argument("constraints: odd number of vertex indices");
    const i32 n = i32(P.size());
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

    Mesh M = delaunay_mesh(P);  // also rejects duplicate points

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
        return M;
    }

    Inserter ins(P, C, M);
    for (const i32 ci : order) ins.insert(ci);
    if (is_constraint_he) {
        const std::vector<i32>& cid = ins.cid();
        is_constraint_he->assign(cid.size(), 0);
        for (std::size_t e = 0; e < cid.size(); ++e) (*is_constraint_he)[e] = cid[e] >= 0;
    }
    return M;
}

}  // namespace pmcdt
