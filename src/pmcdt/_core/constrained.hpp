// Canonical constrained Delaunay triangulation of grid points with constraint
// edges (docs/design.md).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"

namespace pmcdt {

// Canonical constrained Delaunay triangulation of P with the given constraint
// edges (pairs of vertex indices, flattened: constraint i joins
// constraints[2i] and constraints[2i+1]).
//
// Definition (normative): the unique triangulation of the convex hull of the
// points, using every point, containing every constraint as an edge, in which
// every non-constraint edge is locally Delaunay under the canonical perturbed
// in-circle test (incircle_perturbed, docs/design.md).  With no
// constraints it is delaunay_mesh(P), triangle for triangle.  It does not
// depend on the order of the points or of the constraints beyond relabelling
// (the triangle order included: the constraints are inserted in an order
// defined by their coordinates).  Every decision is an exact integer
// predicate.
//
// Returns the mesh (empty when fewer than three points or all collinear); if
// is_constraint_he is non-null it receives, per half-edge, 1 when that
// half-edge lies on a constraint.  Throws std::invalid_argument naming the
// constraint at fault: crossing another (both named), passing through a point
// (the point named), zero length, duplicate (both named), index out of range;
// and, from delaunay_mesh, naming duplicate points.
// Work done by the insertion, for tests that bound it: every count is summed
// over the constraints.
struct InsertionWork {
    std::int64_t probed = 0;   // triangles looked at around the ends to find the first crossed one
    std::int64_t crossed = 0;  // edges crossed by the constraints (in the mesh at their insertion)
    std::int64_t flips = 0;    // flips removing crossed edges
    std::int64_t legal = 0;    // Lawson flips restoring local Delaunayness afterwards
    std::int64_t tests = 0;    // in-circle tests retriangulating cavities directly
    std::int64_t fallbacks = 0;  // cavities left to the flips (a vertex hanging into them)
};

Mesh constrained_mesh(const std::vector<Pt>& P, const std::vector<i32>& constraints,
                      std::vector<char>* is_constraint_he = nullptr, InsertionWork* work = nullptr);

// The same in place, from M = delaunay_mesh(P): constrained_mesh is
// delaunay_mesh followed by this.  A decoder that has already built the
// Delaunay triangulation (to read constraints coded against its edges) saves
// building it twice.  M must be the canonical Delaunay triangulation of P
// (not checked); the errors are those of constrained_mesh.
void constrain_mesh(Mesh& M, const std::vector<Pt>& P, const std::vector<i32>& constraints,
                    std::vector<char>* is_constraint_he = nullptr, InsertionWork* work = nullptr);

}  // namespace pmcdt
