// A triangulation as flat half-edge arrays (the delaunator layout).
//
// Triangle t owns half-edges 3t, 3t+1, 3t+2.  Half-edge e starts at vertex
// tri[e] and ends at tri[next(e)]; the triangle is counter-clockwise, so its
// interior lies to the left of each of its half-edges.  opp[e] is the
// half-edge running the other way along the same edge in the neighbouring
// triangle, or -1 on the convex hull.
#pragma once

#include <cstdint>
#include <vector>

#include "predicates.hpp"

namespace pmcdt {

using i32 = std::int32_t;

inline i32 next_he(i32 e) { return e % 3 == 2 ? e - 2 : e + 1; }
inline i32 prev_he(i32 e) { return e % 3 == 0 ? e + 2 : e - 1; }

struct Mesh {
    std::vector<i32> tri;  // vertex at the start of each half-edge
    std::vector<i32> opp;  // opposite half-edge, -1 on the hull

    i32 n_triangles() const { return i32(tri.size() / 3); }

    void link(i32 a, i32 b) {
        opp[a] = b;
        if (b >= 0) opp[b] = a;
    }

    // Appends the triangle (a, b, c); its half-edges start at a, b and c.
    i32 add_triangle(i32 a, i32 b, i32 c) {
        const i32 t = i32(tri.size());
        tri.push_back(a);
        tri.push_back(b);
        tri.push_back(c);
        opp.push_back(-1);
        opp.push_back(-1);
        opp.push_back(-1);
        return t;
    }

    // Flips the edge of half-edge e0 (a -> b, in triangle (a, b, c)) whose
    // opposite f0 (b -> a) lies in triangle (b, a, d).  The quadrilateral
    // a, d, b, c must be strictly convex.  Afterwards the triangles occupying
    // the same slots are (d, b, c) and (c, a, d):
    //
    //   e0: d -> b   e1: b -> c (kept)   e2: c -> d (new diagonal)
    //   f0: c -> a   f1: a -> d (kept)   f2: d -> c (new diagonal)
    //
    // Two outer half-edges change slot (d -> b moves to e0, c -> a to f0).  When
    // one of them lies on the hull, `on_hull_move(vertex, new_slot)` is called
    // so that a caller indexing the hull by half-edge can follow it.
    template <class OnHullMove>
    void flip(i32 e0, OnHullMove&& on_hull_move) {
        const i32 f0 = opp[e0];
        const i32 e2 = prev_he(e0), f2 = prev_he(f0);
        const i32 c = tri[e2], d = tri[f2];
        const i32 oe2 = opp[e2], of2 = opp[f2];
        tri[e0] = d;
        tri[f0] = c;
        link(e0, of2);
        link(f0, oe2);
        link(e2, f2);
        if (of2 < 0) on_hull_move(d, e0);
        if (oe2 < 0) on_hull_move(c, f0);
    }

    void flip(i32 e0) {
        flip(e0, [](i32, i32) {});
    }

    // Restores the Delaunay property around a newly inserted vertex by Lawson
    // flips.  `stack` holds half-edges whose triangle has the new vertex as its
    // apex (the vertex opposite the half-edge); those are the only edges that
    // can fail the in-circle test.  A flip replaces the edge by one that ends
    // at the apex, and the two edges of the new triangles opposite the apex
    // join the stack.  Every flip lowers the lifted surface, so this ends.
    template <class OnHullMove>
    void legalize(const std::vector<Pt>& P, std::vector<i32>& stack, OnHullMove&& on_hull_move) {
        while (!stack.empty()) {
            const i32 e = stack.back();
            stack.pop_back();
            const i32 o = opp[e];
            if (o < 0) continue;  // hull edge: nothing on the other side
            const i32 a = tri[e], b = tri[next_he(e)], q = tri[prev_he(e)];
            const i32 d = tri[prev_he(o)];
            if (!incircle_perturbed(P[a], P[b], P[q], P[d])) continue;
            flip(e, on_hull_move);
            stack.push_back(e);           // d -> b, opposite q
            stack.push_back(next_he(o));  // a -> d, opposite q
        }
    }
};

}  // namespace pmcdt
