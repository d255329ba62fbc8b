// The triangulation data structure: flat half-edge arrays (the delaunator
// layout) that own every adjacency, and the one Lawson legalisation.
//
// Triangle t owns half-edges 3t, 3t+1, 3t+2.  Half-edge e starts at vertex
// tri[e] and ends at tri[next(e)]; the triangle is counter-clockwise, so its
// interior lies to the left of each of its half-edges.  opp[e] is the
// half-edge running the other way along the same edge in the neighbouring
// triangle, or -1 on the convex hull.  Once index_vertices() has run, vhe[v]
// is a half-edge leaving v (-1: v is in no triangle), kept valid by every
// operation below; slots freed by remove_degree3() are reused.
//
// Geometry enters only through predicates.hpp (orient, incircle_perturbed).
#pragma once

#include <cstdint>
#include <vector>

#include "predicates.hpp"

namespace pmcdt {

using i32 = std::int32_t;

inline i32 next_he(i32 e) { return e % 3 == 2 ? e - 2 : e + 1; }
inline i32 prev_he(i32 e) { return e % 3 == 0 ? e + 2 : e - 1; }

// What legalize() pushes after a flip.  Apex: every edge on the stack has the
// same new vertex opposite it (an insertion), so only the two edges of the new
// triangles facing it can fail.  All: the four outer edges of the quadrilateral
// (from an arbitrary triangulation, or after a deletion).
enum class Legalize { Apex, All };

struct Mesh {
    std::vector<i32> tri;   // vertex at the start of each half-edge
    std::vector<i32> opp;   // opposite half-edge, -1 on the hull
    std::vector<i32> vhe;   // a half-edge leaving each vertex (empty: not indexed)
    std::vector<char> dead;  // per triangle slot, freed by remove_degree3 (empty: none)
    std::vector<i32> free_slots;

    i32 n_triangles() const { return i32(tri.size() / 3); }
    bool is_dead(i32 t) const { return t < i32(dead.size()) && dead[t]; }

    void link(i32 a, i32 b) {
        opp[a] = b;
        if (b >= 0) opp[b] = a;
    }

    // vhe[v] := the last half-edge leaving v, for the n vertices.
    void index_vertices(i32 n) {
        vhe.assign(std::size_t(n), -1);
        for (i32 e = 0; e < i32(tri.size()); ++e) vhe[tri[e]] = e;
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
        if (!dead.empty()) dead.push_back(0);
        return t;
    }

    // A triangle slot, a freed one first; its contents are to be set.
    i32 new_slot() {
        if (free_slots.empty()) return add_triangle(0, 0, 0) / 3;
        const i32 t = free_slots.back();
        free_slots.pop_back();
        dead[t] = 0;
        return t;
    }

    void set_triangle(i32 t, i32 a, i32 b, i32 c) {
        tri[3 * t] = a;
        tri[3 * t + 1] = b;
        tri[3 * t + 2] = c;
        vhe[a] = 3 * t;
        vhe[b] = 3 * t + 1;
        vhe[c] = 3 * t + 2;
    }

    // Flips the edge of half-edge e0 (a -> b, in triangle (a, b, c)) whose
    // opposite f0 (b -> a) lies in triangle (b, a, d).  The quadrilateral
    // a, d, b, c must be strictly convex.  Afterwards the triangles occupying
    // the same slots are (d, b, c) and (c, a, d):
    //
    //   e0: d -> b   e1: b -> c (kept)   e2: c -> d (new diagonal)
    //   f0: c -> a   f1: a -> d (kept)   f2: d -> c (new diagonal)
    //
    // Two outer half-edges change slot: d -> b moves from f2 to e0, c -> a
    // from e2 to f0 (data kept per half-edge follows with carry_flip()).
    void flip(i32 e0) {
        const i32 f0 = opp[e0];
        const i32 e2 = prev_he(e0), f2 = prev_he(f0);
        const i32 c = tri[e2], d = tri[f2];
        const i32 oe2 = opp[e2], of2 = opp[f2];
        tri[e0] = d;
        tri[f0] = c;
        link(e0, of2);
        link(f0, oe2);
        link(e2, f2);
        if (!vhe.empty())
            for (const i32 t : {e0 / 3, f0 / 3})
                for (i32 k = 0; k < 3; ++k) vhe[tri[3 * t + k]] = 3 * t + k;
    }

