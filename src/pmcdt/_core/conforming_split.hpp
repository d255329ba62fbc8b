// The conformer's split policy: where a piece that is not a Delaunay edge is
// split.  First at the projection of the vertex that blocks it most (largest
// angle over the piece among the vertices of the triangles it crosses): that
// vertex then lies outside the diametral circles of both halves, so one point
// often resolves the conflict.  Segments meeting another at a small angle use
// concentric shells (dyadic radii from the apex, so that the splits of every
// segment of the wedge line up) and midpoints instead, as do segments reset
// after a failure ("plain" segments).  Then other fractions of the piece; each
// ideal point is tried at the grid points within one cell of the segment
// nearest to it.
#pragma once

#include <functional>
#include <stdexcept>
#include <vector>

#include "conforming_chains.hpp"
#include "csr.hpp"

namespace pmcdt {

// Some pieces found no usable grid point (or a thin wedge ran out of shells).
struct Unconformable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// Among the vertices of the triangles that segment uv crosses (uv is not an
// edge of m), the one seeing uv under the largest angle; -1 if none found.
i32 worst_blocker(const std::vector<Pt>& P, const Mesh& m, i32 u, i32 v);

// The multiple of the largest power of two that has one in [lo, hi] (0 < lo < hi).
double dyadic_between(double lo, double hi);

class SplitPolicy {
   public:
    // `lines`: shells around an apex are lines of the grid across its fan (|dx| or
    // |dy| from the apex constant) rather than circles.
    SplitPolicy(const std::vector<Pt>& P, const Chains& chains, bool project, bool lines)
        : P_(P), c_(chains), project_(project), lines_(lines), plain_(std::size_t(chains.S), 0),
          apex_(std::size_t(chains.S), 0), wedge_(std::size_t(chains.S), 3.141592653589793),
          wedge_with_(std::size_t(chains.S), -1), gauge_(2 * std::size_t(chains.S), 0) {}

    // Segments meeting another at a vertex at less than small_angle, or in a fan
    // there (two consecutive gaps below fan_angle; radians, below pi / 2), become
    // plain, with that vertex as an apex for shells.  `incidence`: the segments
    // at each input point.
    void mark_small_angles(const Csr<i32>& incidence, double small_angle, double fan_angle);

    bool plain(i32 s) const { return plain_[s]; }
    void make_plain(i32 s) { plain_[s] = 1; }
    bool in_wedge(i32 s) const { return plain_[s] && apex_[s]; }
    // Are some shells lines (with `lines`, after mark_small_angles)?
    bool lines_used() const { return lines_used_; }
    // Where in a piece (fractions from the apex side) the wedge's shells lie.
    void set_shell_window(double from, double to) {
        shell_from_ = from;
        shell_to_ = to;
    }

    // Shells around an apex cost about one point per halving of the segment; a
    // segment in a thin wedge that needs far more is one the grid cannot conform.
    i64 wedge_cap(i32 s) const;
    // Names segment s, the other side of its thinnest wedge, the angle and the apex
    // (Unconformable).
    [[noreturn]] void throw_thin_wedge(i32 s) const;

    // Offers the grid points for splitting piece (u, v) of segment s to
    // `take`, best first, each once, until it returns true; returns whether it did.
    bool each_candidate(const Mesh& m, i32 s, i32 u, i32 v,
                        const std::function<bool(Pt)>& take) const;

   private:
    const std::vector<Pt>& P_;
    const Chains& c_;
    const bool project_, lines_;
    bool lines_used_ = false;
    double shell_from_ = 1.0 / 3, shell_to_ = 2.0 / 3;
    std::vector<char> plain_;      // per segment: split without projection
    std::vector<char> apex_;       // per segment: bit 0 (1): its first (second) end is the
                                   // apex of a small angle
    std::vector<double> wedge_;    // per segment: its smallest such angle
    std::vector<i32> wedge_with_;  // per segment: the other side of that angle
    std::vector<char> gauge_;      // per segment end: how shells around it are measured
                                   // (0: distance, 1: |dx|, 2: |dy| from the apex)

    struct Dir {
        i64 x, y;
        i32 s;
    };

    // The shell measure of p around the apex end of segment s.
    double gauge(i32 s, bool from_a, Pt p) const;
    void mark_fans(i32 v, const std::vector<Dir>& dirs, const std::vector<char>& marked);

    // Target positions along the segment (parameter in [0, 1]) for splitting
    // piece (u, v) of s, best first.
    void targets(const Mesh& m, i32 s, i32 u, i32 v, std::vector<double>& out) const;
    // Is the shell split of piece (tu, tv) of s measured from its first end?
    bool from_first(i32 s, double tu, double tv) const {
        return (apex_[s] & 1) && (!(apex_[s] & 2) || tu + tv <= 1.0);
    }
};

}  // namespace pmcdt
