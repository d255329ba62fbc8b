// Exact geometric predicates on the integer grid, and the one place where the
// degeneracy policy of pmcdt lives (docs/design.md).
//
// Every coordinate is an integer in [0, 2^30).  Differences of two coordinates
// therefore lie in (-2^30, 2^30), which bounds every intermediate value:
//
//   orient:    two products of differences, each < 2^60 in magnitude, so the
//              determinant fits in a signed 64-bit integer: exact, no filter.
//   incircle:  lifted terms dx^2 + dy^2 < 2^61 times 2x2 minors < 2^61 give
//              products < 2^122; the sum of three is < 2^124, so the exact
//              determinant fits in a signed 128-bit integer.  A floating-point
//              evaluation with a static error bound answers first and the
//              128-bit path runs only when the float answer is not certain.
//
// No decision anywhere depends on a rounded floating-point value: the float
// filter only returns a sign it has proven.
#pragma once

#include <cmath>
#include <cstdint>

namespace pmcdt {

using i64 = std::int64_t;
using i128 = __int128;

struct Pt {
    std::int32_t x, y;
};

inline bool operator==(Pt a, Pt b) { return a.x == b.x && a.y == b.y; }

// Lexicographic order (x first, then y): the order that drives the symbolic
// perturbation.  Returns true when a precedes b.
inline bool lex_less(Pt a, Pt b) { return a.x < b.x || (a.x == b.x && a.y < b.y); }

// Twice the signed area of triangle (a, b, c): positive when a, b, c turn
// counter-clockwise, negative when clockwise, zero when collinear.  Exact.
inline i64 orient(Pt a, Pt b, Pt c) {
    const i64 abx = i64(b.x) - a.x, aby = i64(b.y) - a.y;
    const i64 acx = i64(c.x) - a.x, acy = i64(c.y) - a.y;
    return abx * acy - aby * acx;
}

inline int sign(i64 v) { return (v > 0) - (v < 0); }

// Sign of the in-circle determinant
//
//   | ax-dx  ay-dy  (ax-dx)^2 + (ay-dy)^2 |
//   | bx-dx  by-dy  (bx-dx)^2 + (by-dy)^2 |
//   | cx-dx  cy-dy  (cx-dx)^2 + (cy-dy)^2 |
//
// For a counter-clockwise triangle (a, b, c) it is +1 when d lies strictly
// inside the circumcircle, -1 strictly outside and 0 on it.  Geometrically it
// is the orientation of the four points lifted onto the paraboloid
// z = x^2 + y^2: d is inside exactly when its lifted image lies below the plane
// through the lifted a, b, c.
inline int incircle_sign(Pt a, Pt b, Pt c, Pt d) {
    // Differences are exact in double (|v| < 2^31 < 2^53).
    const double adx = double(a.x) - d.x, ady = double(a.y) - d.y;
    const double bdx = double(b.x) - d.x, bdy = double(b.y) - d.y;
    const double cdx = double(c.x) - d.x, cdy = double(c.y) - d.y;

    const double bdxcdy = bdx * cdy, cdxbdy = cdx * bdy;
    const double cdxady = cdx * ady, adxcdy = adx * cdy;
    const double adxbdy = adx * bdy, bdxady = bdx * ady;
    const double alift = adx * adx + ady * ady;
    const double blift = bdx * bdx + bdy * bdy;
    const double clift = cdx * cdx + cdy * cdy;

    const double det = alift * (bdxcdy - cdxbdy) + blift * (cdxady - adxcdy) +
                       clift * (adxbdy - bdxady);
    const double permanent = (std::fabs(bdxcdy) + std::fabs(cdxbdy)) * alift +
                             (std::fabs(cdxady) + std::fabs(adxcdy)) * blift +
                             (std::fabs(adxbdy) + std::fabs(bdxady)) * clift;
    // Shewchuk's bound for this evaluation order: (10 + 96 eps) eps, eps = 2^-53.
    constexpr double eps = 1.1102230246251565e-16;
    constexpr double errbound = (10.0 + 96.0 * eps) * eps;
    if (det > errbound * permanent) return 1;
    if (-det > errbound * permanent) return -1;

    // Uncertain (including the exactly cocircular case): exact 128-bit integers.
    const i64 iadx = i64(a.x) - d.x, iady = i64(a.y) - d.y;
    const i64 ibdx = i64(b.x) - d.x, ibdy = i64(b.y) - d.y;
    const i64 icdx = i64(c.x) - d.x, icdy = i64(c.y) - d.y;
    const i64 ial = iadx * iadx + iady * iady;
    const i64 ibl = ibdx * ibdx + ibdy * ibdy;
    const i64 icl = icdx * icdx + icdy * icdy;
    const i128 e = i128(ial) * (ibdx * icdy - icdx * ibdy) +
                   i128(ibl) * (icdx * iady - iadx * icdy) +
                   i128(icl) * (iadx * ibdy - ibdx * iady);
    return (e > 0) - (e < 0);
}

// The canonical in-circle test of docs/design.md: is d inside the
// circumcircle of the counter-clockwise triangle (a, b, c)?
//
// When the four points are exactly cocircular the answer comes from a symbolic
// perturbation: the lexicographically largest point m is lifted infinitesimally
// above the paraboloid (then the next largest, by a far smaller amount, and so
// on).  Lifting d above makes it outside.  Lifting a vertex m of the triangle
// tilts the plane through the lifted triangle upwards at m, so d falls inside
// exactly when d lies on the same side of the opposite edge as m would, i.e.
// when the triangle with m replaced by d is counter-clockwise.  CGAL's
// Delaunay_triangulation_2 applies the same rule, so its triangles are ours.
inline bool incircle_perturbed(Pt a, Pt b, Pt c, Pt d) {
    const int s = incircle_sign(a, b, c, d);
    if (s != 0) return s > 0;

    // Order the four points from lexicographically largest to smallest.
    Pt p[4] = {a, b, c, d};
    int idx[4] = {0, 1, 2, 3};
    for (int i = 1; i < 4; ++i)  // insertion sort, descending
        for (int j = i; j > 0 && lex_less(p[idx[j - 1]], p[idx[j]]); --j) {
            const int t = idx[j];
            idx[j] = idx[j - 1];
            idx[j - 1] = t;
        }
    for (int k = 0; k < 4; ++k) {
        i64 o;
        switch (idx[k]) {
            case 3: return false;  // d itself is lifted: outside
            case 2: o = orient(a, b, d); break;
            case 1: o = orient(a, d, c); break;
            default: o = orient(d, b, c); break;
        }
        if (o != 0) return o > 0;
        // Cannot happen for four distinct cocircular points; kept for the rule.
    }
    return false;
}

}  // namespace pmcdt
