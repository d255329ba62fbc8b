// Polygon rings from WKB (see planar_wkb.hpp): a walk over the records.
#include "planar_wkb.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

namespace pmcdt {
namespace {

struct Reader {
    const std::uint8_t* p;
    const std::uint8_t* end;
    std::size_t feature;
    bool swap = false;

    [[noreturn]] void fail(const std::string& why) const {
        throw std::invalid_argument("feature " + std::to_string(feature) + ": " + why);
    }
    void need(std::size_t n) const {
        if (std::size_t(end - p) < n) fail("truncated WKB");
    }
    std::uint32_t u32() {
        need(4);
        std::uint8_t b[4];
        std::memcpy(b, p, 4);
        p += 4;
        if (swap) std::swap(b[0], b[3]), std::swap(b[1], b[2]);
        std::uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
    }
    double f64() {
        need(8);
        std::uint8_t b[8];
        std::memcpy(b, p, 8);
        p += 8;
        if (swap)
            for (int i = 0; i < 4; ++i) std::swap(b[i], b[7 - i]);
        double v;
        std::memcpy(&v, b, 8);
        return v;
    }
    std::uint32_t header() {
        need(1);
        const std::uint8_t order = *p++;
        if (order > 1) fail("bad WKB byte order " + std::to_string(order));
        swap = (order == 1) != little_endian();  // 1: little-endian record (NDR), 0: big (XDR)
        return u32();
    }
    static bool little_endian() {
        const std::uint16_t one = 1;
        std::uint8_t b;
        std::memcpy(&b, &one, 1);
        return b == 1;
    }
};

void polygon(Reader& r, WkbRings& out, double limit) {
    const std::uint32_t n_rings = r.u32();
    for (std::uint32_t k = 0; k < n_rings; ++k) {
        const std::uint32_t n = r.u32();
        r.need(std::size_t(n) * 16);
        for (std::uint32_t i = 0; i < n; ++i) {
            const double x = r.f64(), y = r.f64();
            if (!(x >= 0 && x < limit && y >= 0 && y < limit) || x != std::floor(x) || y != std::floor(y))
                r.fail("ring coordinates outside the grid [0, 2**30) or not on it");
            out.xy.push_back(std::int32_t(x)), out.xy.push_back(std::int32_t(y));
        }
        out.ring_off.push_back(std::int64_t(out.xy.size() / 2));
        out.ring_feature.push_back(std::int32_t(r.feature));
        out.ring_hole.push_back(k > 0);
    }
}

}  // namespace

WkbRings wkb_rings(const std::uint8_t* buf, std::size_t size, const std::int64_t* off,
                   std::size_t n_features, double limit) {
    WkbRings out;
    out.ring_off.push_back(0);
    for (std::size_t f = 0; f < n_features; ++f) {
        if (off[f] < 0 || off[f + 1] < off[f] || std::size_t(off[f + 1]) > size)
            throw std::invalid_argument("WKB offsets out of range at feature " + std::to_string(f));
        Reader r{buf + off[f], buf + off[f + 1], f};
        const std::uint32_t type = r.header();
        if (type == 3) {
            polygon(r, out, limit);
        } else if (type == 6) {
            const std::uint32_t parts = r.u32();
            for (std::uint32_t k = 0; k < parts; ++k) {
                if (r.header() != 3) r.fail("a MultiPolygon part that is not a 2D Polygon");
                polygon(r, out, limit);
            }
        } else {
            r.fail("WKB type " + std::to_string(type) + " is not a 2D Polygon or MultiPolygon");
        }
        if (r.p != r.end) r.fail("trailing bytes after the WKB record");
    }
    return out;
}

}  // namespace pmcdt
