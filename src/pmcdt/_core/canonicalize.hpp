// Canonicalisation of any valid triangulation of a point set.
#pragma once

#include <vector>

#include "mesh.hpp"

namespace pmcdt {

// Validates `triangles` (flattened, 3 per triangle) as a triangulation of the
// convex hull of P using every point, then Lawson-flips it into the canonical
// Delaunay triangulation.  Clockwise input triangles are accepted and returned
// counter-clockwise.  Throws std::invalid_argument naming the offending
// triangle, edge or point when it is not a triangulation.
Mesh canonicalize(const std::vector<Pt>& P, std::vector<i32> triangles);

}  // namespace pmcdt
