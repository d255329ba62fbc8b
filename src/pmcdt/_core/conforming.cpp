// Conforming Delaunay triangulation on the integer grid: the refinement loop
// and the driver.
//
// Start from the canonical Delaunay triangulation of the input points and keep
// it dynamic (locate.hpp).  Each input segment is a chain of nodes
// (conforming_chains.hpp).  A piece is fine when it is an edge of the current
// triangulation (the opposite angles sum to at most 180 degrees under the
// canonical perturbation: weaker than a Gabriel test, so fewer splits).  A
// piece that is not fine is split at a grid point near the segment
// (conforming_split.hpp); pieces that a later insertion flips away are queued
// again.  At the end the removal pass (conforming_removal.hpp) deletes every
// Steiner point whose two pieces can merge into one fine piece.
//
// Topology.  Rounding a split point to the grid bends the chain off the
// segment by up to one cell.  For a piece (u, v) of segment (a, b) the *quad*
// is the closed region between the piece and the segment, bounded by the
// perpendiculars to ab through u and v.  The nodes of a chain advance strictly
// along ab, so the quads of a segment tile the polygon a, s1, ..., sk, b.  The
// conformer keeps one invariant at every step: no vertex lies in any quad
// (other than the quad's own two nodes).  It holds for the input (no point on
// a segment), a split point is accepted only when it lies in no other quad and
// its two new quads are empty (conforming_index.hpp), and deleting a vertex
// cannot fill a quad.  With chains made of Delaunay edges this is what
// guarantees that straightening the chains gives back the input graph.
//
// Termination.  Every split shortens a piece, the number of Steiner points is
// bounded by an explicit cap, and a piece with no usable grid point first
// resets the segments around it to shells-only splitting (once per segment,
// conforming_reset.hpp), then is reported -- or, with a budget, kept as an
// explicit constraint -- never retried forever.  If projection splits left a
// piece unconformable, the whole run is repeated with shells and midpoints
// only.
//
// Budget.  A segment that would need more than `budget` Steiner points loses
// them and stays an explicit constraint; the output triangles are then the
// canonical constrained Delaunay triangulation (constrained.hpp).  Chains of
// the conformed segments are Delaunay edges, hence constrained Delaunay edges
// unless they cross a constraint; such segments become constraints as well
// (conforming_constraints.cpp).
#include "conforming.hpp"

#include <algorithm>
#include <exception>
#include <deque>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "conforming_detail.hpp"
#include "conforming_index.hpp"
#include "conforming_input.hpp"
#include "conforming_output.hpp"
#include "conforming_removal.hpp"
#include "conforming_reset.hpp"
#include "conforming_split.hpp"
#include "delaunay.hpp"
#include "locate.hpp"
#include "pslg.hpp"

namespace pmcdt {

namespace {

struct PieceRef {
    i32 s, u;
};

// The refinement of one run: splits pieces until every chain is made of
// Delaunay edges (or kept as a constraint), then the removal pass.
class Refiner {
   public:
    Refiner(DynamicDelaunay& dt, const std::vector<i32>& seg, const Csr<i32>& incidence,
            const std::vector<char>& on_mesh, const ConformingOptions& opt, bool project,
            bool lines)
        : N_(i32(dt.P.size())), S_(i32(seg.size() / 2)), opt_(opt), inc_(incidence),
          initial_(on_mesh), dt_(dt), c_(dt.P, seg), index_(dt.P, c_),
          policy_(dt.P, c_, project, lines), constrained_(S_, 0), used_(S_, 0), flipped_(S_, 0) {
        grid_items_ = std::size_t(N_) + S_;
        index_.build();
        policy_.set_shell_window(opt_.shell_from, opt_.shell_to);
        if (opt_.small_angle > 0) policy_.mark_small_angles(inc_, opt_.small_angle, opt_.fan_angle);
    }

    ConformingResult run();
    // Does this run differ from one without line shells?
    bool lines_used() const { return policy_.lines_used(); }
    // Steiner points inserted on segments split at shells around a small angle.
    i64 wedge_points() const {
        i64 n = 0;
        for (i32 s = 0; s < S_; ++s) n += policy_.in_wedge(s) ? used_[s] : 0;
        return n;
    }

