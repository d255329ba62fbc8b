// The planar map of polygon rings on the integer grid: noding, faces,
// features per face by winding numbers, the overlap rule, dissolve
// (docs/planar-build.md).
#pragma once

#include <cstdint>
#include <vector>

#include "mesh.hpp"
#include "planar_noding.hpp"

namespace pmcdt {

// The arrangement of directed ring segments (each feature's interior on the
// left): the noded graph and the fine faces (the faces of every noded segment)
// with the features covering each (positive winding number), found on the
// constrained Delaunay triangulation of the noded graph, which is dropped then
// (the largest part of the build's memory).
struct Arrangement {
    Noded N;
    std::int32_t F = 0;                    // fine faces
    std::vector<std::int32_t> left, right; // per noded segment: fine face left / right of a -> b
    std::vector<std::int64_t> fine_area2;  // twice the area of each fine face
    std::vector<double> fine_perimeter;    // edges with the same face on both sides left out
    std::vector<std::int64_t> cover_off;   // CSR: features covering each fine face
    std::vector<std::int32_t> cover_feature;
    std::vector<char> suspect;  // per fine face: next to an edge snap rounding moved
};

Arrangement arrange_rings(std::vector<DirSeg> segs, bool snap = false);

// The map once every fine face has its feature (`fine_winner`, -1: none):
// fine faces with one feature on both sides of a segment merged.
struct PlanarBuild {
    std::int64_t dissolved = 0;
    // Points used by the map's segments (sorted), segments a < b (sorted), the
    // feature and the face left and right of each (-1: none / outside), and per
    // face its feature, twice its area and its perimeter.
    std::vector<Pt> points;
    std::vector<std::int32_t> segments, segment_features, segment_faces;
    std::vector<std::int32_t> face_feature;
    std::vector<std::int64_t> face_area2;
    std::vector<double> face_perimeter;
};

PlanarBuild dissolve(const Arrangement& A, const std::vector<std::int32_t>& fine_winner);

// Rings of every face of a planar map, by a half-edge walk (exact angular order
// at each vertex): for face f, rings face_off[f] .. face_off[f + 1], the shell
// first (counter-clockwise) then its holes (clockwise); ring r is the points
// ring_vertex[ring_off[r] .. ring_off[r + 1]] (not closed).  `left_face` holds
// per segment the face left of a -> b, then left of b -> a (-1: outside).
// Throws std::invalid_argument if the faces are not consistent.
struct FaceRings {
    std::vector<std::int32_t> ring_vertex;
    std::vector<std::int64_t> ring_off, face_off;
};
FaceRings face_rings(const std::vector<Pt>& P, const std::vector<std::int32_t>& segments,
                     const std::vector<std::int32_t>& left_face, std::int32_t n_faces);

}  // namespace pmcdt
