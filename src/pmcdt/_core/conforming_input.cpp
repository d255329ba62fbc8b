// The conformer's input checks (conforming_input.hpp).
//
// A segment that is an edge of the triangulation has no point on its interior
// and crosses no other edge.  Any other segment is walked through the
// triangulation from its first endpoint: a vertex met on the way lies on its
// interior, a crossed edge that is a segment crosses it.  Two segments that are
// both not edges can cross inside the triangles: those pairs are checked on a
// bucket grid (check_crossings).
#include "conforming_input.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

#include "pslg.hpp"

namespace pmcdt {

Csr<i32> segment_incidence(i32 n, const std::vector<i32>& seg) {
    return Csr<i32>(std::size_t(n), [&](auto&& add) {
        for (i32 k = 0; k < i32(seg.size()); ++k) add(std::size_t(seg[k]), k / 2);
    });
}

std::vector<char> delaunay_segments(const Mesh& m, const std::vector<i32>& seg) {
    std::vector<char> on(seg.size() / 2);
    for (std::size_t s = 0; s < on.size(); ++s)
        on[s] = m.vhe[seg[2 * s]] >= 0 && m.has_edge(seg[2 * s], seg[2 * s + 1]);
    return on;
}

namespace {

void walk_check(const std::vector<Pt>& P, const Mesh& m, const std::vector<i32>& seg,
                const Csr<i32>& inc, i32 s) {
    const i32 u = seg[2 * s], v = seg[2 * s + 1];
    const Pt U = P[u], V = P[v];
    auto on_interior_error = [&](i32 x) {
        throw std::invalid_argument("point " + std::to_string(x) + " " + pt_str(P[x]) +
                                    " lies on the interior of segment " + std::to_string(s) +
                                    " (points " + std::to_string(u) + " and " +
                                    std::to_string(v) + ")");
    };
    auto ahead = [&](i32 x) {  // x on the ray from u through v (then before v)
        const Pt X = P[x];
        return orient(U, V, X) == 0 &&
               (i64(X.x) - U.x) * (i64(V.x) - U.x) + (i64(X.y) - U.y) * (i64(V.y) - U.y) > 0;
    };
    auto wedge = [&](i32 h) {
        const i32 x = m.tri[next_he(h)], y = m.tri[prev_he(h)];
        if (ahead(x)) on_interior_error(x);
        if (ahead(y)) on_interior_error(y);
        return orient(U, P[x], V) > 0 && orient(U, P[y], V) < 0;
    };
    i32 start = -1;
    for (Star star(m.vhe[u]);;) {  // the triangle at u the segment leaves through
        const i32 h = star.next(m);
        if (h < 0) break;
        if (wedge(h)) {
            start = h;
            break;
        }
    }
    if (start < 0) throw std::logic_error("pmcdt: segment walk found no start");
    i32 e = next_he(start);
    for (i64 guard = 0; guard <= i64(m.tri.size()); ++guard) {
        const i32 x = m.tri[e], y = m.tri[next_he(e)];
        for (i32 j = inc.begin(x); j < inc.end(x); ++j) {
            const i32 t = inc.items[j];
            if (seg[2 * t] + seg[2 * t + 1] - x == y)
                throw std::invalid_argument(
                    "segments " + std::to_string(std::min(s, t)) + " and " +
                    std::to_string(std::max(s, t)) + " cross (use node_segments to node them)");
        }
        const i32 o = m.opp[e];
        if (o < 0) throw std::logic_error("pmcdt: segment walk left the hull");
        const i32 z = m.tri[prev_he(o)];
        if (z == v) return;
        const i64 side = orient(U, V, P[z]);
        if (side == 0) on_interior_error(z);
        e = side > 0 ? next_he(o) : prev_he(o);
    }
    throw std::logic_error("pmcdt: segment walk did not terminate");
}

}  // namespace

void check_segments_on_mesh(const std::vector<Pt>& P, const Mesh& m, const std::vector<i32>& seg,
                            const Csr<i32>& incidence, const std::vector<char>& on_mesh) {
    std::vector<i32> off_mesh;
    for (i32 s = 0; s < i32(on_mesh.size()); ++s)
        if (!on_mesh[s]) {
            walk_check(P, m, seg, incidence, s);
            off_mesh.push_back(s);
        }
    check_crossings(P, seg, off_mesh);
}

}  // namespace pmcdt
