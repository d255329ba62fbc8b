// A dynamic canonical Delaunay triangulation: point location, insertion of a
// point inside a triangle or on an edge, and deletion of an interior vertex,
// each followed by Lawson flips with the canonical in-circle test.
//
// The canonical triangulation of a point set is unique (DESIGN.md section 3),
// so after every operation the mesh is exactly delaunay_mesh() of the live
// points, whatever the history: deleting a vertex and inserting it again gives
// back the same triangles.  The conformer relies on that to undo a deletion.
//
// On top of Mesh {tri, opp} this keeps vhe[v], one half-edge starting at v,
// so that the neighbours of a vertex can be visited without a search, and a
// free list of triangle slots released by deletions.
#pragma once

#include <stdexcept>
#include <vector>

#include "mesh.hpp"

namespace pmcdt {

class DynamicDelaunay {
   public:
    enum class Where { Inside, OnEdge, OnVertex, Outside };
    struct Loc {
        Where where;
        i32 he;  // Inside: a half-edge of the triangle; OnEdge: the half-edge holding q;
                 // OnVertex: a half-edge starting at the vertex
    };

    std::vector<Pt> P;       // every vertex ever created (deleted ones keep their slot)
    Mesh m;                  // triangle slots; dead ones are listed in free_
    std::vector<i32> vhe;    // a half-edge starting at each live vertex, -1 otherwise
    std::vector<char> dead;  // per triangle slot

    DynamicDelaunay(std::vector<Pt> pts, Mesh mesh) : P(std::move(pts)), m(std::move(mesh)) {
        vhe.assign(P.size(), -1);
        for (i32 e = 0; e < i32(m.tri.size()); ++e) vhe[m.tri[e]] = e;
        dead.assign(m.tri.size() / 3, 0);
    }

    i32 add_point(Pt p) {
        P.push_back(p);
        vhe.push_back(-1);
        return i32(P.size()) - 1;
    }

    // Visibility walk from the triangle of half-edge `start` towards q.  In a
    // Delaunay triangulation this walk cannot cycle; the step bound is a guard.
    Loc locate(Pt q, i32 start) const {
        i32 t = start / 3;
        const i64 limit = 4 * i64(m.tri.size()) + 16;
        for (i64 step = 0;; ++step) {
            if (step > limit) throw std::logic_error("pmcdt: point location did not terminate");
            bool moved = false;
            for (i32 k = 0; k < 3; ++k) {
                const i32 e = 3 * t + i32((k + step) % 3);
                if (orient(P[m.tri[e]], P[m.tri[next_he(e)]], q) < 0) {
                    if (m.opp[e] < 0) return {Where::Outside, e};
                    t = m.opp[e] / 3;
                    moved = true;
                    break;
                }
            }
            if (!moved) break;
        }
        i32 zero[3], nz = 0;
        for (i32 k = 0; k < 3; ++k) {
            const i32 e = 3 * t + k;
            if (orient(P[m.tri[e]], P[m.tri[next_he(e)]], q) == 0) zero[nz++] = e;
        }
        if (nz == 0) return {Where::Inside, 3 * t};
        if (nz == 1) return {Where::OnEdge, zero[0]};
        // Two edges through q: q is their common vertex.
        const i32 e = next_he(zero[0]) == zero[1] ? zero[1] : zero[0];
        return {Where::OnVertex, e};
    }

    bool on_hull(i32 v) const {
        const i32 h0 = vhe[v];
        i32 h = h0;
        do {
            if (m.opp[h] < 0 || m.opp[prev_he(h)] < 0) return true;
            h = m.opp[prev_he(h)];
        } while (h != h0);
        return false;
    }

    bool has_edge(i32 u, i32 v) const {
        const i32 h0 = vhe[u];
        if (h0 < 0) return false;
        i32 h = h0;
        for (;;) {  // counter-clockwise around u
            if (m.tri[next_he(h)] == v || m.tri[prev_he(h)] == v) return true;
            const i32 g = m.opp[prev_he(h)];
            if (g < 0) break;
            h = g;
            if (h == h0) return false;
        }
        h = h0;
        for (;;) {  // hit the hull: clockwise from the start
            const i32 o = m.opp[h];
            if (o < 0) return false;
            h = next_he(o);
            if (m.tri[next_he(h)] == v || m.tri[prev_he(h)] == v) return true;
        }
    }

