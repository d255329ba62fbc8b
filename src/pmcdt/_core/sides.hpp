// Labels of triangles from labelled directed edges: the regions between the given edges,
// each taking the label its bounding edges give it on their sides.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pmcdt {

// Label of every triangle of `tri` (n_triangles rows of 3 vertex indices < n_nodes): the
// triangles joined across edges that are none of the `n_pairs` directed pairs form regions;
// pair k (a -> b) gives the triangle left of a -> b the label left[k], the one right of it
// right[k].  A region no pair reaches gets -1.  Pairs that are no edge of the triangulation
// are ignored.  Throws std::invalid_argument naming both labels when one region gets two.
std::vector<std::int64_t> side_labels(const std::int32_t* tri, std::size_t n_triangles,
                                      std::int32_t n_nodes, const std::int64_t* pairs,
                                      const std::int64_t* left, const std::int64_t* right,
                                      std::size_t n_pairs);

}  // namespace pmcdt
