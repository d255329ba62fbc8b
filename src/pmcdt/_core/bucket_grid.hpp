// A uniform bucket grid over the bounding box of a point set: finds candidates near a
// point or a segment.  Only a search structure; every decision is an exact test.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "csr.hpp"
#include "mesh.hpp"

namespace pmcdt {

// A uniform bucket grid over the bounding box (points slightly outside are
// clamped into the border cells, consistently for insertion and query).  Only
// used to find candidates; every decision is an exact test.
struct BucketGrid {
    double x0 = 0, y0 = 0, B = 1;
    i32 nx = 1, ny = 1;

    void init(const std::vector<Pt>& P, std::size_t n_items) {
        if (P.empty()) return;
        i64 xmin = P[0].x, xmax = P[0].x, ymin = P[0].y, ymax = P[0].y;
        for (const Pt& p : P) {
            xmin = std::min<i64>(xmin, p.x);
            xmax = std::max<i64>(xmax, p.x);
            ymin = std::min<i64>(ymin, p.y);
            ymax = std::max<i64>(ymax, p.y);
        }
        x0 = double(xmin);
        y0 = double(ymin);
        const double W = double(xmax - xmin + 1), H = double(ymax - ymin + 1);
        const double n = double(std::max<std::size_t>(1, n_items));
        B = std::max(1.0, std::ceil(std::sqrt(W * H / n)));
        for (;;) {
            nx = i32(std::floor(W / B)) + 1;
            ny = i32(std::floor(H / B)) + 1;
            if (double(nx) * ny <= 4 * n + 64) break;
            B *= 1.5;
        }
    }
    std::size_t size() const { return std::size_t(nx) * ny; }
    i32 cx(double x) const {
        const double c = std::floor((x - x0) / B);
        return c < 0 ? 0 : c >= nx ? nx - 1 : i32(c);
    }
    i32 cy(double y) const {
        const double c = std::floor((y - y0) / B);
        return c < 0 ? 0 : c >= ny ? ny - 1 : i32(c);
    }
    std::size_t cell(Pt p) const { return std::size_t(cy(p.y)) * nx + cx(p.x); }

    // Calls f(cell) for every cell within distance r of segment uv (and maybe
    // a few more).
    template <class F>
    void visit_strip(Pt u, Pt v, double r, F&& f) const {
        double ux = u.x, uy = u.y, vx = v.x, vy = v.y;
        if (ux > vx) {
            std::swap(ux, vx);
            std::swap(uy, vy);
        }
        const i32 c0 = cx(ux - r), c1 = cx(vx + r);
        for (i32 c = c0; c <= c1; ++c) {
            double xa = std::max(ux, x0 + c * B - r), xb = std::min(vx, x0 + (c + 1) * B + r);
            if (c == 0) xa = ux;
            if (c == nx - 1) xb = vx;
            if (xa > xb) xa = xb = std::min(std::max(xa, ux), vx);
            double ya = uy, yb = vy;
            if (vx != ux) {
                ya = uy + (vy - uy) * (xa - ux) / (vx - ux);
                yb = uy + (vy - uy) * (xb - ux) / (vx - ux);
            }
            const i32 r0 = cy(std::min(ya, yb) - r), r1 = cy(std::max(ya, yb) + r);
            for (i32 rr = r0; rr <= r1; ++rr) f(std::size_t(rr) * nx + c);
        }
    }
};

// Items by the cells within r of their segment: emit(add) calls add(u, v, item)
// for every item (twice over, in the same order: Csr).
template <class Emit>
Csr<i32> strip_index(const BucketGrid& g, double r, Emit&& emit) {
    return Csr<i32>(g.size(), [&](auto&& add) {
        emit([&](Pt u, Pt v, i32 item) {
            g.visit_strip(u, v, r, [&](std::size_t c) { add(c, item); });
        });
    });
}

// Calls f(x, y) for every pair of items sharing a cell (x before y in it).
template <class F>
void for_each_pair_in_cells(const Csr<i32>& cells, F&& f) {
    for (std::size_t c = 0; c + 1 < cells.start.size(); ++c)
        for (i32 x = cells.begin(c); x < cells.end(c); ++x)
            for (i32 y = x + 1; y < cells.end(c); ++y) f(cells.items[x], cells.items[y]);
}

}  // namespace pmcdt
