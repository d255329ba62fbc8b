// The conformer's piece index: vertices and chain pieces by bucket-grid cell,
// for the topology tests the conformer makes at every step (no vertex in the
// quad of any piece: the region between the piece and its segment, bounded by
// the perpendiculars through its two nodes).  Only a search structure; every
// decision is an exact test (in_quad).
#pragma once

#include <cstddef>
#include <vector>

#include "bucket_grid.hpp"
#include "conforming_chains.hpp"

namespace pmcdt {

// A box around every quad of piece (u, v) and of the pieces it splits into:
// their nodes lie within one cell of the segment, between the perpendiculars
// through u and v, so within 2 of the box of u and v.
struct Box {
    i32 x0, y0, x1, y1;
    bool holds(Pt q) const { return q.x >= x0 && q.x <= x1 && q.y >= y0 && q.y <= y1; }
};
Box box_of(Pt u, Pt v);

class PieceIndex {
   public:
    // P grows as Steiner points are added; both are read, never written.
    PieceIndex(const std::vector<Pt>& P, const Chains& chains) : P_(P), c_(chains) {}

    // Buckets the live vertices and every current piece on a grid sized for
    // the live vertices and the segments.
    void build();

    void add_vertex(i32 v);     // a Steiner point
    void remove_vertex(i32 v);  // a Steiner point
    // Piece (u, v) of segment s, in the cells its quads may touch (a piece only
    // shrinks under its reference: a merged piece gets a new one).
    void register_piece(i32 s, i32 u, i32 v);

    // No vertex other than u, v and `skip` in the quad of piece (u, v) of s.
    bool quad_empty(i32 s, i32 u, i32 v, i32 skip) const;
    // Would splitting piece (u, v) of s at c (not a vertex yet) leave both new
    // quads empty?
    bool split_quads_empty(i32 s, i32 u, i32 v, Pt c) const;
    // Does q lie in the quad of a current piece of a segment other than s?
    bool in_other_quad(Pt q, i32 s) const;

    // f(w) for the Steiner points in the cells within r of segment uv (and maybe a few more).
    template <class F>
    void steiner_near(Pt u, Pt v, double r, F&& f) const {
        grid_.visit_strip(u, v, r, [&](std::size_t c) {
            for (i32 w = vhead_[c]; w >= 0; w = vlink_[w]) f(w);
        });
    }

   private:
    struct CellPt {
        Pt p;
        i32 id;
    };
    struct PieceBox {
        i32 s, u, link;
        Box box;
    };
    const std::vector<Pt>& P_;
    const Chains& c_;
    BucketGrid grid_;
    // Vertices per cell: the input points (never deleted) in a CSR with their
    // coordinates inline, scanned sequentially; the Steiner points in linked
    // lists in flat arrays (cheap to grow and shrink).
    Csr<CellPt> inputs_;
    std::vector<i32> vhead_, vlink_;
    // Pieces per cell: those present when the grid was built in a CSR (most
    // pieces are there), later ones in linked lists; each with a box holding
    // every quad its piece can have, so most are rejected without a look at
    // the chain.
    Csr<PieceBox> static_;
    std::vector<i32> phead_;
    std::vector<PieceBox> pref_;

    // Calls f(id, point) for the vertices in cell c until f returns true;
    // returns whether it did.
    template <class F>
    bool any_vertex(std::size_t c, F&& f) const {
        for (i32 k = inputs_.begin(c); k < inputs_.end(c); ++k)
            if (f(inputs_.items[k].id, inputs_.items[k].p)) return true;
        for (i32 w = vhead_[c]; w >= 0; w = vlink_[w])
            if (f(w, P_[w])) return true;
        return false;
    }
    // No vertex but u, v and skip in the quad of (U, V) on segment s's frame.
    bool strip_empty(const Frame& f, Pt U, Pt V, i32 u, i32 v, i32 skip) const;
};

}  // namespace pmcdt