    // Lawson flips with the canonical in-circle test from the half-edges on
    // `stack` until none is left (see Legalize for what follows a flip).  An edge
    // with is_fixed(e) is never flipped (a constraint); before each flip,
    // on_flip(e) is told about it.  Every flip lowers the lifted surface, so
    // this ends, and from any triangulation it reaches the canonical one.
    template <class Fixed, class OnFlip>
    void legalize(const std::vector<Pt>& P, std::vector<i32>& stack, Legalize sweep,
                  Fixed&& is_fixed, OnFlip&& on_flip) {
        while (!stack.empty()) {
            const i32 e = stack.back();
            stack.pop_back();
            const i32 o = opp[e];
            if (o < 0 || is_fixed(e)) continue;
            if (!incircle_perturbed(P[tri[e]], P[tri[next_he(e)]], P[tri[prev_he(e)]],
                                    P[tri[prev_he(o)]]))
                continue;
            on_flip(e);
            flip(e);
            stack.push_back(e);  // apex: d -> b, opposite the apex
            if (sweep == Legalize::All) stack.push_back(next_he(e));
            if (sweep == Legalize::All) stack.push_back(o);
            stack.push_back(next_he(o));  // apex: a -> d, opposite the apex
        }
    }

    void legalize(const std::vector<Pt>& P, std::vector<i32>& stack, Legalize sweep) {
        legalize(P, stack, sweep, [](i32) { return false; }, [](i32) {});
    }

    // Vertex v into triangle t: three triangles (slot t and two new ones); the
    // half-edges opposite v go onto `stack`.
    void split_triangle(i32 t, i32 v, std::vector<i32>& stack) {
        const i32 a = tri[3 * t], b = tri[3 * t + 1], c = tri[3 * t + 2];
        const i32 oa = opp[3 * t], ob = opp[3 * t + 1], oc = opp[3 * t + 2];
        const i32 t1 = new_slot(), t2 = new_slot();
        set_triangle(t, a, b, v);
        set_triangle(t1, b, c, v);
        set_triangle(t2, c, a, v);
        link(3 * t, oa);
        link(3 * t1, ob);
        link(3 * t2, oc);
        link(3 * t + 1, 3 * t1 + 2);   // b -> v with v -> b
        link(3 * t1 + 1, 3 * t2 + 2);  // c -> v with v -> c
        link(3 * t2 + 1, 3 * t + 2);   // a -> v with v -> a
        stack.push_back(3 * t);
        stack.push_back(3 * t1);
        stack.push_back(3 * t2);
    }

    // Vertex v onto the edge of half-edge e (a -> b, in (a, b, c); across it
    // (b, a, d), or the hull): two or four triangles; the half-edges opposite
    // v go onto `stack`.
    void split_edge(i32 e, i32 v, std::vector<i32>& stack) {
        const i32 f = opp[e];
        const i32 t = e / 3;
        const i32 a = tri[e], b = tri[next_he(e)], c = tri[prev_he(e)];
        const i32 obc = opp[next_he(e)], oca = opp[prev_he(e)];
        // (a, v, c) in slot t and (v, b, c) in t1.
        const i32 t1 = new_slot();
        i32 ad = -1, db = -1, d = -1, u = -1, u1 = -1;
        if (f >= 0) {
            u = f / 3;
            d = tri[prev_he(f)];
            ad = opp[next_he(f)];
            db = opp[prev_he(f)];
            u1 = new_slot();
        }
        set_triangle(t, a, v, c);
        set_triangle(t1, v, b, c);
        link(3 * t + 2, oca);         // c -> a
        link(3 * t1 + 1, obc);        // b -> c
        link(3 * t + 1, 3 * t1 + 2);  // v -> c with c -> v
        stack.push_back(3 * t + 2);
        stack.push_back(3 * t1 + 1);
        if (f >= 0) {
            // (b, v, d) in slot u and (v, a, d) in u1.
            set_triangle(u, b, v, d);
            set_triangle(u1, v, a, d);
            link(3 * u + 2, db);          // d -> b
            link(3 * u1 + 1, ad);         // a -> d
            link(3 * u + 1, 3 * u1 + 2);  // v -> d with d -> v
            link(3 * t, 3 * u1);          // a -> v with v -> a
            link(3 * t1, 3 * u);          // v -> b with b -> v
            stack.push_back(3 * u + 2);
            stack.push_back(3 * u1 + 1);
        } else {
            opp[3 * t] = -1;
            opp[3 * t1] = -1;
        }
    }