   private:
    const i32 N_, S_;
    const ConformingOptions& opt_;
    const Csr<i32>& inc_;                // segments at each input point
    const std::vector<char>& initial_;   // per segment: an edge of the initial triangulation
    DynamicDelaunay& dt_;
    Chains c_;
    PieceIndex index_;
    SplitPolicy policy_;
    std::vector<char> constrained_;      // per segment: kept as a constraint
    std::vector<i64> used_;              // per segment: Steiner points inserted
    std::vector<char> flipped_;          // per segment: a piece of it was flipped away
    std::deque<PieceRef> work_;
    std::size_t grid_items_;

    std::int64_t budget_of(i32 s) const {
        return opt_.segment_budget.empty() ? opt_.budget : opt_.segment_budget[std::size_t(s)];
    }
    i32 split(i32 s, i32 u, i32 v);
    i32 try_insert(i32 s, i32 u, i32 v, Pt c);
    void on_flip(i32 a, i32 b);
    bool reset_around(i32 s, i32 u, i32 v);
    void reset(i32 t) {
        reset_chain(dt_, c_, index_, t);
        c_.for_each_piece(t, [&](i32 y, i32) { work_.push_back({t, y}); });
    }
    void make_constraint(i32 s) {
        constrained_[s] = 1;
        reset(s);
    }
    [[noreturn]] void throw_bound(i64 bound, i32 s) const;
    void report_stuck(const std::vector<PieceRef>& stuck) const;
};

ConformingResult Refiner::run() {
    if (dt_.m.tri.empty() && S_ > 0)
        throw std::invalid_argument(
            "conforming: the points are all collinear (or fewer than 3): there is no "
            "triangulation to conform to");
    const i64 bound = opt_.max_steiner >= 0 ? opt_.max_steiner : 16 * (i64(N_) + S_) + 4096;
    i64 inserted = 0;
    std::vector<PieceRef> stuck;
    // The queue starts with every segment, in order; those that were Delaunay
    // edges at the start and not flipped away since are skipped without a look
    // at the mesh (the order of the rest is kept).
    for (i32 next_initial = 0;;) {
        PieceRef w;
        if (next_initial < S_) {
            const i32 s = next_initial++;
            if (initial_[s] && !flipped_[s]) continue;
            w = {s, c_.first(s)};
        } else if (!work_.empty()) {
            w = work_.front();
            work_.pop_front();
        } else {
            break;
        }
        if (!c_.live(w.u)) continue;  // dropped by a reset
        if (constrained_[w.s]) continue;
        const i32 v = c_.next(w.s, w.u);
        if (dt_.has_edge(w.u, v)) continue;
        if (budget_of(w.s) >= 0 && used_[w.s] >= budget_of(w.s)) {
            // Conforming this segment costs more than naming it: keep it
            // as an explicit constraint, without Steiner points.
            make_constraint(w.s);
            continue;
        }
        if (policy_.in_wedge(w.s) && used_[w.s] >= policy_.wedge_cap(w.s)) {
            if (budget_of(w.s) >= 0) {
                make_constraint(w.s);
                continue;
            }
            policy_.throw_thin_wedge(w.s);
        }
        if (inserted >= bound) throw_bound(bound, w.s);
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
        if (dt_.P.size() > 2 * grid_items_) {
            // Finer cells as the vertices double: O(1) vertices per cell on
            // average even where Steiner points concentrate.
            grid_items_ = dt_.P.size();
            index_.build();
        }
        work_.push_back({w.s, w.u});
        work_.push_back({w.s, p});
    }
    report_stuck(stuck);
    if (opt_.remove_pass) removal_pass(dt_, c_, index_);
    return chains_result(dt_, c_, constrained_, inserted);
}

// Thin wedges are what usually runs into the bound: name the worst one.
void Refiner::throw_bound(i64 bound, i32 s) const {
    i32 worst = -1;
    for (i32 t = 0; t < S_; ++t)
        if (policy_.in_wedge(t) && used_[t] > policy_.wedge_cap(t) / 2 &&
            (worst < 0 || used_[t] > used_[worst]))
            worst = t;
    if (worst >= 0) policy_.throw_thin_wedge(worst);
    throw std::runtime_error("conforming: more than max_steiner=" + std::to_string(bound) +
                             " Steiner points needed (segment " + std::to_string(s) +
                             " still unconformed); the input has thin corridors: raise "
                             "max_steiner or use a budget");
}

void Refiner::report_stuck(const std::vector<PieceRef>& stuck) const {
    std::vector<i32> names;
    for (const PieceRef& w : stuck)
        if (c_.live(w.u) && !dt_.has_edge(w.u, c_.next(w.s, w.u))) names.push_back(w.s);
    if (names.empty()) return;
    std::sort(names.begin(), names.end());
    names.erase(std::unique(names.begin(), names.end()), names.end());
    std::string list;
    for (std::size_t i = 0; i < names.size() && i < 10; ++i)
        list += (i ? ", " : "") + std::to_string(names[i]);
    if (names.size() > 10) list += " and " + std::to_string(names.size() - 10) + " more";
    throw Unconformable("conforming: segments " + list +
                        " cannot be conformed on the grid (no grid point within one cell of the "
                        "segment keeps the topology); refine the grid or keep them as "
                        "constraints");
}

// Splits piece (u, v) of segment s; returns the new vertex or -1.
i32 Refiner::split(i32 s, i32 u, i32 v) {
    i32 p = -1;
    policy_.each_candidate(dt_.m, s, u, v, [&](Pt c) {
        p = try_insert(s, u, v, c);
        return p >= 0;
    });
    return p;
}

i32 Refiner::try_insert(i32 s, i32 u, i32 v, Pt c) {
    // A grid point that is already a vertex, or outside the hull, is out.
    const DynamicDelaunay::Loc loc = dt_.locate(c, dt_.m.vhe[u]);
    if (loc.where == DynamicDelaunay::Where::Outside ||
        loc.where == DynamicDelaunay::Where::OnVertex)
        return -1;
    if (index_.in_other_quad(c, s) || !index_.split_quads_empty(s, u, v, c)) return -1;
    const i32 p = dt_.add_point(c);
    c_.add_steiner(s, u, v);
    dt_.insert(p, loc, [this](i32 a, i32 b) { on_flip(a, b); });
    c_.join(s, u, p);
    c_.join(s, p, v);
    index_.add_vertex(p);
    index_.register_piece(s, u, p);
    index_.register_piece(s, p, v);
    return p;
}

// Is the flipped edge a-b a piece?  A Steiner point knows its two chain
// neighbours; an input point looks through its incident segments.
void Refiner::on_flip(i32 a, i32 b) {
    if (b >= N_) std::swap(a, b);
    if (a >= N_) {
        const i32 k = a - N_;
        if (c_.nxt[k] == b) work_.push_back({c_.sseg[k], a});
        else if (c_.prv[k] == b) work_.push_back({c_.sseg[k], b});
        return;
    }
    for (i32 j = inc_.begin(a); j < inc_.end(a); ++j) {
        const i32 s = inc_.items[j];
        if (c_.first(s) == a && c_.head[s] == b) work_.push_back({s, a});
        else if (c_.second(s) == a && c_.tail[s] == b) work_.push_back({s, b});
        else continue;
        flipped_[s] = 1;
    }
}

// Resets segment s and the segments owning Steiner points near its piece
// (u, v) to shells-only splitting, each at most once, so this ends; returns
// false when nothing could be reset.
bool Refiner::reset_around(i32 s, i32 u, i32 v) {
    bool changed = false;
    for (const i32 t : segments_near(dt_.P, c_, index_, s, u, v)) {
        if (policy_.plain(t) || constrained_[t]) continue;
        policy_.make_plain(t);
        changed = true;
        reset(t);
    }
    return changed;
}

// The refinement with its retries, each from the Delaunay triangulation: a
// piece left unconformable or a thin wedge out of shells is conformed again
// without projected split points (they can break the symmetry of concentric
// shells), then with shells on grid lines across each fan (exact on the grid,
// where circles are not: near the apex of a hair-thin fan that decides).  If
// all fail, the first failure is reported.
ConformingResult refine_with_shells(const std::vector<Pt>& P, DynamicDelaunay& dt,
                                    const std::vector<i32>& seg, const Csr<i32>& incidence,
                                    const std::vector<char>& on_mesh,
                                    const ConformingOptions& opt, i64& wedge_points,
                                    bool& lines_run) {
    std::vector<std::pair<bool, bool>> runs{{opt.project, false}};  // (project, lines)
    if (opt.project) runs.push_back({false, false});
    runs.push_back({false, true});
    std::exception_ptr first;
    for (const auto& [project, lines] : runs) {
        try {
            lines_run = lines;
            if (!first) {
                Refiner once(dt, seg, incidence, on_mesh, opt, project, lines);
                ConformingResult r = once.run();
                wedge_points = once.wedge_points();
                return r;
            }
            DynamicDelaunay fresh(P, delaunay_mesh(P));
            Refiner again(fresh, seg, incidence, on_mesh, opt, project, lines);
            if (lines && !again.lines_used()) break;  // the run before, again
            ConformingResult r = again.run();
            wedge_points = again.wedge_points();
            return r;
        } catch (const Unconformable&) {
            if (!first) first = std::current_exception();
        }
    }
    std::rethrow_exception(first);
}

// Shells around the apex of a thin wedge need their points on common circles,
// which rounding to the grid only approximates (near a grid axis a circle holds
// grid points only every few tenths of a cell): on some fans plain projection
// splits (no shells), shells on grid lines across each fan (exact on the grid),
// or shells in the outer part of each piece (where r theta^2, the room the
// Delaunay test leaves, is larger) need fewer points.  When shells took points,
// those runs are tried too, each bounded by the points of the best run so far,
// and the result with the fewest Steiner points is kept (any Steiner set is
// valid; decoders read it).
ConformingResult refine(const std::vector<Pt>& P, DynamicDelaunay& dt,
                        const std::vector<i32>& seg, const Csr<i32>& incidence,
                        const std::vector<char>& on_mesh, const ConformingOptions& opt) {
    i64 wedge_points = 0;
    bool lines_run = false;
    ConformingResult best =
        refine_with_shells(P, dt, seg, incidence, on_mesh, opt, wedge_points, lines_run);
    const bool unbudgeted = opt.budget < 0 && opt.segment_budget.empty();
    if (wedge_points == 0 || !unbudgeted || !opt.project) return best;
    ConformingOptions plain = opt, outer = opt;
    plain.small_angle = 0;
    outer.shell_from = 0.55, outer.shell_to = 0.7;
    using Run = std::pair<const ConformingOptions*, bool>;  // (options, lines)
    for (const auto& [o, lines] : {Run{&plain, false}, Run{&opt, true}, Run{&outer, false}}) {
        if (lines && lines_run) continue;  // the shells' run had them already
        ConformingOptions bounded = *o;
        bounded.max_steiner = best.inserted;
        try {
            DynamicDelaunay fresh(P, delaunay_mesh(P));
            Refiner again(fresh, seg, incidence, on_mesh, bounded, !lines, lines);
            if (lines && !again.lines_used()) continue;  // the shells' run again
            ConformingResult r = again.run();
            if (r.steiner_segment.size() < best.steiner_segment.size()) best = std::move(r);
        } catch (const std::runtime_error&) {
            // More points than the best run, or a piece it cannot split: that run stands.
        }
    }
    return best;
}

}  // namespace

// The driver: validate on the Delaunay triangulation, then either the short
// path of a budget of 0 (every non-Delaunay segment a constraint) or the
// refinement; the constraint fall-back; the checks.
ConformingResult conforming_mesh(const std::vector<Pt>& P, const std::vector<i32>& seg,
                                 const ConformingOptions& opt) {
    DynamicDelaunay dt(P, delaunay_mesh(P));  // names duplicate points
    check_index_pairs(i32(P.size()), seg, "segment");
    const std::vector<char> on_mesh = delaunay_segments(dt.m, seg);
    const Csr<i32> incidence = segment_incidence(i32(P.size()), seg);
    const bool triangles = !dt.m.tri.empty();
    if (triangles) check_segments_on_mesh(P, dt.m, seg, incidence, on_mesh);
    else validate_pslg(P, seg);
    ConformingResult r;
    if (opt.budget == 0 && opt.segment_budget.empty() && triangles) {
        r = without_steiner(P, std::move(dt.m), seg, on_mesh);
    } else {
        r = refine(P, dt, seg, incidence, on_mesh, opt);
        if (!r.constrained.empty()) apply_constraints(r, seg, i32(P.size()));
    }
    // Never return a wrong result silently: the chain edges are always checked
    // (linear: about 1 ms of 40 on counties-10m); the rest with `verify`.
    check_chain_edges(r);
    if (opt.verify) verify_conforming(r, seg, i32(P.size()));
    return r;
}

}  // namespace pmcdt
