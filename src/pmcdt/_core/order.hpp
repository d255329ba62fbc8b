// Node order of the compact profile: walk the map edges so that consecutive
// nodes are neighbours (docs/format.md does not depend on it: only the encoder
// needs an order, the decoder reads whatever order it gets).
#pragma once

#include <cstdint>
#include <vector>

namespace pmcdt {

// A permutation of the n nodes (xy: 2n coordinates) that follows the graph of
// `edges` (pairs, flattened): walk until every neighbour of the last node is
// visited, then jump to the unvisited node nearest to it that borders a
// visited node (the other branch of a junction), else to the nearest node of
// the nearest unvisited component (components tried by the distance of their
// bounding box, so a jump costs about the number of components).  Distances
// are exact squared distances; ties go to the smaller index.  Where the walk
// has a choice it takes a `prefer` edge first, then the smaller neighbour.  It
// starts at the first node (by index) whose degree is not 2, else the first on
// an edge; nodes on no edge come last, in index order.
std::vector<std::int64_t> boundary_walk(const std::int64_t* xy, std::int64_t n,
                                        const std::int64_t* edges, std::int64_t n_edges,
                                        const std::int64_t* prefer, std::int64_t n_prefer);

// The stream order: the n_original first nodes walked as boundary_walk does
// over the graph of their segments (each Steiner chain of `map_edges`
// contracted into the segment it splits), each segment's Steiner points right
// after the later of its endpoints, ordered from the earlier one, the segment
// between two consecutive originals first; Steiner points on no such chain
// last, in index order.
std::vector<std::int64_t> stream_order(const std::int64_t* xy, std::int64_t n,
                                       std::int64_t n_original,
                                       const std::int64_t* map_edges, std::int64_t n_edges,
                                       const std::int64_t* prefer, std::int64_t n_prefer);

}  // namespace pmcdt
