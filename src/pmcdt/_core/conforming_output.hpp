// The conformer's results: the refined triangulation with its chains, and the
// short path of a budget of 0 (no Steiner point anywhere).
#pragma once

#include <vector>

#include "conforming.hpp"
#include "conforming_chains.hpp"
#include "locate.hpp"

namespace pmcdt {

// Inputs first, then the live Steiner points (renumbered in creation order);
// the canonical triangles, normalized; the chains; the segments marked in
// `constrained` (their chains are then still to be forced: apply_constraints).
ConformingResult chains_result(const DynamicDelaunay& dt, const Chains& chains,
                               const std::vector<char>& constrained, i64 inserted);

// A budget of 0: the segments that are Delaunay edges (`on_mesh`) are their own
// chains, the others constraints, forced into m = delaunay_mesh(P).  What the
// refinement and apply_constraints give for that budget, without refining.
ConformingResult without_steiner(const std::vector<Pt>& P, Mesh m, const std::vector<i32>& seg,
                                 const std::vector<char>& on_mesh);

}  // namespace pmcdt
