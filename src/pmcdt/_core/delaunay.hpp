// Canonical Delaunay triangulation of distinct grid points (docs/design.md).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"
#include "topology.hpp"  // sorted_edges

namespace pmcdt {

// Triangulates P (distinct points, coordinates in [0, 2^30)).  Returns the
// mesh over the indices of P; empty when fewer than three points or all are
// collinear.  Throws std::invalid_argument naming the first duplicate pair.
Mesh delaunay_mesh(const std::vector<Pt>& P);

// The one duplicate-point error: "duplicate points: a and b are both (x, y)".
[[noreturn]] void throw_duplicate_points(const std::vector<Pt>& P, i32 a, i32 b);

// Throws it for the first duplicate pair (by coordinates), if any.
void check_distinct(const std::vector<Pt>& P);

}  // namespace pmcdt
