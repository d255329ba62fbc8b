// The parts of the conforming triangulation that run after the refinement:
// the constraint fall-back and the checks of a result.
#pragma once

#include <vector>

#include "conforming.hpp"

namespace pmcdt {

// The chain pieces of the segments marked in `cons`, flattened pairs.
std::vector<i32> constraint_edges(const ConformingResult& r, const std::vector<char>& cons);

// Makes the triangles of r the canonical constrained Delaunay triangulation of
// its points with the chains of r.constrained, turning into constraints (and
// dropping the Steiner points of) every segment whose chain crosses one.
void apply_constraints(ConformingResult& r, const std::vector<i32>& seg, i32 n_input);

// Every pair of consecutive chain nodes is an edge of the triangles (linear);
// throws std::runtime_error naming the first that is not.
void check_chain_edges(const ConformingResult& r);

}  // namespace pmcdt