    // The interior vertex p of degree 3 (outgoing half-edges h1, h2, h3,
    // counter-clockwise) leaves: its three triangles become one, in slot
    // h1 / 3, which is returned; the other two slots are freed.
    i32 remove_degree3(i32 p, i32 h1, i32 h2, i32 h3) {
        const i32 x1 = tri[next_he(h1)], x2 = tri[next_he(h2)], x3 = tri[next_he(h3)];
        const i32 o1 = opp[next_he(h1)], o2 = opp[next_he(h2)], o3 = opp[next_he(h3)];
        const i32 t = h1 / 3;
        if (dead.empty()) dead.assign(tri.size() / 3, 0);
        set_triangle(t, x1, x2, x3);
        link(3 * t, o1);
        link(3 * t + 1, o2);
        link(3 * t + 2, o3);
        for (const i32 h : {h2, h3}) {
            dead[h / 3] = 1;
            free_slots.push_back(h / 3);
        }
        vhe[p] = -1;
        return t;
    }

    // Is u-v an edge?  (Visits the triangles around u.)
    bool has_edge(i32 u, i32 v) const {
        const i32 h0 = vhe[u];
        if (h0 < 0) return false;
        i32 h = h0;
        for (;;) {  // counter-clockwise around u
            if (tri[next_he(h)] == v || tri[prev_he(h)] == v) return true;
            const i32 g = opp[prev_he(h)];
            if (g < 0) break;
            h = g;
            if (h == h0) return false;
        }
        h = h0;
        for (;;) {  // hit the hull: clockwise from the start
            const i32 o = opp[h];
            if (o < 0) return false;
            h = next_he(o);
            if (tri[next_he(h)] == v || tri[prev_he(h)] == v) return true;
        }
    }

    bool on_hull(i32 v) const {
        const i32 h0 = vhe[v];
        i32 h = h0;
        do {
            if (opp[h] < 0 || opp[prev_he(h)] < 0) return true;
            h = opp[prev_he(h)];
        } while (h != h0);
        return false;
    }

    // Live triangles, as vertex triples.
    template <class F>
    void for_each_triangle(F&& f) const {
        for (i32 t = 0; t < n_triangles(); ++t)
            if (!is_dead(t)) f(tri[3 * t], tri[3 * t + 1], tri[3 * t + 2]);
    }
};

// Data kept per half-edge follows a flip of e0: call before Mesh::flip(e0).
// The outer half-edges at prev(opp(e0)) and prev(e0) move to e0 and opp(e0);
// the new diagonal, at both prev slots, gets `fresh`.
template <class T>
void carry_flip(const Mesh& m, std::vector<T>& data, i32 e0, T fresh) {
    const i32 f0 = m.opp[e0], e2 = prev_he(e0), f2 = prev_he(f0);
    data[e0] = data[f2];
    data[f0] = data[e2];
    data[e2] = data[f2] = fresh;
}

// The half-edges leaving one vertex, one per incident triangle: counter-
// clockwise from the start, then, when the vertex is on the hull, clockwise
// from the start.  next() returns -1 when done.
struct Star {
    i32 start, cur;
    bool cw = false, done = false;
    explicit Star(i32 s) : start(s), cur(s) {}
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

}  // namespace pmcdt
