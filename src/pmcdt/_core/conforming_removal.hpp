// The conformer's removal pass: after the refinement, every Steiner point whose
// two pieces can merge into one Delaunay edge is deleted again (the quad of
// the merged piece must stay empty).
#pragma once

#include <vector>

#include "conforming_index.hpp"
#include "locate.hpp"

namespace pmcdt {

// Would u-v be a Delaunay edge once p (between u and v on a chain) is deleted?
// Exact, on p's star alone; `ring` receives p's link vertices.
bool removable(const DynamicDelaunay& dt, i32 p, i32 u, i32 v, std::vector<i32>& ring);

// Deletes every Steiner point of `chains` that can go, keeping dt canonical and
// the index current.
void removal_pass(DynamicDelaunay& dt, Chains& chains, PieceIndex& index);

}  // namespace pmcdt
