// Planar straight-line graphs on the grid: the one validator, and the exact tests
// the conformer shares with it.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "mesh.hpp"

namespace pmcdt {

using u64 = std::uint64_t;
using u32 = std::uint32_t;

inline u64 edge_key(i32 a, i32 b) {
    if (a > b) std::swap(a, b);
    return (u64(u32(a)) << 32) | u32(b);
}
inline u64 point_key(Pt p) { return (u64(u32(p.x)) << 32) | u32(p.y); }

inline std::string pt_str(Pt p) {
    return "(" + std::to_string(p.x) + ", " + std::to_string(p.y) + ")";
}

// Exact coordinates along segment (a, b): D is the dot product with b - a (the
// position along the segment, scaled by |b - a|), H the cross product (the
// signed offset, scaled the same way).  Both fit in 62 bits.
struct Frame {
    Pt a;
    i64 dx, dy;
    i64 D(Pt w) const { return (i64(w.x) - a.x) * dx + (i64(w.y) - a.y) * dy; }
    i64 H(Pt w) const { return dx * (i64(w.y) - a.y) - dy * (i64(w.x) - a.x); }
    i64 L2() const { return dx * dx + dy * dy; }
};

// Is w in the closed quad of piece (u, v) (D(u) < D(v)): between the
// perpendiculars through u and v, and between the segment and the piece?
// The piece's offset at w's position is Hu + (Hv - Hu) (Dw - Du) / (Dv - Du);
// comparing without the division keeps it exact in 128 bits (< 2^125).
inline bool in_quad(const Frame& f, Pt u, Pt v, Pt w) {
    const i64 Du = f.D(u), Dv = f.D(v), Dw = f.D(w);
    if (Dw < Du || Dw > Dv) return false;
    const i64 Hu = f.H(u), Hv = f.H(v), Hw = f.H(w);
    const i128 den = i128(Dv - Du);
    const i128 L = i128(Hu) * den + i128(Hv - Hu) * i128(Dw - Du);
    const i128 R = i128(Hw) * den;
    return L >= 0 ? (R >= 0 && R <= L) : (R <= 0 && R >= L);
}

// Exact test of two segments without a common endpoint: proper crossing or a
// collinear overlap.  (An endpoint on the other's interior is reported by the
// point check, which names the point.)
inline int segment_conflict(Pt a, Pt b, Pt c, Pt d) {
    const int o1 = sign(orient(a, b, c)), o2 = sign(orient(a, b, d));
    const int o3 = sign(orient(c, d, a)), o4 = sign(orient(c, d, b));
    if (o1 == 0 && o2 == 0) {
        // Collinear: do the projections on the common line overlap?
        const bool usex = a.x != b.x;
        const i64 a0 = usex ? a.x : a.y, a1 = usex ? b.x : b.y;
        const i64 c0 = usex ? c.x : c.y, c1 = usex ? d.x : d.y;
        const i64 lo = std::max(std::min(a0, a1), std::min(c0, c1));
        const i64 hi = std::min(std::max(a0, a1), std::max(c0, c1));
        return lo < hi ? 2 : 0;
    }
    if (o1 * o2 < 0 && o3 * o4 < 0) return 1;
    return 0;
}

// Is p strictly inside segment ab?
inline bool on_interior(Pt a, Pt b, Pt p) {
    if (orient(a, b, p) != 0) return false;
    const i64 t = (i64(p.x) - a.x) * (i64(b.x) - a.x) + (i64(p.y) - a.y) * (i64(b.y) - a.y);
    const i64 l2 = (i64(b.x) - a.x) * (i64(b.x) - a.x) + (i64(b.y) - a.y) * (i64(b.y) - a.y);
    return t > 0 && t < l2;
}

// Index pairs (segments, constraints: `what` names them) in [0, n), none of zero
// length, no two joining the same points; throws std::invalid_argument naming
// the pair(s) at fault.  The one index check of segments and constraints.
void check_index_pairs(i32 n, const std::vector<i32>& pairs, const std::string& what);

// No two of the segments listed in `which` cross or overlap (other than at a
// common endpoint: segments sharing one overlap when collinear and going the
// same way); throws std::invalid_argument naming the first pair found.  Pairs of
// two `safe` segments are skipped.
void check_crossings(const std::vector<Pt>& P, const std::vector<i32>& seg,
                     const std::vector<i32>& which, const std::vector<char>* safe = nullptr);

// Throws std::invalid_argument naming the offending points / segments when the
// graph is not a valid PSLG: index out of range, zero-length or duplicate
// segments, duplicate points, crossing or overlapping segments, a point on the
// interior of a segment.
// With `safe` (per segment: known to be an edge of a triangulation of P, and P
// known to be distinct), only the other segments are checked.
void validate_pslg(const std::vector<Pt>& P, const std::vector<i32>& seg,
                   const std::vector<char>* safe = nullptr);

}  // namespace pmcdt
