// Polygon rings straight from WKB (2D, either byte order): the flat arrays the
// planar-map build takes, without a geometry object per ring.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pmcdt {

// Rings of one (Multi)Polygon per feature.  Coordinates must be integers in
// [0, limit); the first ring of each polygon is its shell, the others holes.
struct WkbRings {
    std::vector<std::int32_t> xy;        // flattened (x, y), rings closed as in WKB
    std::vector<std::int64_t> ring_off;  // ring r: points ring_off[r] .. ring_off[r + 1]
    std::vector<std::int32_t> ring_feature;
    std::vector<std::uint8_t> ring_hole;
};

// Feature f is buf[off[f] .. off[f + 1]).  Throws std::invalid_argument naming
// the feature for a truncated record, another geometry type, or a coordinate
// that is not an integer in [0, limit).
WkbRings wkb_rings(const std::uint8_t* buf, std::size_t size, const std::int64_t* off,
                   std::size_t n_features, double limit);

}  // namespace pmcdt
