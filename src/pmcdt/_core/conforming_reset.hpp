// The conformer's resets: a piece that found no usable split point has its
// segment, and the segments owning Steiner points near it, reset to their two
// endpoints (as far as deletions keep every quad empty) and conformed again
// with shells and midpoints only.  Blocking Steiner points placed by
// projection break the symmetry that concentric shells rely on near small
// angles; this restores it.
#pragma once

#include <vector>

#include "conforming_index.hpp"
#include "locate.hpp"

namespace pmcdt {

// The segments owning Steiner points near piece (u, v) of segment s (within 3
// cells of it, at most 3 lengths of s off its line) and s itself, sorted.
std::vector<i32> segments_near(const std::vector<Pt>& P, const Chains& chains,
                               const PieceIndex& index, i32 s, i32 u, i32 v);

// Deletes the Steiner points of segment t that can go (a hull vertex stays, as
// does one whose deletion would leave a vertex between the merged piece and the
// segment) and registers t's pieces again.  Deletions only add edges, so no
// other piece is flipped away.
void reset_chain(DynamicDelaunay& dt, Chains& chains, PieceIndex& index, i32 t);

}  // namespace pmcdt
