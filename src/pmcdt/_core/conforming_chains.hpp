// The conformer's chains: each input segment a list of nodes (its two endpoints
// and the Steiner points on it, in order along it); a *piece* is a pair of
// consecutive nodes.  Steiner point p has index N + k and record k.
#pragma once

#include <vector>

#include "pslg.hpp"  // Frame

namespace pmcdt {

struct Chains {
    const i32 N, S;                   // input points, segments
    const std::vector<i32>& seg;      // segment s joins seg[2s] and seg[2s + 1]
    std::vector<Frame> frame;         // per segment: exact coordinates along it
    std::vector<i32> head, tail;      // per segment: node after its first end, before its second
    std::vector<i32> nxt, prv, sseg;  // per Steiner record: neighbours on the chain, segment
    std::vector<char> alive;          // per Steiner record: not deleted

    Chains(const std::vector<Pt>& P, const std::vector<i32>& segments)
        : N(i32(P.size())), S(i32(segments.size() / 2)), seg(segments), frame(std::size_t(S)),
          head(std::size_t(S)), tail(std::size_t(S)) {
        for (i32 s = 0; s < S; ++s) {
            const Pt A = P[first(s)], B = P[second(s)];
            frame[s] = {A, i64(B.x) - A.x, i64(B.y) - A.y};
            head[s] = second(s);
            tail[s] = first(s);
        }
    }

    i32 first(i32 s) const { return seg[2 * s]; }
    i32 second(i32 s) const { return seg[2 * s + 1]; }
    i32 next(i32 s, i32 u) const { return u < N ? head[s] : nxt[u - N]; }
    i32 prev(i32 s, i32 v) const { return v < N ? tail[s] : prv[v - N]; }
    bool live(i32 v) const { return v < N || alive[v - N]; }

    // Makes v follow u on the chain of segment s.
    void join(i32 s, i32 u, i32 v) {
        if (u < N) head[s] = v;
        else nxt[u - N] = v;
        if (v < N) tail[s] = u;
        else prv[v - N] = u;
    }

    // A new Steiner record (vertex N + K) between u and v on segment s; join() links it.
    void add_steiner(i32 s, i32 u, i32 v) {
        nxt.push_back(v);
        prv.push_back(u);
        sseg.push_back(s);
        alive.push_back(1);
    }

    // f(u, v) for every piece of segment s, from its first end.
    template <class F>
    void for_each_piece(i32 s, F&& f) const {
        for (i32 y = first(s); y != second(s);) {
            const i32 z = next(s, y);
            f(y, z);
            y = z;
        }
    }
};

}  // namespace pmcdt
