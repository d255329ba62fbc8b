// The conformer's resets (conforming_reset.hpp).
#include "conforming_reset.hpp"

#include <algorithm>
#include <cmath>

namespace pmcdt {

std::vector<i32> segments_near(const std::vector<Pt>& P, const Chains& c,
                               const PieceIndex& index, i32 s, i32 u, i32 v) {
    std::vector<i32> owners{s};
    const Frame& f = c.frame[s];
    const double len = std::sqrt(double(f.L2()));
    index.steiner_near(P[u], P[v], 3.0, [&](i32 w) {
        if (std::fabs(double(f.H(P[w]))) <= 3.0 * len) owners.push_back(c.sseg[w - c.N]);
    });
    std::sort(owners.begin(), owners.end());
    owners.erase(std::unique(owners.begin(), owners.end()), owners.end());
    return owners;
}

void reset_chain(DynamicDelaunay& dt, Chains& c, PieceIndex& index, i32 t) {
    const i32 b = c.second(t);
    i32 x = c.head[t], last = c.first(t);
    while (x != b) {
        const i32 k = x - c.N, nx = c.nxt[k];
        if (index.quad_empty(t, last, nx, x) && dt.remove(x)) {
            c.alive[k] = 0;
            index.remove_vertex(x);
            c.join(t, last, nx);
        } else {
            last = x;
        }
        x = nx;
    }
    c.for_each_piece(t, [&](i32 y, i32 z) { index.register_piece(t, y, z); });
}

}  // namespace pmcdt
