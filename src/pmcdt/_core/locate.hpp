// A dynamic canonical Delaunay triangulation: point location, insertion of a
// point inside a triangle or on an edge, and deletion of an interior vertex,
// each followed by Lawson flips with the canonical in-circle test.
//
// The canonical triangulation of a point set is unique (docs/design.md), so
// after every operation the mesh is exactly delaunay_mesh() of the live
// points, whatever the history: deleting a vertex and inserting it again gives
// back the same triangles.  The conformer relies on that to undo a deletion.
// Adjacency (vhe, free slots) is kept by the Mesh itself.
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

    std::vector<Pt> P;  // every vertex ever created (deleted ones keep their slot)
    Mesh m;

    DynamicDelaunay(std::vector<Pt> pts, Mesh mesh) : P(std::move(pts)), m(std::move(mesh)) {
        m.index_vertices(i32(P.size()));
    }

    i32 add_point(Pt p) {
        P.push_back(p);
        m.vhe.push_back(-1);
        return i32(P.size()) - 1;
    }

    const std::vector<i32>& vhe() const { return m.vhe; }
    bool has_edge(i32 u, i32 v) const { return m.has_edge(u, v); }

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

    // Inserts vertex v (P[v] already set) at the location found by locate().
    // `on_flip(a, b)` is told about every edge a-b that a flip removes.
    template <class OnFlip>
    void insert(i32 v, Loc loc, OnFlip&& on_flip) {
        if (loc.where == Where::Inside) m.split_triangle(loc.he / 3, v, stack_);
        else if (loc.where == Where::OnEdge) m.split_edge(loc.he, v, stack_);
        else throw std::logic_error("pmcdt: insert at a vertex or outside the hull");
        m.legalize(P, stack_, Legalize::Apex, [](i32) { return false; },
                   [&](i32 e) { on_flip(m.tri[e], m.tri[m.opp[e]]); });
    }

    // Deletes the interior vertex p: flips its edges away until it has degree
    // 3, merges its three triangles, and restores the Delaunay property.
    // Returns false (and changes nothing) for a hull vertex.
    bool remove(i32 p) {
        if (m.on_hull(p)) return false;
        touched_.clear();
        for (;;) {
            // The outgoing half-edges of p, counter-clockwise.
            ring_.clear();
            const i32 h0 = m.vhe[p];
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
                    m.flip(hh);
                    flipped = true;
                    break;
                }
            }
            if (!flipped) {  // cannot happen for a vertex of degree > 3; restore and give up
                relegalize_touched();
                return false;
            }
        }
        touched_.push_back(m.remove_degree3(p, ring_[0], ring_[1], ring_[2]));
        relegalize_touched();
        return true;
    }

    // Live triangles (slots not freed), as flat vertex triples.
    template <class F>
    void for_each_triangle(F&& f) const {
        m.for_each_triangle(f);
    }

   private:
    std::vector<i32> stack_, touched_, ring_;

    // Lawson flips over every edge of the touched triangles until all are
    // locally Delaunay: from any triangulation this reaches the canonical one.
    void relegalize_touched() {
        for (const i32 t : touched_)
            if (!m.is_dead(t))
                for (i32 k = 0; k < 3; ++k) stack_.push_back(3 * t + k);
        m.legalize(P, stack_, Legalize::All);
        touched_.clear();
    }
};

}  // namespace pmcdt
