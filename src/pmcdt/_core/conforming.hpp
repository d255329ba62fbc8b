// Conforming Delaunay triangulation of a planar straight-line graph on the
// integer grid (docs/design.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "mesh.hpp"
#include "pslg.hpp"  // validate_pslg

namespace pmcdt {

struct ConformingOptions {
    std::int64_t max_steiner = -1;  // explicit bound on work; -1: 16 (N + S) + 4096
    bool remove_pass = true;        // try removing every Steiner point again
    bool verify = false;            // check every guarantee exactly, throw if one fails
    bool project = true;            // split at the projection of the worst blocking vertex
    double small_angle = 0.017453292519943295;  // 1 degree: segments meeting another at a smaller angle
                                    // are split at shells / midpoints only
    double fan_angle = 0.17453292519943295;  // 10 degrees: as are segments in a fan of three or more
                                    // at one vertex with consecutive gaps below this
    double shell_from = 1.0 / 3;    // the shells around a thin wedge's apex split a piece at the
    double shell_to = 2.0 / 3;      // coarsest dyadic radius between these fractions of it
    std::int64_t budget = -1;       // Steiner points allowed per segment; beyond, the segment
                                    // stays an explicit constraint.  -1: conform every segment
    std::vector<std::int64_t> segment_budget;  // if not empty: the budget of each segment
                                               // (-1: conform it), instead of `budget`
};

struct ConformingResult {
    std::vector<Pt> points;              // inputs first, then the Steiner points
    std::vector<i32> triangles;          // canonical Delaunay triangles, each starting at its
                                         // smallest index, sorted
    std::vector<i32> chain_offsets;      // S + 1
    std::vector<i32> chain_nodes;        // CSR node chains, first to second endpoint
    std::vector<i32> steiner_segment;    // K
    std::vector<i32> constrained;        // segments kept as explicit constraints (sorted); then
                                         // `triangles` is the canonical constrained Delaunay
                                         // triangulation with those segments
    std::int64_t inserted = 0;           // Steiner points inserted before the removal pass
};

// Every segment (seg[2i], seg[2i+1]) becomes a chain of Delaunay edges.
// Throws std::invalid_argument for invalid input and std::runtime_error naming
// the segment when a segment cannot be conformed on the grid or the work
// bound is exceeded.
ConformingResult conforming_mesh(const std::vector<Pt>& P, const std::vector<i32>& seg,
                                 const ConformingOptions& opt);

// Checks the guarantees of a result exactly; throws std::runtime_error naming
// the first failure.  `n_input` is the number of input points.
void verify_conforming(const ConformingResult& r, const std::vector<i32>& seg, i32 n_input);

}  // namespace pmcdt