    // Inserts vertex v (P[v] already set) at the location found by locate().
    // `on_flip(a, b)` is told about every edge a-b that a flip removes.
    template <class OnFlip>
    void insert(i32 v, Loc loc, OnFlip&& on_flip) {
        if (loc.where == Where::Inside) insert_in_triangle(v, loc.he / 3);
        else if (loc.where == Where::OnEdge) insert_on_edge(v, loc.he);
        else throw std::logic_error("pmcdt: insert at a vertex or outside the hull");
        // Lawson flips: stack_ holds edges whose apex is v.
        while (!stack_.empty()) {
            const i32 e = stack_.back();
            stack_.pop_back();
            const i32 o = m.opp[e];
            if (o < 0) continue;
            const i32 a = m.tri[e], b = m.tri[next_he(e)], q = m.tri[prev_he(e)];
            const i32 d = m.tri[prev_he(o)];
            if (!incircle_perturbed(P[a], P[b], P[q], P[d])) continue;
            flip(e, on_flip);
            stack_.push_back(e);
            stack_.push_back(next_he(o));
        }
    }

    // Deletes the interior vertex p: flips its edges away until it has degree
    // 3, merges its three triangles, and restores the Delaunay property.
    // Returns false (and changes nothing) for a hull vertex.
    bool remove(i32 p) {
        if (on_hull(p)) return false;
        touched_.clear();
        for (;;) {
            // The outgoing half-edges of p, counter-clockwise.
            ring_.clear();
            const i32 h0 = vhe[p];
            i32 h = h0;
            do {
                ring_.push_back(h);
                h = m.opp[prev_he(h)];
            } while (h != h0);
            if (ring_.size() <= 3) break;
            bool flipped = false;
            for (const i32 hh : ring_) {
                const i32 o = m.opp[hh];
                const i32 x = m.tri[next_he(hh)], y = m.tri[prev_he(hh)], z = m.tri[prev_he(o)];
                // Quad p, z, x, y: the flip needs it strictly convex at x and at p.
                if (orient(P[z], P[x], P[y]) > 0 && orient(P[y], P[p], P[z]) > 0) {
                    touched_.push_back(hh / 3);
                    touched_.push_back(o / 3);
                    flip(hh, [](i32, i32) {});
                    flipped = true;
                    break;
                }
            }
            if (!flipped) {  // cannot happen for a vertex of degree > 3; restore and give up
                relegalize_touched();
                return false;
            }
        }
        const i32 h1 = ring_[0], h2 = ring_[1], h3 = ring_[2];
        const i32 x1 = m.tri[next_he(h1)], x2 = m.tri[next_he(h2)], x3 = m.tri[next_he(h3)];
        const i32 o1 = m.opp[next_he(h1)], o2 = m.opp[next_he(h2)], o3 = m.opp[next_he(h3)];
        const i32 t = h1 / 3;
        m.tri[3 * t] = x1;
        m.tri[3 * t + 1] = x2;
        m.tri[3 * t + 2] = x3;
        m.link(3 * t, o1);
        m.link(3 * t + 1, o2);
        m.link(3 * t + 2, o3);
        for (const i32 h : {h2, h3}) {
            dead[h / 3] = 1;
            free_.push_back(h / 3);
        }
        for (i32 k = 0; k < 3; ++k) vhe[m.tri[3 * t + k]] = 3 * t + k;
        vhe[p] = -1;
        touched_.push_back(t);
        relegalize_touched();
        return true;
    }

    // Live triangles (slots not freed), as flat vertex triples.
    template <class F>
    void for_each_triangle(F&& f) const {
        for (i32 t = 0; t < i32(dead.size()); ++t)
            if (!dead[t]) f(m.tri[3 * t], m.tri[3 * t + 1], m.tri[3 * t + 2]);
    }

   private:
    std::vector<i32> stack_, free_, touched_, ring_;

    i32 new_triangle() {
        if (!free_.empty()) {
            const i32 t = free_.back();
            free_.pop_back();
            dead[t] = 0;
            return t;
        }
        dead.push_back(0);
        return m.add_triangle(0, 0, 0) / 3;
    }

    void set_triangle(i32 t, i32 a, i32 b, i32 c) {
        m.tri[3 * t] = a;
        m.tri[3 * t + 1] = b;
        m.tri[3 * t + 2] = c;
        vhe[a] = 3 * t;
        vhe[b] = 3 * t + 1;
        vhe[c] = 3 * t + 2;
    }

