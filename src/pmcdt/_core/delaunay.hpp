// Canonical Delaunay triangulation of distinct grid points (DESIGN.md section 3).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"

namespace pmcdt {

// Triangulates P (distinct points, coordinates in [0, 2^30)).  Returns the
// mesh over the indices of P; empty when fewer than three points or all are
// collinear.  Throws std::invalid_argument naming the first duplicate pair.
Mesh delaunay_mesh(const std::vector<Pt>& P);

// The undirected edges of a triangle list, (from, to) with from < to, sorted
// by (from, to).  n is the number of vertices.  Returns them flattened.
std::vector<i32> sorted_edges(const i32* tri, std::size_t n_triangles, i32 n);

// The same for a mesh with its opposite half-edges, reading each edge once.
std::vector<i32> sorted_edges(const Mesh& mesh, i32 n);

}  // namespace pmcdt
