// Noding polygon rings on the integer grid: exact splitting when every
// crossing lies on a grid point, else snap rounding (docs/planar-build.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "predicates.hpp"

namespace pmcdt {

// A directed ring segment: the feature lies on its left.
struct DirSeg {
    Pt a, b;
    std::int32_t feature;
    bool moved = false;  // a fragment of a segment that snap rounding moved
};

// The noded segment graph: distinct points sorted lexicographically, distinct
// edges (a < b, sorted), and per edge the winding delta of every feature whose
// rings run along it: w = (runs a -> b) - (runs b -> a), in CSR form
// (edge_off[e] .. edge_off[e + 1] index delta_feature / delta_w; zero deltas left out).
struct Noded {
    std::vector<Pt> points;
    std::vector<std::int32_t> edges;  // flattened pairs
    std::vector<std::int64_t> edge_off;
    std::vector<std::int32_t> delta_feature, delta_w;
    std::vector<char> moved;  // per edge: carries a fragment that snap rounding moved
    bool snapped = false;     // snap rounding was needed, else exact
};

// Nodes the segments: first exactly (split at every point lying on a segment;
// kept when every proper crossing is a grid point), else by snap rounding
// (every vertex and rounded crossing is a hot pixel, each segment is routed
// through the centres of the hot pixels whose closed unit square it meets,
// repeated on the fragments until nothing changes).  Throws std::runtime_error
// if that does not settle (never seen).  `snap` forces snap rounding (a tile of
// a map whose noding needed it elsewhere is noded alike).
Noded node_segments(std::vector<DirSeg> segs, bool snap = false);

}  // namespace pmcdt