    template <class OnFlip>
    void flip(i32 e, OnFlip&& on_flip) {
        const i32 o = m.opp[e];
        on_flip(m.tri[e], m.tri[o]);
        m.flip(e);
        for (const i32 t : {e / 3, o / 3})
            for (i32 k = 0; k < 3; ++k) vhe[m.tri[3 * t + k]] = 3 * t + k;
    }

    void insert_in_triangle(i32 v, i32 t) {
        const i32 a = m.tri[3 * t], b = m.tri[3 * t + 1], c = m.tri[3 * t + 2];
        const i32 oa = m.opp[3 * t], ob = m.opp[3 * t + 1], oc = m.opp[3 * t + 2];
        const i32 t1 = new_triangle(), t2 = new_triangle();
        set_triangle(t, a, b, v);
        set_triangle(t1, b, c, v);
        set_triangle(t2, c, a, v);
        m.link(3 * t, oa);
        m.link(3 * t1, ob);
        m.link(3 * t2, oc);
        m.link(3 * t + 1, 3 * t1 + 2);   // b -> v with v -> b
        m.link(3 * t1 + 1, 3 * t2 + 2);  // c -> v with v -> c
        m.link(3 * t2 + 1, 3 * t + 2);   // a -> v with v -> a
        stack_.push_back(3 * t);
        stack_.push_back(3 * t1);
        stack_.push_back(3 * t2);
    }

    void insert_on_edge(i32 v, i32 e) {
        // Triangle (a, b, c) with e = a -> b; across it (b, a, d) with f = b -> a.
        const i32 f = m.opp[e];
        const i32 t = e / 3;
        const i32 a = m.tri[e], b = m.tri[next_he(e)], c = m.tri[prev_he(e)];
        const i32 obc = m.opp[next_he(e)], oca = m.opp[prev_he(e)];
        // (a, v, c) in slot t and (v, b, c) in t1.
        const i32 t1 = new_triangle();
        i32 ad = -1, db = -1, d = -1, u = -1, u1 = -1;
        if (f >= 0) {
            u = f / 3;
            d = m.tri[prev_he(f)];
            ad = m.opp[next_he(f)];
            db = m.opp[prev_he(f)];
            u1 = new_triangle();
        }
        set_triangle(t, a, v, c);
        set_triangle(t1, v, b, c);
        m.link(3 * t + 2, oca);         // c -> a
        m.link(3 * t1 + 1, obc);        // b -> c
        m.link(3 * t + 1, 3 * t1 + 2);  // v -> c with c -> v
        stack_.push_back(3 * t + 2);
        stack_.push_back(3 * t1 + 1);
        if (f >= 0) {
            // (b, v, d) in slot u and (v, a, d) in u1.
            set_triangle(u, b, v, d);
            set_triangle(u1, v, a, d);
            m.link(3 * u + 2, db);          // d -> b
            m.link(3 * u1 + 1, ad);         // a -> d
            m.link(3 * u + 1, 3 * u1 + 2);  // v -> d with d -> v
            m.link(3 * t, 3 * u1);          // a -> v with v -> a
            m.link(3 * t1, 3 * u);          // v -> b with b -> v
            stack_.push_back(3 * u + 2);
            stack_.push_back(3 * u1 + 1);
        } else {
            m.opp[3 * t] = -1;
            m.opp[3 * t1] = -1;
        }
    }

    // Lawson flips over every edge of the touched triangles until all are
    // locally Delaunay: from any triangulation this reaches the canonical one.
    void relegalize_touched() {
        for (const i32 t : touched_)
            if (!dead[t])
                for (i32 k = 0; k < 3; ++k) stack_.push_back(3 * t + k);
        while (!stack_.empty()) {
            const i32 e = stack_.back();
            stack_.pop_back();
            if (dead[e / 3]) continue;
            const i32 o = m.opp[e];
            if (o < 0) continue;
            const i32 a = m.tri[e], b = m.tri[next_he(e)], q = m.tri[prev_he(e)];
            const i32 d = m.tri[prev_he(o)];
            if (!incircle_perturbed(P[a], P[b], P[q], P[d])) continue;
            flip(e, [](i32, i32) {});
            stack_.push_back(e);
            stack_.push_back(next_he(e));
            stack_.push_back(o);
            stack_.push_back(next_he(o));
        }
        touched_.clear();
    }
};

}  // namespace pmcdt
