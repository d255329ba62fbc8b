// Conforming Delaunay triangulation on the integer grid.
//
// Start from the canonical Delaunay triangulation of the input points and keep
// it dynamic (locate.hpp).  Each input segment is a chain of nodes, its two
// endpoints and the Steiner points inserted on it; a *piece* is a pair of
// consecutive nodes.  A piece is fine when it is an edge of the current
// triangulation (the opposite angles sum to at most 180 degrees under the
// canonical perturbation: weaker than a Gabriel test, so fewer splits).  A
// piece that is not fine is split at a grid point near the segment; pieces
// that a later insertion flips away are queued again.  At the end a removal
// pass deletes every Steiner point whose two pieces can merge into one fine
// piece.
//
// Topology.  Rounding a split point to the grid bends the chain off the
// segment by up to one cell.  For a piece (u, v) of segment (a, b) the *quad*
// is the closed region between the piece and the segment, bounded by the
// perpendiculars to ab through u and v.  The nodes of a chain advance strictly
// along ab, so the quads of a segment tile the polygon a, s1, ..., sk, b.  The
// conformer keeps one invariant at every step: no vertex lies in any quad
// (other than the quad's own two nodes).  It holds for the input (no point on
// a segment), a split point is accepted only when it lies in no other quad and
// its two new quads are empty, and deleting a vertex cannot fill a quad.  With
// chains made of Delaunay edges this is what guarantees that straightening the
// chains gives back the input graph.
//
// Split points.  A piece is split first at the projection of the vertex that
// blocks it most (largest angle over the piece among the vertices of the
// triangles it crosses): that vertex then lies outside the diametral circles
// of both halves, so one point often resolves the conflict.  Segments meeting
// another at less than ConformingOptions::small_angle use concentric shells
// (powers of two from the input vertex, so that the splits of the two
// segments line up) and midpoints instead.  Then other fractions of the
// piece; each ideal point is tried at the grid points within one cell of the
// segment nearest to it.
//
// Termination.  Every split shortens a piece, the number of Steiner points is
// bounded by an explicit cap, and a piece with no usable grid point first
// resets the segments around it to shells-only splitting (once per segment),
// then is reported -- or, with a budget, kept as an explicit constraint --
// never retried forever.  If projection splits left a piece unconformable,
// the whole run is repeated with shells and midpoints only.
//
// Budget.  A segment that would need more than `budget` Steiner points loses
// them and stays an explicit constraint; the output triangles are then the
// canonical constrained Delaunay triangulation (constrained.hpp).  Chains of
// the conformed segments are Delaunay edges, hence constrained Delaunay edges
// unless they cross a constraint; such segments become constraints as well.
#include "conforming.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>

#include "bucket_grid.hpp"
#include "conforming_detail.hpp"
#include "constrained.hpp"
#include "csr.hpp"
#include "delaunay.hpp"
#include "locate.hpp"
#include "pslg.hpp"
#include "topology.hpp"

namespace pmcdt {

namespace {

// Some pieces found no usable grid point.
struct Unconformable : std::runtime_error {
    using std::runtime_error::runtime_error;
};

struct PieceRef {
    i32 s, u;
};

class Conformer {
   public:
    Conformer(const std::vector<Pt>& P, const std::vector<i32>& seg, const ConformingOptions& opt)
        : N_(i32(P.size())), S_(i32(seg.size() / 2)), seg_(seg), opt_(opt),
          dt_(P, delaunay_mesh(P)) {}

    // Segments per input point (CSR); the indices must have been checked.
    void build_incidence() {
        Csr<i32> inc(std::size_t(N_), [&](auto&& add) {
            for (i32 k = 0; k < i32(seg_.size()); ++k) add(std::size_t(seg_[k]), k / 2);
        });
        inc_off_ = std::move(inc.start);
        inc_seg_ = std::move(inc.items);
    }

    // Validation of a graph whose points are triangulated (distinct, indices
    // checked).  A segment that is an edge of the triangulation has no point
    // on its interior and crosses no other edge.  Any other segment is
    // walked through the triangulation from its first endpoint: a vertex met
    // on the way lies on its interior, a crossed edge that is a segment
    // crosses it.  Two segments that are both not edges can cross inside the
    // triangles: those pairs are checked on a bucket grid.
    void check_against_mesh(const std::vector<char>& safe) const {
        std::vector<i32> unsafe;
        for (i32 s = 0; s < S_; ++s)
            if (!safe[s]) {
                walk_check(s);
                unsafe.push_back(s);
            }
        // Two segments that are not edges can cross inside the triangles.
        check_crossings(dt_.P, seg_, unsafe);
    }

