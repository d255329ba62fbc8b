// The conformer's piece index (conforming_index.hpp).
#include "conforming_index.hpp"

#include <algorithm>

namespace pmcdt {

Box box_of(Pt u, Pt v) {
    return {std::min(u.x, v.x) - 2, std::min(u.y, v.y) - 2, std::max(u.x, v.x) + 2,
            std::max(u.y, v.y) + 2};
}

void PieceIndex::build() {
    std::vector<Pt> live;
    live.reserve(P_.size());
    for (i32 i = 0; i < i32(P_.size()); ++i)
        if (c_.live(i)) live.push_back(P_[i]);
    grid_.init(live, live.size() + std::size_t(c_.S));
    vhead_.assign(grid_.size(), -1);
    vlink_.assign(P_.size(), -1);
    phead_.assign(grid_.size(), -1);
    pref_.clear();
    inputs_ = Csr<CellPt>(grid_.size(), [&](auto&& add) {
        for (i32 i = 0; i < c_.N; ++i) add(grid_.cell(P_[i]), CellPt{P_[i], i});
    });
    for (i32 i = c_.N; i < i32(P_.size()); ++i)
        if (c_.live(i)) add_vertex(i);
    static_ = Csr<PieceBox>(grid_.size(), [&](auto&& add) {
        for (i32 s = 0; s < c_.S; ++s)
            c_.for_each_piece(s, [&](i32 y, i32 z) {
                const Box b = box_of(P_[y], P_[z]);
                grid_.visit_strip(P_[y], P_[z], 2.0,
                                  [&](std::size_t c) { add(c, PieceBox{s, y, -1, b}); });
            });
    });
}

void PieceIndex::add_vertex(i32 v) {
    if (i32(vlink_.size()) <= v) vlink_.resize(std::size_t(v) + 1, -1);
    const std::size_t c = grid_.cell(P_[v]);
    vlink_[v] = vhead_[c];
    vhead_[c] = v;
}

void PieceIndex::remove_vertex(i32 v) {
    i32* x = &vhead_[grid_.cell(P_[v])];
    while (*x != v) x = &vlink_[*x];
    *x = vlink_[v];
}

void PieceIndex::register_piece(i32 s, i32 u, i32 v) {
    const Box b = box_of(P_[u], P_[v]);
    grid_.visit_strip(P_[u], P_[v], 2.0, [&](std::size_t c) {
        pref_.push_back({s, u, phead_[c], b});
        phead_[c] = i32(pref_.size()) - 1;
    });
}

bool PieceIndex::strip_empty(const Frame& f, Pt U, Pt V, i32 u, i32 v, i32 skip) const {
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

bool PieceIndex::quad_empty(i32 s, i32 u, i32 v, i32 skip) const {
    return strip_empty(c_.frame[s], P_[u], P_[v], u, v, skip);
}

bool PieceIndex::split_quads_empty(i32 s, i32 u, i32 v, Pt c) const {
    const Frame& f = c_.frame[s];
    return strip_empty(f, P_[u], c, u, v, -1) && strip_empty(f, c, P_[v], u, v, -1);
}

bool PieceIndex::in_other_quad(Pt q, i32 s) const {
    auto hit = [&](const PieceBox& r) {
        if (!r.box.holds(q) || r.s == s || !c_.live(r.u)) return false;
        return in_quad(c_.frame[r.s], P_[r.u], P_[c_.next(r.s, r.u)], q);
    };
    const std::size_t c = grid_.cell(q);
    for (i32 k = static_.begin(c); k < static_.end(c); ++k)
        if (hit(static_.items[k])) return true;
    for (i32 k = phead_[c]; k >= 0; k = pref_[k].link)
        if (hit(pref_[k])) return true;
    return false;
}

}  // namespace pmcdt
