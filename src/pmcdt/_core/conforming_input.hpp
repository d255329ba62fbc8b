// The conformer's input checks, on the Delaunay triangulation it starts from:
// a faster equivalent of validate_pslg for points already triangulated.
#pragma once

#include <vector>

#include "csr.hpp"
#include "mesh.hpp"

namespace pmcdt {

// The segments at each of the n points (CSR); the indices must have been checked.
Csr<i32> segment_incidence(i32 n, const std::vector<i32>& seg);

// Per segment: is it an edge of m (vertex index kept)?
std::vector<char> delaunay_segments(const Mesh& m, const std::vector<i32>& seg);

// Throws std::invalid_argument naming the fault, as validate_pslg does, when a
// segment has a point on its interior or two segments cross.  m is the
// Delaunay triangulation of the distinct points P (not empty), `on_mesh` is
// delaunay_segments(m, seg), `incidence` is segment_incidence.
void check_segments_on_mesh(const std::vector<Pt>& P, const Mesh& m, const std::vector<i32>& seg,
                            const Csr<i32>& incidence, const std::vector<char>& on_mesh);

}  // namespace pmcdt
