// The conformer's split policy (conforming_split.hpp).
#include "conforming_split.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <utility>

namespace pmcdt {

// The directions at a vertex are sorted by angle exactly (half-plane, then
// cross product: no two are equal, segments do not overlap); a gap from x
// counter-clockwise to y is small when cross(x, y) > 0, dot(x, y) > 0 and
// cross < tan(small_angle) dot (cross and dot exact in 64 bits).
void SplitPolicy::mark_small_angles(const Csr<i32>& incidence, double small_angle,
                                    double fan_angle) {
    if (small_angle >= M_PI / 2 || fan_angle >= M_PI / 2) {
        // Not a threshold this test can express (it needs dot > 0); the
        // option is a development knob, never set this high.
        throw std::invalid_argument("conforming: small_angle must be below pi / 2");
    }
    const double tan_small = std::tan(small_angle), tan_fan = std::tan(fan_angle);
    auto half = [](const Dir& d) { return d.y < 0 || (d.y == 0 && d.x < 0); };
    auto gap_below = [](const Dir& a, const Dir& b, double tan_limit) {  // a ccw to b
        const i64 cross = a.x * b.y - a.y * b.x, dot = a.x * b.x + a.y * b.y;
        return cross > 0 && dot > 0 && double(cross) < tan_limit * double(dot);
    };
    std::vector<Dir> dirs;
    for (i32 v = 0; v < c_.N; ++v) {
        const i32 d = incidence.end(v) - incidence.begin(v);
        if (d < 2) continue;
        dirs.clear();
        for (i32 j = incidence.begin(v); j < incidence.end(v); ++j) {
            const i32 s = incidence.items[j], w = c_.first(s) == v ? c_.second(s) : c_.first(s);
            dirs.push_back({i64(P_[w].x) - P_[v].x, i64(P_[w].y) - P_[v].y, s});
        }
        if (d > 2)
            std::sort(dirs.begin(), dirs.end(), [&](const Dir& a, const Dir& b) {
                const bool ha = half(a), hb = half(b);
                if (ha != hb) return hb;
                return a.x * b.y - a.y * b.x > 0;
            });
        // A gap below fan_angle next to another such gap: three rays or more in a fan.
        std::vector<char> fan(d, 0), marked(d, 0);
        for (i32 i = 0; d > 2 && i < d; ++i) fan[i] = gap_below(dirs[i], dirs[(i + 1) % d], tan_fan);
        for (i32 i = 0; i < d; ++i) {
            const Dir& x = dirs[i];
            const Dir& y = dirs[(i + 1) % d];
            if (!gap_below(x, y, tan_small) && !(fan[i] && (fan[(i + d - 1) % d] || fan[(i + 1) % d])))
                continue;
            marked[i] = 1;
            plain_[x.s] = plain_[y.s] = 1;
            const double angle =
                std::atan2(double(x.x * y.y - x.y * y.x), double(x.x * y.x + x.y * y.y));
            for (const auto& [t, o] : {std::pair{x.s, y.s}, std::pair{y.s, x.s}}) {
                apex_[t] |= c_.first(t) == v ? 1 : 2;
                if (angle < wedge_[t]) {
                    wedge_[t] = angle;
                    wedge_with_[t] = o;
                }
            }
        }
        if (lines_) mark_fans(v, dirs, marked);
    }
}

// Runs of consecutive marked gaps at v: one fan each, whose segments share a
// gauge: the grid axis closer to the fan's mean direction, except for a segment
// running far from it, or when the far ends lie on one circle around v and not
// on one grid line (they line up with circles then, never with lines).
void SplitPolicy::mark_fans(i32 v, const std::vector<Dir>& dirs, const std::vector<char>& marked) {
    const i32 d = i32(dirs.size());
    i32 j0 = 0;  // a run starts here (or every gap is marked)
    while (j0 < d && marked[(j0 + d - 1) % d]) ++j0;
    if (j0 == d) j0 = 0;
    std::vector<i32> run;
    auto length = [](const Dir& e) { return std::hypot(double(e.x), double(e.y)); };
    for (i32 k = 0; k <= d; ++k) {
        const i32 i = (j0 + k) % d;
        if (k < d && marked[i]) {
            if (run.empty()) run.push_back(i);
            run.push_back((i + 1) % d);
            continue;
        }
        if (run.empty()) continue;
        double sx = 0, sy = 0;
        for (const i32 j : run) {
            sx += double(dirs[j].x) / length(dirs[j]);
            sy += double(dirs[j].y) / length(dirs[j]);
        }
        char g = std::fabs(sx) >= std::fabs(sy) ? 1 : 2;
        auto along = [&](const Dir& e) { return std::fabs(double(g == 1 ? e.x : e.y)); };
        double r0 = 1e300, r1 = 0, a0 = 1e300, a1 = 0;
        for (const i32 j : run) {
            r0 = std::min(r0, length(dirs[j])), r1 = std::max(r1, length(dirs[j]));
            a0 = std::min(a0, along(dirs[j])), a1 = std::max(a1, along(dirs[j]));
        }
        if (r1 - r0 <= 16 && a1 - a0 > 4) g = 0;
        for (const i32 j : run) {
            const Dir& e = dirs[j];
            const char ge = g && along(e) >= 0.5 * length(e) ? g : 0;
            gauge_[2 * e.s + (c_.first(e.s) == v ? 0 : 1)] = ge;
            lines_used_ |= ge != 0;
        }
        run.clear();
    }
}

double SplitPolicy::gauge(i32 s, bool from_a, Pt p) const {
    const Pt A = P_[from_a ? c_.first(s) : c_.second(s)];
    const double ex = double(p.x) - A.x, ey = double(p.y) - A.y;
    switch (gauge_[2 * s + (from_a ? 0 : 1)]) {
        case 1: return std::fabs(ex);
        case 2: return std::fabs(ey);
        default: return std::sqrt(ex * ex + ey * ey);
    }
}

i64 SplitPolicy::wedge_cap(i32 s) const {
    return 16 + 4 * i64(std::ceil(std::log2(std::sqrt(double(c_.frame[s].L2())))));
}

void SplitPolicy::throw_thin_wedge(i32 s) const {
    const i32 t = wedge_with_[s];
    const i32 v = c_.first(s) == c_.first(t) || c_.first(s) == c_.second(t) ? c_.first(s)
                                                                            : c_.second(s);
    char angle[32];
    std::snprintf(angle, sizeof angle, "%.4g", wedge_[s] * 180 / M_PI);
    throw Unconformable(
        "conforming: segments " + std::to_string(std::min(s, t)) + " and " +
        std::to_string(std::max(s, t)) + " cannot be conformed on the grid: they meet at " +
        angle + " degrees at point " + std::to_string(v) + " " + pt_str(P_[v]) +
        ", too thin a wedge for the grid (the splits of the segments there would have to "
        "lie on common circles to a fraction of a cell); refine the grid or keep such "
        "segments as constraints (a budget)");
}

double dyadic_between(double lo, double hi) {
    double p = std::exp2(std::floor(std::log2(hi)));
    while (std::ceil(lo / p) * p > hi) p *= 0.5;
    return std::ceil(lo / p) * p;
}

void SplitPolicy::targets(const Mesh& m, i32 s, i32 u, i32 v, std::vector<double>& out) const {
    const Frame& f = c_.frame[s];
    const double L2 = double(f.L2()), len = std::sqrt(L2);
    const double tu = double(f.D(P_[u])) / L2, tv = double(f.D(P_[v])) / L2;
    const double piece = (tv - tu) * len;
    out.clear();
    if (project_ && !plain_[s]) {
        // Splitting at the projection of the worst blocker puts it outside the
        // diametral circles of both halves.
        const i32 w = worst_blocker(P_, m, u, v);
        if (w >= 0) {
            const double tw = double(f.D(P_[w])) / L2;
            const double lo = tu + 0.2 * (tv - tu), hi = tu + 0.8 * (tv - tu);
            out.push_back(std::min(hi, std::max(lo, tw)));
        }
    }
    const bool uo = u < c_.N, vo = v < c_.N;
    if (in_wedge(s)) {
        // Concentric shells around the apex of the small angle: the split lies at the
        // coarsest dyadic radius in the shell window of the piece (its middle third unless
        // set), so the splits of the segments in one thin wedge fall on common circles
        // whatever their lengths.
        const bool from_a = from_first(s, tu, tv);
        const double ext = gauge(s, from_a, P_[from_a ? c_.second(s) : c_.first(s)]);
        const double ru = (from_a ? tu : 1 - tv) * ext, rv = (from_a ? tv : 1 - tu) * ext;
        const double r = dyadic_between(ru + (rv - ru) * shell_from_, ru + (rv - ru) * shell_to_);
        if (r > ru && r < rv) out.push_back(from_a ? r / ext : 1 - r / ext);
    } else if (uo != vo && piece >= 3.0) {
        // Concentric shells: the power of two in (piece / 3, 2 piece / 3]
        // from the input vertex.
        const double r = std::exp2(std::floor(std::log2(piece * 2.0 / 3.0)));
        out.push_back(uo ? tu + r / len : tv - r / len);
    }
    for (const double l : {0.5, 1.0 / 3, 2.0 / 3, 0.25, 0.75, 0.125, 0.875})
        out.push_back(tu + l * (tv - tu));
}

bool SplitPolicy::each_candidate(const Mesh& m, i32 s, i32 u, i32 v,
                                 const std::function<bool(Pt)>& take) const {
    const Frame& f = c_.frame[s];
    const i64 Du = f.D(P_[u]), Dv = f.D(P_[v]);
    const i128 L2 = f.L2();
    std::vector<double> ts;
    targets(m, s, u, v, ts);
    std::vector<u64> tried;
    struct Cand {
        double d2;
        Pt p;
    };
    std::vector<Cand> cands;
    const bool shells = in_wedge(s);
    const bool from_a = shells && from_first(s, double(Du) / double(L2), double(Dv) / double(L2));
    const double ext = shells ? gauge(s, from_a, P_[from_a ? c_.second(s) : c_.first(s)]) : 0;
    for (const double t : ts) {
        const double X = f.a.x + t * double(f.dx), Y = f.a.y + t * double(f.dy);
        const double r = (from_a ? t : 1 - t) * ext;
        const i64 ix = i64(std::floor(X)), iy = i64(std::floor(Y));
        cands.clear();
        for (i64 ox = -1; ox <= 2; ++ox)
            for (i64 oy = -1; oy <= 2; ++oy) {
                const i64 x = ix + ox, y = iy + oy;
                if (x < 0 || y < 0 || x >= (i64(1) << 30) || y >= (i64(1) << 30)) continue;
                const Pt p{i32(x), i32(y)};
                const i64 D = f.D(p), H = f.H(p);
                if (D <= Du || D >= Dv) continue;
                if (i128(H) * H > L2) continue;  // farther than one cell from the segment
                double d2 = (x - X) * (x - X) + (y - Y) * (y - Y);
                // On the shell first: the splits of the wedge's segments line up.
                if (shells) d2 += std::fabs(gauge(s, from_a, p) - r) * 16;
                cands.push_back({d2, p});
            }
        std::sort(cands.begin(), cands.end(),
                  [](const Cand& a, const Cand& b) { return a.d2 < b.d2; });
        for (const Cand& c : cands) {
            const u64 key = point_key(c.p);
            if (std::find(tried.begin(), tried.end(), key) != tried.end()) continue;
            tried.push_back(key);
            if (take(c.p)) return true;
        }
    }
    return false;
}

i32 worst_blocker(const std::vector<Pt>& P, const Mesh& m, i32 u, i32 v) {
    const Pt U = P[u], V = P[v];
    // The triangle at u whose wedge contains the direction of v.
    const i32 h0 = m.vhe[u];
    i32 h = h0, start = -1;
    for (int guard = 0; guard < 1 << 16; ++guard) {
        const Pt X = P[m.tri[next_he(h)]], Y = P[m.tri[prev_he(h)]];
        if (orient(U, X, V) > 0 && orient(U, Y, V) < 0) {
            start = h;
            break;
        }
        const i32 g = m.opp[prev_he(h)];
        if (g < 0) {  // hull: go clockwise instead
            i32 k = h0;
            for (int guard2 = 0; guard2 < 1 << 16; ++guard2) {
                const i32 o = m.opp[k];
                if (o < 0) return -1;
                k = next_he(o);
                const Pt X2 = P[m.tri[next_he(k)]], Y2 = P[m.tri[prev_he(k)]];
                if (orient(U, X2, V) > 0 && orient(U, Y2, V) < 0) {
                    start = k;
                    break;
                }
            }
            break;
        }
        h = g;
        if (h == h0) break;
    }
    if (start < 0) return -1;
    double best = 2.0;
    i32 bw = -1;
    auto consider = [&](i32 w) {
        const double ax = double(U.x) - P[w].x, ay = double(U.y) - P[w].y;
        const double bx = double(V.x) - P[w].x, by = double(V.y) - P[w].y;
        const double c = (ax * bx + ay * by) / std::sqrt((ax * ax + ay * ay) * (bx * bx + by * by));
        if (c < best) {
            best = c;
            bw = w;
        }
    };
    // Crossed edge x -> y (half-edge e, seen from the triangle before it).
    i32 e = next_he(start);
    for (int guard = 0; guard < 4096; ++guard) {
        const i32 x = m.tri[e], y = m.tri[next_he(e)];
        consider(x);
        consider(y);
        const i32 o = m.opp[e];
        if (o < 0) break;
        const i32 z = m.tri[prev_he(o)];
        if (z == v) break;
        // o runs y -> x; the triangle is (y, x, z).  Leave through x -> z or z -> y.
        const i64 side = orient(U, V, P[z]);
        if (side == 0) {
            consider(z);
            break;
        }
        e = side > 0 ? next_he(o) : prev_he(o);
    }
    return bw;
}

}  // namespace pmcdt
