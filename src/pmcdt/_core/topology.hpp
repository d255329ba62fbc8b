// Topology of triangle lists: the sorted edge list (the order of the edge bits),
// the canonical triangle order and the regions between marked edges.
#pragma once

#include <cstddef>
#include <vector>

#include "csr.hpp"
#include "mesh.hpp"

namespace pmcdt {

using u8 = std::uint8_t;

// The undirected edges of a triangle list, (from, to) with from < to, sorted
// by (from, to).  n is the number of vertices.  Returns them flattened.
std::vector<i32> sorted_edges(const i32* tri, std::size_t n_triangles, i32 n);

// The same for a mesh with its opposite half-edges, reading each edge once.
std::vector<i32> sorted_edges(const Mesh& mesh, i32 n);

// CSR offsets of a sorted edge list by `from` (as from sorted_edges): the edges
// from v are start[v] .. start[v + 1].
inline std::vector<std::size_t> edge_offsets(const i32* edges, std::size_t n_edges,
                                             std::size_t n_nodes) {
    return bucket_offsets<std::size_t>(n_nodes, [&](auto&& add) {
        for (std::size_t e = 0; e < n_edges; ++e) add(std::size_t(edges[2 * e]));
    });
}

// The canonical triangle convention: each triangle (counter-clockwise) rotated
// to start at its smallest index, the triangles sorted.  smallest_first: the
// position (0, 1 or 2) of a triangle's smallest index.
inline int smallest_first(const i32* v) {
    return v[0] < v[1] ? (v[0] < v[2] ? 0 : 2) : (v[1] < v[2] ? 1 : 2);
}

// A triangle in the canonical order: its vertices from the smallest, its input index.
struct CanonicalRow {
    i32 a, b, c, t;
};
std::vector<CanonicalRow> canonical_rows(const std::vector<i32>& tri);

// Where each triangle t goes: place[t] = 3 * (its rank) + smallest_first(its vertices).
std::vector<i32> canonical_places(const std::vector<i32>& tri);

// Where half-edge 3t + i of a triangle list lands in the canonical order.
inline i32 moved_halfedge(i32 e, const std::vector<i32>& place) {
    const i32 p = place[std::size_t(e / 3)];
    return p - p % 3 + (e % 3 - p % 3 + 3) % 3;
}

// The triangles in the canonical order (`place` as from canonical_places).
std::vector<i32> normalized_triangles(const std::vector<i32>& tri, const std::vector<i32>& place);
std::vector<i32> normalized_triangles(const std::vector<i32>& tri);
void normalize_triangles(std::vector<i32>& tri);  // in place, no second copy of the rows

// Half-edge twins (-1 on the hull) renumbered for the canonical order.
std::vector<i32> normalized_twins(const std::vector<i32>& opp, const std::vector<i32>& place);

// Connected regions of triangles, separated by the marked edges.  `edges` are
// the sorted unique edges of the triangles (as from sorted_edges) and `marked`
// one flag per edge.  Regions are numbered in the canonical order of their
// first triangle (each triangle rotated to start at its smallest vertex, then
// sorted lexicographically), so the numbering depends only on the triangle set
// and the marks.  Returns the region of every input triangle.
std::vector<i32> label_regions(const i32* tri, std::size_t n_triangles, const i32* edges,
                               const u8* marked, std::size_t n_edges, i32 n_nodes,
                               i32* n_regions);

}  // namespace pmcdt
