// Canonicalisation of an arbitrary triangulation of a point set: validate it
// exactly, then Lawson-flip with the canonical in-circle test until every edge
// is locally Delaunay.  A triangulation whose edges are all locally Delaunay
// under a consistent perturbation is the unique canonical one, so a client
// built on any Delaunay library (scipy, Triangle, delaunator) lands on exactly
// the triangles of pmcdt.delaunay.
#include "canonicalize.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "csr.hpp"

namespace pmcdt {

namespace {

std::string S(i64 v) { return std::to_string(v); }

std::string tri_str(const std::vector<i32>& tri, i32 t) {
    return "triangle " + S(t) + " (" + S(tri[3 * t]) + ", " + S(tri[3 * t + 1]) + ", " +
           S(tri[3 * t + 2]) + ")";
}

[[noreturn]] void invalid(const std::string& what) {
    throw std::invalid_argument("not a triangulation of the points: " + what);
}

// The convex hull as a successor map over vertices, every point on the hull
// boundary included (collinear ones too), counter-clockwise.  Andrew's
// monotone chain, keeping points on the hull edges.  Also returns twice its area.
std::vector<i32> hull_successor(const std::vector<Pt>& P, i128& twice_area) {
    const i32 n = i32(P.size());
    std::vector<i32> idx(n);
    for (i32 i = 0; i < n; ++i) idx[i] = i;
    std::sort(idx.begin(), idx.end(), [&](i32 a, i32 b) { return lex_less(P[a], P[b]); });
    std::vector<i32> h;
    h.reserve(2 * std::size_t(n));
    auto chain = [&](auto begin, auto end) {
        const std::size_t base = h.size();
        for (auto it = begin; it != end; ++it) {
            // Pop only strict right turns: collinear boundary points stay.
            while (h.size() >= base + 2 && orient(P[h[h.size() - 2]], P[h.back()], P[*it]) < 0)
                h.pop_back();
            h.push_back(*it);
        }
        h.pop_back();  // the last point starts the other chain
    };
    chain(idx.begin(), idx.end());
    chain(idx.rbegin(), idx.rend());
    std::vector<i32> succ(n, -1);
    twice_area = 0;
    for (std::size_t j = 0; j < h.size(); ++j) {
        const i32 a = h[j], b = h[(j + 1) % h.size()];
        succ[a] = b;
        twice_area += i128(P[a].x) * P[b].y - i128(P[b].x) * P[a].y;
    }
    return succ;
}

// Fills mesh.opp by matching each half-edge a -> b with b -> a.
void match_halfedges(Mesh& mesh, i32 n) {
    const i32 m = i32(mesh.tri.size());
    // Half-edges by their first vertex.
    const Csr<i32> from(std::size_t(n), [&](auto&& add) {
        for (i32 e = 0; e < m; ++e) add(std::size_t(mesh.tri[e]), e);
    });
    const std::vector<i32>& start = from.start;
    const std::vector<i32>& out = from.items;
    mesh.opp.assign(m, -1);
    for (i32 e = 0; e < m; ++e) {
        const i32 a = mesh.tri[e], b = mesh.tri[next_he(e)];
        for (i32 j = start[a]; j < start[a + 1]; ++j) {
            const i32 f = out[j];
            if (f != e && mesh.tri[next_he(f)] == b)
                invalid("edge (" + S(a) + ", " + S(b) + ") runs the same way in " +
                        tri_str(mesh.tri, std::min(e, f) / 3) + " and " +
                        tri_str(mesh.tri, std::max(e, f) / 3) + ": triangles overlap");
        }
        for (i32 j = start[b]; j < start[b + 1]; ++j) {
            const i32 f = out[j];
            if (mesh.tri[next_he(f)] == a) {
                mesh.opp[e] = f;
                break;
            }
        }
    }
}

void validate(const std::vector<Pt>& P, Mesh& mesh) {
    const i32 n = i32(P.size()), nt = mesh.n_triangles();
    i128 twice_area = 0;
    std::vector<char> used(n, 0);
    for (i32 t = 0; t < nt; ++t) {
        i32* v = &mesh.tri[3 * t];
        for (int k = 0; k < 3; ++k) {
            if (v[k] < 0 || v[k] >= n)
                invalid(tri_str(mesh.tri, t) + " has vertex index " + S(v[k]) +
                        " outside [0, " + S(n) + ")");
            used[v[k]] = 1;
        }
        i64 o = orient(P[v[0]], P[v[1]], P[v[2]]);
        if (o == 0) invalid(tri_str(mesh.tri, t) + " is degenerate (zero area)");
        if (o < 0) {  // accept clockwise input, as some libraries emit it
            std::swap(v[1], v[2]);
            o = -o;
        }
        twice_area += o;
    }
    for (i32 i = 0; i < n; ++i)
        if (!used[i]) invalid("point " + S(i) + " is not a vertex of any triangle");

    match_halfedges(mesh, n);
    i128 hull_twice_area = 0;
    const std::vector<i32> succ = hull_successor(P, hull_twice_area);
    i32 h = 0, boundary = 0;
    for (i32 v = 0; v < n; ++v) h += succ[v] >= 0;
    for (i32 e = 0; e < 3 * nt; ++e) {
        if (mesh.opp[e] >= 0) continue;
        ++boundary;
        const i32 a = mesh.tri[e], b = mesh.tri[next_he(e)];
        if (succ[a] != b)
            invalid("edge (" + S(a) + ", " + S(b) + ") of " + tri_str(mesh.tri, e / 3) +
                    " has no neighbour but is not an edge of the convex hull (a hole, a gap or a "
                    "missing triangle)");
    }
    if (boundary != h)
        invalid("the triangles' boundary has " + S(boundary) + " edges, the convex hull " + S(h));
    if (twice_area != hull_twice_area)
        invalid("the triangles' total area differs from the convex hull's: they overlap");
    if (nt != 2 * n - h - 2)
        invalid(S(nt) + " triangles, a triangulation of these points has " + S(2 * n - h - 2));
}

}  // namespace

Mesh canonicalize(const std::vector<Pt>& P, std::vector<i32> triangles) {
    Mesh mesh;
    mesh.tri = std::move(triangles);
    // No triangles is the triangulation only of fewer than three or collinear points.
    if (mesh.tri.empty()) {
        for (std::size_t i = 2; i < P.size(); ++i)
            if (orient(P[0], P[1], P[i]) != 0)
                invalid("point 0 is not a vertex of any triangle (no triangles given)");
        return mesh;
    }
    validate(P, mesh);

    std::vector<i32> stack;
    stack.reserve(mesh.tri.size());
    for (i32 e = 0; e < i32(mesh.tri.size()); ++e)
        if (mesh.opp[e] > e) stack.push_back(e);
    mesh.legalize(P, stack, Legalize::All);
    return mesh;
}

}  // namespace pmcdt