    void walk_check(i32 s) const {
        const std::vector<Pt>& P = dt_.P;
        const Mesh& m = dt_.m;
        const i32 u = seg_[2 * s], v = seg_[2 * s + 1];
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
        const i32 h0 = dt_.m.vhe[u];
        i32 start = -1, h = h0;
        for (;;) {  // counter-clockwise around u, then clockwise from the hull
            if (wedge(h)) {
                start = h;
                break;
            }
            const i32 g = m.opp[prev_he(h)];
            if (g < 0) break;
            h = g;
            if (h == h0) break;
        }
        if (start < 0)
            for (h = h0;;) {
                const i32 o = m.opp[h];
                if (o < 0) break;
                h = next_he(o);
                if (h == h0) break;
                if (wedge(h)) {
                    start = h;
                    break;
                }
            }
        if (start < 0) throw std::logic_error("pmcdt: segment walk found no start");
        i32 e = next_he(start);
        for (i64 guard = 0; guard <= i64(m.tri.size()); ++guard) {
            const i32 x = m.tri[e], y = m.tri[next_he(e)];
            for (i32 j = inc_off_[x]; j < inc_off_[x + 1]; ++j) {
                const i32 t = inc_seg_[j];
                if (seg_[2 * t] + seg_[2 * t + 1] - x == y)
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

    bool has_triangles() const { return !dt_.m.tri.empty(); }

    // A budget of 0 (the compact profile's default): no Steiner point anywhere.  The
    // segments that are Delaunay edges are their own chains, the others constraints, put
    // into the Delaunay triangulation already built (after initial_edges()).  It is what
    // run() and apply_constraints() give for that budget, without conforming anything.
    ConformingResult without_steiner() {
        ConformingResult r;
        r.points = dt_.P;
        r.chain_offsets.resize(std::size_t(S_) + 1);
        r.chain_nodes.assign(seg_.begin(), seg_.end());
        std::vector<i32> C;
        for (i32 s = 0; s < S_; ++s) {
            r.chain_offsets[s] = 2 * s;
            if (initial_[s]) continue;
            r.constrained.push_back(s);
            C.push_back(seg_[2 * s]);
            C.push_back(seg_[2 * s + 1]);
        }
        r.chain_offsets[S_] = 2 * S_;
        Mesh m = std::move(dt_.m);  // the conformer is done with it
        if (!C.empty()) constrain_mesh(m, r.points, C);
        r.triangles = normalized_triangles(m.tri);
        return r;
    }

    // Per segment: is it an edge of the initial Delaunay triangulation?
    // Remembered: run() skips these segments unless a flip removed them.
    const std::vector<char>& initial_edges() {
        initial_.resize(S_);
        for (i32 s = 0; s < S_; ++s) initial_[s] = dt_.m.vhe[seg_[2 * s]] >= 0 &&
                                                  dt_.has_edge(seg_[2 * s], seg_[2 * s + 1]);
        return initial_;
    }

    ConformingResult run() {
        setup();
        if (dt_.m.tri.empty() && S_ > 0)
            throw std::invalid_argument(
                "conforming: the points are all collinear (or fewer than 3): there is no "
                "triangulation to conform to");
        const i64 bound = opt_.max_steiner >= 0 ? opt_.max_steiner : 16 * (i64(N_) + S_) + 4096;
        i64 inserted = 0;
        std::vector<PieceRef> stuck;
        // The queue starts with every segment, in order; those found to be
        // Delaunay edges by initial_edges() and not flipped away since are
        // skipped without a look at the mesh (the order of the rest is kept).
        for (i32 next_initial = 0;;) {
            PieceRef w;
            if (next_initial < S_) {
                const i32 s = next_initial++;
                if (!initial_.empty() && initial_[s] && !flipped_[s]) continue;
                w = {s, seg_[2 * s]};
            } else if (!work_.empty()) {
                w = work_.front();
                work_.pop_front();
            } else {
                break;
            }
            if (w.u >= N_ && !alive_[w.u - N_]) continue;  // dropped by a reset
            if (constrained_[w.s]) continue;
            const i32 v = next(w.s, w.u);
            if (dt_.has_edge(w.u, v)) continue;
            if (budget_of(w.s) >= 0 && used_[w.s] >= budget_of(w.s)) {
                // Conforming this segment costs more than naming it: keep it
                // as an explicit constraint, without Steiner points.
                make_constraint(w.s);
                continue;
            }
            if (plain_[w.s] && apex_[w.s] && used_[w.s] >= wedge_cap(w.s)) {
                if (budget_of(w.s) >= 0) {
                    make_constraint(w.s);
                    continue;
                }
                throw_thin_wedge(w.s);
            }
            if (inserted >= bound) {
                // Thin wedges are what usually runs into the bound: name the worst one.
                i32 worst = -1;
                for (i32 t = 0; t < S_; ++t)
                    if (plain_[t] && apex_[t] && used_[t] > wedge_cap(t) / 2 &&
                        (worst < 0 || used_[t] > used_[worst]))
                        worst = t;
                if (worst >= 0) throw_thin_wedge(worst);
                throw std::runtime_error(
                    "conforming: more than max_steiner=" + std::to_string(bound) +
                    " Steiner points needed (segment " + std::to_string(w.s) +
                    " still unconformed); the input has thin corridors: raise max_steiner or "
                    "use a budget");
            }
            const i32 p = split(w.s, w.u, v);
            if (p < 0) {
                if (reset_around(w.s, w.u, v)) {
                    // Retry the piece once its neighbourhood is conformed again.
                    // When only other segments were reset (this one already
                    // splits without projection) nothing else re-queues it, and
                    // dropping it here left a chain piece that is no edge.
                    work_.push_back(w);
                    continue;
                }
                if (budget_of(w.s) >= 0) {
                    make_constraint(w.s);
                    continue;
                }
                stuck.push_back(w);
                continue;
            }
            ++inserted;
            ++used_[w.s];
            if (dt_.P.size() > 2 * grid_items_) regrid();
            work_.push_back({w.s, w.u});
            work_.push_back({w.s, p});
        }
        if (!stuck.empty()) {
            std::vector<i32> names;
            for (const PieceRef& w : stuck)
                if ((w.u < N_ || alive_[w.u - N_]) && !dt_.has_edge(w.u, next(w.s, w.u))) names.push_back(w.s);
            std::sort(names.begin(), names.end());
            names.erase(std::unique(names.begin(), names.end()), names.end());
            if (!names.empty()) {
                std::string list;
                for (std::size_t i = 0; i < names.size() && i < 10; ++i)
                    list += (i ? ", " : "") + std::to_string(names[i]);
                if (names.size() > 10) list += " and " + std::to_string(names.size() - 10) + " more";
                throw Unconformable(
                    "conforming: segments " + list +
                    " cannot be conformed on the grid (no grid point within one cell of the "
                    "segment keeps the topology); refine the grid or keep them as constraints");
            }
        }
        if (opt_.remove_pass) removal_pass();
        ConformingResult r = output(inserted);
        return r;
    }

   private:
    const i32 N_, S_;
    const std::vector<i32>& seg_;
    const ConformingOptions& opt_;
    DynamicDelaunay dt_;
    std::vector<Frame> frame_;
    std::vector<i32> head_, tail_;                  // per segment: node after a, node before b
    std::vector<i32> nxt_, prv_, sseg_;             // per Steiner point (index - N)
    std::vector<char> alive_;                       // per Steiner point
    std::vector<char> plain_;                       // per segment: reset, split without projection
    std::vector<char> apex_;                        // per segment: bit 0 (1) its first (second)
                                                    // endpoint is the apex of a small angle
    std::vector<double> wedge_;                     // per segment: its smallest such angle
    std::vector<i32> wedge_with_;                   // per segment: the other side of that angle
    std::vector<char> constrained_;                 // per segment: kept as a constraint
    std::vector<i64> used_;                         // per segment: Steiner points inserted
    std::vector<i32> inc_off_, inc_seg_;            // CSR: segments at each input point
    std::vector<char> initial_;                     // per segment: an initial Delaunay edge
                                                    // (empty: not computed)
    std::vector<char> flipped_;                     // per segment: a piece of it was flipped away
    BucketGrid grid_;
    // Vertices per cell: the input points (never deleted) in a CSR with their
    // coordinates inline, scanned sequentially; the Steiner points in linked
    // lists in flat arrays (cheap to grow and shrink).
    struct CellPt {
        Pt p;
        i32 id;
    };
    std::vector<i32> istart_;
    std::vector<CellPt> ipts_;
    std::vector<i32> vhead_, vlink_;
    // Piece references whose quad may touch each cell, linked lists, each with
    // a box that holds every quad its piece can have (a piece only shrinks
    // under its reference: a merged piece gets a new one), so most are
    // rejected without a look at the chain.
    struct PieceBox {
        i32 s, u, link;
        i32 x0, y0, x1, y1;
    };
    std::vector<i32> phead_;
    std::vector<PieceBox> pref_;
    // The pieces present when the grid was built, in a CSR per cell (scanned
    // sequentially; most pieces are there): the same references, static.
    std::vector<i32> pstart_;
    std::vector<PieceBox> pstatic_;
    std::deque<PieceRef> work_;
    std::vector<i32> ring_;
    bool notify_ = true;
    std::size_t grid_items_ = 0;

    // The bucket grid adapts to the points: rebuilt (finer) whenever the number
    // of vertices doubles, so a cell keeps O(1) vertices on average even where
    // Steiner points concentrate.
    void regrid() {
        grid_items_ = dt_.P.size();
        std::vector<Pt> live;
        live.reserve(dt_.P.size());
        for (i32 i = 0; i < i32(dt_.P.size()); ++i)
            if (i < N_ || alive_[i - N_]) live.push_back(dt_.P[i]);
        grid_.init(live, live.size() + S_);
        reset_cells();
        for (i32 i = N_; i < i32(dt_.P.size()); ++i)
            if (alive_[i - N_]) add_vertex_cell(i);
        build_static_pieces();
    }

    // Every current piece referenced in the cells its quad may touch (CSR).
    void build_static_pieces() {
        Csr<PieceBox> pieces(grid_.size(), [&](auto&& add) {
            for (i32 s = 0; s < S_; ++s)
                for (i32 y = seg_[2 * s]; y != seg_[2 * s + 1]; y = next(s, y)) {
                    const i32 z = next(s, y);
                    const Box b = box_of(dt_.P[y], dt_.P[z]);
                    grid_.visit_strip(dt_.P[y], dt_.P[z], 2.0, [&](std::size_t c) {
                        add(c, PieceBox{s, y, -1, b.x0, b.y0, b.x1, b.y1});
                    });
                }
        });
        pstart_ = std::move(pieces.start);
        pstatic_ = std::move(pieces.items);
    }

    // Empty cells, then the input points bucketed (counting sort).
    void reset_cells() {
        vhead_.assign(grid_.size(), -1);
        vlink_.assign(dt_.P.size(), -1);
        phead_.assign(grid_.size(), -1);
        pref_.clear();
        Csr<CellPt> cells(grid_.size(), [&](auto&& add) {
            for (i32 i = 0; i < N_; ++i) add(grid_.cell(dt_.P[i]), CellPt{dt_.P[i], i});
        });
        istart_ = std::move(cells.start);
        ipts_ = std::move(cells.items);
    }
    // Calls f(id, point) for the vertices in cell c until f returns true;
    // returns whether it did.
    template <class F>
    bool any_vertex(std::size_t c, F&& f) const {
        for (i32 k = istart_[c]; k < istart_[c + 1]; ++k)
            if (f(ipts_[k].id, ipts_[k].p)) return true;
        for (i32 w = vhead_[c]; w >= 0; w = vlink_[w])
            if (f(w, dt_.P[w])) return true;
        return false;
    }
    void add_vertex_cell(i32 v) {  // a Steiner point
        if (i32(vlink_.size()) <= v) vlink_.resize(std::size_t(v) + 1, -1);
        const std::size_t c = grid_.cell(dt_.P[v]);
        vlink_[v] = vhead_[c];
        vhead_[c] = v;
    }
    void remove_vertex_cell(i32 v) {
        i32* x = &vhead_[grid_.cell(dt_.P[v])];
        while (*x != v) x = &vlink_[*x];
        *x = vlink_[v];
    }

    // Segments meeting another at an angle below opt_.small_angle (radians)
    // are split with concentric shells and midpoints only (plain_): near a
    // small angle the shells of the two segments must line up.  The
    // directions at a vertex are sorted by angle exactly (half-plane, then
    // cross product: no two are equal, segments do not overlap); a gap from
    // x counter-clockwise to y is small when cross(x, y) > 0, dot(x, y) > 0
    // and cross < tan(small_angle) dot (cross and dot exact in 64 bits).
    void mark_small_angles() {
        if (opt_.small_angle >= M_PI / 2) {
            // Not a threshold this test can express (it needs dot > 0); the
            // option is a development knob, never set this high.
            throw std::invalid_argument("conforming: small_angle must be below pi / 2");
        }
        const double tan_small = std::tan(opt_.small_angle);
        struct Dir {
            i64 x, y;
            i32 s;
        };
        auto half = [](const Dir& d) { return d.y < 0 || (d.y == 0 && d.x < 0); };
        auto small_gap = [&](const Dir& a, const Dir& b) {  // from a counter-clockwise to b
            const i64 cross = a.x * b.y - a.y * b.x, dot = a.x * b.x + a.y * b.y;
            return cross > 0 && dot > 0 && double(cross) < tan_small * double(dot);
        };
        std::vector<Dir> dirs;
        for (i32 v = 0; v < N_; ++v) {
            const i32 d = inc_off_[v + 1] - inc_off_[v];
            if (d < 2) continue;
            dirs.clear();
            for (i32 j = inc_off_[v]; j < inc_off_[v + 1]; ++j) {
                const i32 s = inc_seg_[j], w = seg_[2 * s] == v ? seg_[2 * s + 1] : seg_[2 * s];
                dirs.push_back({i64(dt_.P[w].x) - dt_.P[v].x, i64(dt_.P[w].y) - dt_.P[v].y, s});
            }
            if (d > 2)
                std::sort(dirs.begin(), dirs.end(), [&](const Dir& a, const Dir& b) {
                    const bool ha = half(a), hb = half(b);
                    if (ha != hb) return hb;
                    return a.x * b.y - a.y * b.x > 0;
                });
            for (i32 i = 0; i < d; ++i) {
                const Dir& x = dirs[i];
                const Dir& y = dirs[(i + 1) % d];
                if (small_gap(x, y)) {
                    plain_[x.s] = plain_[y.s] = 1;
                    const double angle = std::atan2(double(x.x * y.y - x.y * y.x),
                                                    double(x.x * y.x + x.y * y.y));
                    for (const auto& [t, o] : {std::pair{x.s, y.s}, std::pair{y.s, x.s}}) {
                        apex_[t] |= seg_[2 * t] == v ? 1 : 2;
                        if (angle < wedge_[t]) {
                            wedge_[t] = angle;
                            wedge_with_[t] = o;
                        }
                    }
                }
            }
        }
    }

    void setup() {
        grid_items_ = std::size_t(N_) + S_;
        frame_.resize(S_);
        plain_.assign(S_, 0);
        apex_.assign(S_, 0);
        wedge_.assign(S_, M_PI);
        wedge_with_.assign(S_, -1);
        constrained_.assign(S_, 0);
        used_.assign(S_, 0);
        flipped_.assign(S_, 0);
        head_.resize(S_);
        tail_.resize(S_);
        grid_.init(dt_.P, std::size_t(N_) + S_);
        reset_cells();
        if (inc_off_.empty()) build_incidence();
        if (opt_.small_angle > 0) mark_small_angles();
        for (i32 s = 0; s < S_; ++s) {
            const i32 a = seg_[2 * s], b = seg_[2 * s + 1];
            const Pt A = dt_.P[a], B = dt_.P[b];
            frame_[s] = {A, i64(B.x) - A.x, i64(B.y) - A.y};
            head_[s] = b;
            tail_[s] = a;
        }
        build_static_pieces();
    }

    i32 next(i32 s, i32 u) const { return u < N_ ? head_[s] : nxt_[u - N_]; }

    // Makes v follow u on the chain of segment s.
    void join(i32 s, i32 u, i32 v) {
        if (u < N_) head_[s] = v;
        else nxt_[u - N_] = v;
        if (v < N_) tail_[s] = u;
        else prv_[v - N_] = u;
    }
    i32 prev(i32 s, i32 v) const { return v < N_ ? tail_[s] : prv_[v - N_]; }

    // A box around every quad of piece (u, v) and of the pieces it splits
    // into: their nodes lie within one cell of the segment, between the
    // perpendiculars through u and v, so within 2 of the box of u and v.
    struct Box {
        i32 x0, y0, x1, y1;
        bool holds(Pt q) const { return q.x >= x0 && q.x <= x1 && q.y >= y0 && q.y <= y1; }
    };
    static Box box_of(Pt u, Pt v) {
        return {std::min(u.x, v.x) - 2, std::min(u.y, v.y) - 2, std::max(u.x, v.x) + 2,
                std::max(u.y, v.y) + 2};
    }

    void register_piece(i32 s, i32 u, i32 v) {
        const Box b = box_of(dt_.P[u], dt_.P[v]);
        grid_.visit_strip(dt_.P[u], dt_.P[v], 2.0, [&](std::size_t c) {
            pref_.push_back({s, u, phead_[c], b.x0, b.y0, b.x1, b.y1});
            phead_[c] = i32(pref_.size()) - 1;
        });
    }

    std::int64_t budget_of(i32 s) const {
        return opt_.segment_budget.empty() ? opt_.budget : opt_.segment_budget[std::size_t(s)];
    }

    // No vertex other than u, v and `skip` in the quad of (u, v) on segment s.
    bool quad_empty(i32 s, i32 u, i32 v, i32 skip) const {
        const Frame& f = frame_[s];
        const Pt U = dt_.P[u], V = dt_.P[v];
        const Box b = box_of(U, V);
        bool empty = true;
        grid_.visit_strip(U, V, 2.0, [&](std::size_t c) {
            if (empty && any_vertex(c, [&](i32 w, Pt W) {
                    return b.holds(W) && w != u && w != v && w != skip && in_quad(f, U, V, W);
                }))
                empty = false;
        });
        return empty;
    }

    // Does q lie in the quad of a current piece of a segment other than s?
    bool in_other_quad(Pt q, i32 s) const {
        auto hit = [&](const PieceBox& r) {
            if (q.x < r.x0 || q.x > r.x1 || q.y < r.y0 || q.y > r.y1 || r.s == s) return false;
            if (r.u >= N_ && !alive_[r.u - N_]) return false;
            return in_quad(frame_[r.s], dt_.P[r.u], dt_.P[next(r.s, r.u)], q);
        };
        const std::size_t c = grid_.cell(q);
        for (i32 k = pstart_[c]; k < pstart_[c + 1]; ++k)
            if (hit(pstatic_[k])) return true;
        for (i32 k = phead_[c]; k >= 0; k = pref_[k].link)
            if (hit(pref_[k])) return true;
        return false;
    }

    void on_flip(i32 a, i32 b) {
        if (!notify_) return;
        // Is a-b a piece?  A Steiner point knows its two chain neighbours; an
        // input point looks through its incident segments.
        if (b >= N_) std::swap(a, b);
        if (a >= N_) {
            const i32 k = a - N_;
            if (nxt_[k] == b) work_.push_back({sseg_[k], a});
            else if (prv_[k] == b) work_.push_back({sseg_[k], b});
            return;
        }
        for (i32 j = inc_off_[a]; j < inc_off_[a + 1]; ++j) {
            const i32 s = inc_seg_[j];
            if (seg_[2 * s] == a && head_[s] == b) work_.push_back({s, a});
            else if (seg_[2 * s + 1] == a && tail_[s] == b) work_.push_back({s, b});
            else continue;
            flipped_[s] = 1;
        }
    }

    // Target positions along the segment (parameter in [0, 1] of ab) for
    // splitting piece (u, v), best first.
    void targets(i32 s, i32 u, i32 v, std::vector<double>& out) const {
        const Frame& f = frame_[s];
        const double L2 = double(f.L2()), len = std::sqrt(L2);
        const double tu = double(f.D(dt_.P[u])) / L2, tv = double(f.D(dt_.P[v])) / L2;
        const double piece = (tv - tu) * len;
        out.clear();
        if (opt_.project && !plain_[s]) {
            // The vertex that blocks uv the most (largest angle u w v among the
            // vertices of the triangles crossed by uv): splitting at its
            // projection puts it outside the diametral circles of both halves.
            const i32 w = worst_blocker(u, v);
            if (w >= 0) {
                const double tw = double(f.D(dt_.P[w])) / L2;
                const double lo = tu + 0.2 * (tv - tu), hi = tu + 0.8 * (tv - tu);
                out.push_back(std::min(hi, std::max(lo, tw)));
            }
        }
        const bool uo = u < N_, vo = v < N_;
        if (plain_[s] && apex_[s]) {
            // Concentric shells around the apex of the small angle: the split lies at the
            // coarsest dyadic radius in the middle third of the piece, so the splits of the
            // segments in one thin wedge fall on common circles whatever their lengths.
            const bool from_a = from_apex_a(s, tu, tv);
            const double ru = (from_a ? tu : 1 - tv) * len, rv = (from_a ? tv : 1 - tu) * len;
            const double r = dyadic_between(ru + (rv - ru) / 3, ru + 2 * (rv - ru) / 3);
            if (r > ru && r < rv) out.push_back(from_a ? r / len : 1 - r / len);
        } else if (uo != vo && piece >= 3.0) {
            // Concentric shells: the power of two in (piece / 3, 2 piece / 3]
            // from the input vertex.
            const double r = std::exp2(std::floor(std::log2(piece * 2.0 / 3.0)));
            out.push_back(uo ? tu + r / len : tv - r / len);
        }
        for (const double l : {0.5, 1.0 / 3, 2.0 / 3, 0.25, 0.75, 0.125, 0.875})
            out.push_back(tu + l * (tv - tu));
    }

    // Shells around an apex cost about one point per halving of the segment; a segment
    // in a thin wedge that needs far more is one the grid cannot conform: its splits
    // and its neighbours' would have to lie on common circles to a fraction of a cell.
    i64 wedge_cap(i32 s) const { return 16 + 4 * i64(std::ceil(std::log2(std::sqrt(double(frame_[s].L2()))))); }

    [[noreturn]] void throw_thin_wedge(i32 s) const {
        const i32 t = wedge_with_[s];
        const i32 v = seg_[2 * s] == seg_[2 * t] || seg_[2 * s] == seg_[2 * t + 1] ? seg_[2 * s]
                                                                                  : seg_[2 * s + 1];
        char angle[32];
        std::snprintf(angle, sizeof angle, "%.4g", wedge_[s] * 180 / M_PI);
        throw std::runtime_error(
            "conforming: segments " + std::to_string(std::min(s, t)) + " and " +
            std::to_string(std::max(s, t)) + " cannot be conformed on the grid: they meet at " +
            angle + " degrees at point " + std::to_string(v) + " " + pt_str(dt_.P[v]) +
            ", too thin a wedge for the grid (the splits of the segments there would have to "
            "lie on common circles to a fraction of a cell); refine the grid or keep such "
            "segments as constraints (a budget)");
    }

    // The apex a shell split of piece (tu, tv) of segment s is measured from: the first
    // endpoint when it is an apex and the piece lies in the first half (or only it is one).
    bool from_apex_a(i32 s, double tu, double tv) const {
        return (apex_[s] & 1) && (!(apex_[s] & 2) || tu + tv <= 1.0);
    }

    // The multiple of the largest power of two that has one in [lo, hi] (0 < lo < hi).
    static double dyadic_between(double lo, double hi) {
        double p = std::exp2(std::floor(std::log2(hi)));
        while (std::ceil(lo / p) * p > hi) p *= 0.5;
        return std::ceil(lo / p) * p;
    }

    // Among the vertices of the triangles that segment uv crosses (uv is not
    // an edge), the one seeing uv under the largest angle; -1 if none found.
    i32 worst_blocker(i32 u, i32 v) const {
        const std::vector<Pt>& P = dt_.P;
        const Mesh& m = dt_.m;
        const Pt U = P[u], V = P[v];
        // The triangle at u whose wedge contains the direction of v.
        const i32 h0 = dt_.m.vhe[u];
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

    // Splits piece (u, v) of segment s; returns the new vertex or -1.
    i32 split(i32 s, i32 u, i32 v) {
        const Frame& f = frame_[s];
        const Pt U = dt_.P[u], V = dt_.P[v];
        const i64 Du = f.D(U), Dv = f.D(V);
        const i128 L2 = f.L2();
        std::vector<double> ts;
        targets(s, u, v, ts);
        std::vector<u64> tried;
        struct Cand {
            double d2;
            Pt p;
        };
        std::vector<Cand> cands;
        const bool shells = plain_[s] && apex_[s];
        const double len = std::sqrt(double(f.L2()));
        const bool from_a = shells && from_apex_a(s, double(Du) / double(L2), double(Dv) / double(L2));
        const Pt apex = dt_.P[seg_[from_a ? 2 * s : 2 * s + 1]];
        for (const double t : ts) {
            const double X = f.a.x + t * double(f.dx), Y = f.a.y + t * double(f.dy);
            const double r = (from_a ? t : 1 - t) * len;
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
                    if (shells) {  // on the shell's circle first: the wedge's splits line up
                        const double ex = double(x) - apex.x, ey = double(y) - apex.y;
                        d2 = std::fabs(std::sqrt(ex * ex + ey * ey) - r) * 16 + d2;
                    }
                    cands.push_back({d2, p});
                }
            std::sort(cands.begin(), cands.end(),
                      [](const Cand& a, const Cand& b) { return a.d2 < b.d2; });
            for (const Cand& c : cands) {
                const u64 key = point_key(c.p);
                if (std::find(tried.begin(), tried.end(), key) != tried.end()) continue;
                tried.push_back(key);
                const i32 p = try_insert(s, u, v, c.p);
                if (p >= 0) return p;
            }
        }
        return -1;
    }

    i32 try_insert(i32 s, i32 u, i32 v, Pt c) {
        // A grid point that is already a vertex, or outside the hull, is out.
        const DynamicDelaunay::Loc loc = dt_.locate(c, dt_.m.vhe[u]);
        if (loc.where == DynamicDelaunay::Where::Outside ||
            loc.where == DynamicDelaunay::Where::OnVertex)
            return -1;
        if (in_other_quad(c, s)) return -1;
        // The two new quads must be empty: check them with c as a vertex.
        const Frame& f = frame_[s];
        const Pt U = dt_.P[u], V = dt_.P[v];
        bool ok = true;
        for (const auto& [x, y] : {std::pair<Pt, Pt>{U, c}, std::pair<Pt, Pt>{c, V}}) {
            const Box b = box_of(x, y);
            grid_.visit_strip(x, y, 2.0, [&](std::size_t cell) {
                if (ok && any_vertex(cell, [&](i32 w, Pt W) {
                        return b.holds(W) && w != u && w != v && in_quad(f, x, y, W);
                    }))
                    ok = false;
            });
            if (!ok) return -1;
        }
        const i32 p = dt_.add_point(c);
        nxt_.push_back(v);
        prv_.push_back(u);
        sseg_.push_back(s);
        alive_.push_back(1);
        dt_.insert(p, loc, [this](i32 a, i32 b) { on_flip(a, b); });
        join(s, u, p);
        join(s, p, v);
        add_vertex_cell(p);
        register_piece(s, u, p);
        register_piece(s, p, v);
        return p;
    }

    // A piece found no usable split point.  Blocking Steiner points placed by
    // projection break the symmetry that concentric shells rely on near small
    // angles, so the segment and the segments owning Steiner points near the
    // piece are reset to their two endpoints and conformed again with shells
    // and midpoints only.  Each segment is reset at most once, so this ends;
    // returns false when nothing could be reset.
    bool reset_around(i32 s, i32 u, i32 v) {
        std::vector<i32> owners{s};
        const Frame& f = frame_[s];
        const double len = std::sqrt(double(f.L2()));
        grid_.visit_strip(dt_.P[u], dt_.P[v], 3.0, [&](std::size_t c) {
            for (i32 w = vhead_[c]; w >= 0; w = vlink_[w])
                if (w >= N_ && std::fabs(double(f.H(dt_.P[w]))) <= 3.0 * len)
                    owners.push_back(sseg_[w - N_]);
        });
        std::sort(owners.begin(), owners.end());
        owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
        bool changed = false;
        for (const i32 t : owners) {
            if (plain_[t] || constrained_[t]) continue;
            plain_[t] = 1;
            changed = true;
            reset(t);
        }
        return changed;
    }

    void make_constraint(i32 s) {
        constrained_[s] = 1;
        reset(s);
    }

    void reset(i32 t) {
        const i32 a = seg_[2 * t], b = seg_[2 * t + 1];
        const bool saved = notify_;
        notify_ = false;  // deletions only add edges: no piece is flipped away
        i32 x = head_[t], last = a;
        while (x != b) {
            const i32 k = x - N_, nx = nxt_[k];
            // Keep x when the piece last -> nx would hold a vertex between it and the
            // segment (as every other deletion checks), or when x is on the hull.
            if (quad_empty(t, last, nx, x) && dt_.remove(x)) {
                alive_[k] = 0;
                remove_vertex_cell(x);
                join(t, last, nx);
            } else {
                last = x;
            }
            x = nx;
        }
        notify_ = saved;
        for (i32 y = a; y != b; y = next(t, y)) {
            register_piece(t, y, next(t, y));
            work_.push_back({t, y});
        }
    }

    // Would u-v be a Delaunay edge once p (between u and v on a chain) is
    // deleted?  Deleting p re-triangulates its cavity with the Delaunay
    // triangulation of its link vertices and changes nothing else, so uv must
    // cross the cavity (no link edge in the way) and, among the link vertices,
    // the apex on each side of uv (the one whose circle through u, v holds no
    // other vertex of that side) must not lie in the other apex's circle.
    // Exact, with the canonical perturbation; the deletion that follows
    // confirms it anyway.
    bool removable(i32 p, i32 u, i32 v) {
        const std::vector<Pt>& P = dt_.P;
        const Mesh& m = dt_.m;
        ring_.clear();
        const i32 h0 = dt_.m.vhe[p];
        i32 h = h0;
        do {
            if (m.opp[h] < 0) return false;  // hull vertex
            ring_.push_back(m.tri[next_he(h)]);
            h = m.opp[prev_he(h)];
            if (h < 0) return false;
        } while (h != h0);
        const Pt U = P[u], V = P[v];
        i32 l = -1, r = -1;
        const std::size_t d = ring_.size();
        for (std::size_t i = 0; i < d; ++i) {
            const i32 x = ring_[i], y = ring_[(i + 1) % d];
            if (x != u && x != v) {
                const i64 o = orient(U, V, P[x]);
                if (o == 0) {
                    if (on_interior(U, V, P[x])) return false;
                } else if (o > 0) {
                    if (l < 0 || incircle_perturbed(U, V, P[l], P[x])) l = x;
                } else {
                    if (r < 0 || incircle_perturbed(V, U, P[r], P[x])) r = x;
                }
            }
            if (x == u || x == v || y == u || y == v) continue;
            // Link edge x-y must not cross uv.
            const i64 o1 = orient(U, V, P[x]), o2 = orient(U, V, P[y]);
            const i64 o3 = orient(P[x], P[y], U), o4 = orient(P[x], P[y], V);
            if (sign(o1) * sign(o2) <= 0 && sign(o3) * sign(o4) <= 0) return false;
        }
        if (l < 0 || r < 0) return false;
        return !incircle_perturbed(U, V, P[l], P[r]);
    }

    void removal_pass() {
        notify_ = false;
        const i32 K = i32(nxt_.size());
        // removable(p) depends only on the star of p (and its chain
        // neighbours, which are in it); a deletion changes the stars of the
        // deleted point's link vertices only.  So a point that failed that test
        // is not tested again until a neighbour goes: the same answers, once.
        std::vector<char> settled(K, 0);
        for (int pass = 0; pass < 3; ++pass) {
            i32 removed = 0;
            for (i32 k = 0; k < K; ++k) {
                if (!alive_[k] || settled[k]) continue;
                const i32 p = N_ + k, s = sseg_[k], u = prv_[k], v = nxt_[k];
                if (!removable(p, u, v)) {
                    settled[k] = 1;
                    continue;
                }
                if (!quad_empty(s, u, v, p)) continue;
                if (!dt_.remove(p)) continue;
                if (!dt_.has_edge(u, v)) {
                    // Put it back: the canonical triangulation is unique, so this
                    // restores exactly the triangles before the deletion.
                    dt_.insert(p, dt_.locate(dt_.P[p], dt_.m.vhe[u]), [](i32, i32) {});
                    continue;
                }
                alive_[k] = 0;
                ++removed;
                for (const i32 x : ring_)  // p's link, from removable(p)
                    if (x >= N_) settled[x - N_] = 0;
                join(s, u, v);
                remove_vertex_cell(p);
                register_piece(s, u, v);
            }
            if (removed == 0) break;
        }
        notify_ = true;
    }

    ConformingResult output(i64 inserted) const {
        ConformingResult r;
        r.inserted = inserted;
        const i32 K = i32(nxt_.size());
        std::vector<i32> id(std::size_t(N_) + K, -1);
        r.points.assign(dt_.P.begin(), dt_.P.begin() + N_);
        for (i32 i = 0; i < N_; ++i) id[i] = i;
        for (i32 k = 0; k < K; ++k)
            if (alive_[k]) {
                id[N_ + k] = i32(r.points.size());
                r.points.push_back(dt_.P[N_ + k]);
                r.steiner_segment.push_back(sseg_[k]);
            }
        std::vector<i32> tri;
        tri.reserve(dt_.m.tri.size());
        dt_.for_each_triangle([&](i32 a, i32 b, i32 c) {
            tri.push_back(id[a]);
            tri.push_back(id[b]);
            tri.push_back(id[c]);
        });
        r.triangles = normalized_triangles(tri);
        r.chain_offsets.reserve(std::size_t(S_) + 1);
        r.chain_offsets.push_back(0);
        for (i32 s = 0; s < S_; ++s) {
            const i32 a = seg_[2 * s], b = seg_[2 * s + 1];
            r.chain_nodes.push_back(a);
            for (i32 x = head_[s]; x != b; x = nxt_[x - N_]) r.chain_nodes.push_back(id[x]);
            r.chain_nodes.push_back(b);
            r.chain_offsets.push_back(i32(r.chain_nodes.size()));
            if (constrained_[s]) r.constrained.push_back(s);
        }
        return r;
    }
};

}  // namespace

ConformingResult conforming_mesh(const std::vector<Pt>& P, const std::vector<i32>& seg,
                                 const ConformingOptions& opt) {
    ConformingResult r;
    bool constrained_already = false;  // without_steiner() built the constrained triangulation
    try {
        Conformer c(P, seg, opt);  // the Delaunay triangulation names duplicate points
        check_segment_indices(P, seg);
        // Segments that already are Delaunay edges need no geometric check.
        const std::vector<char>& safe = c.initial_edges();
        c.build_incidence();
        if (c.has_triangles()) c.check_against_mesh(safe);
        else validate_pslg(P, seg);
        if (opt.budget == 0 && opt.segment_budget.empty() && c.has_triangles()) {
            r = c.without_steiner();
            constrained_already = true;
        } else {
            r = c.run();
        }
    } catch (const Unconformable&) {
        if (!opt.project) throw;
        // Projected split points can break the symmetry of concentric shells
        // in hair-thin wedges; conform again with shells and midpoints only.
        ConformingOptions plain = opt;
        plain.project = false;
        r = Conformer(P, seg, plain).run();
    }
    if (!r.constrained.empty() && !constrained_already) apply_constraints(r, seg, i32(P.size()));
    // Never return a wrong result silently: the chain edges are always checked
    // (linear: about 1 ms of 40 on counties-10m); the rest with `verify`.
    check_chain_edges(r);
    if (opt.verify) verify_conforming(r, seg, i32(P.size()));
    return r;
}

}  // namespace pmcdt
