// Context-modelled coders of the compact stream profile (docs/format.md).
// Each is a pure function of its inputs, and each decoder derives its contexts
// only from what it has already decoded (or from the triangulation, which the
// decoder rebuilds before it reads any edge bit).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"

namespace pmcdt {

using u8 = std::uint8_t;

// Nodes in stream order: a flag per node (Steiner point or original vertex)
// and the coordinates as deltas from the previous node, for a stream of format
// version 2.`minor`: from 2.4 (kNodeModeMinor) a mode decision first and the
// integers by size class or, when smaller, Elias-gamma; before it Elias-gamma.
constexpr int kNodeModeMinor = 4;
std::vector<u8> encode_nodes(const std::int64_t* xy, const u8* steiner, std::size_t n, int minor);
void decode_nodes(const u8* data, std::size_t size, std::size_t n, int minor, std::int64_t* xy,
                  u8* steiner);

// One bit per canonical edge (sorted by (from, to), from < to): is it a map edge?
// `known` flags the constraint edges, whose bit is 1 and not coded.
std::vector<u8> encode_edge_bits(const i32* edges, const u8* bits, std::size_t n_edges,
                                 const u8* steiner, std::size_t n_nodes, const u8* known);
std::vector<u8> decode_edge_bits(const u8* data, std::size_t size, const i32* edges,
                                 std::size_t n_edges, const u8* steiner, std::size_t n_nodes,
                                 const u8* known);

// Constraint edges (sorted (from, to) pairs, from < to, none of them an edge of
// the Delaunay triangulation `edges` of the nodes, sorted as from sorted_edges).
std::vector<u8> encode_constraints(const i32* cons, std::size_t n_cons, const i32* edges,
                                   std::size_t n_edges, std::size_t n_nodes);
// Returns the n_cons pairs flat: the consecutive ones (i, i + 1) first, in
// order, then the others in order.
std::vector<i32> decode_constraints(const u8* data, std::size_t size, std::size_t n_cons,
                                    const i32* edges, std::size_t n_edges, std::size_t n_nodes);

// Feature index per region (-1: no feature), in canonical region order.
std::vector<u8> encode_regions(const std::int64_t* feature, std::size_t n_regions);
std::vector<std::int64_t> decode_regions(const u8* data, std::size_t size, std::size_t n_regions);

}  // namespace pmcdt
