// Node order of the compact profile (see order.hpp).  The walk decides which
// deltas the node coder sees: along a boundary a delta is one step, a jump
// costs more (on the real maps 23-31 bits against 14-20 for a step), so the
// walk goes on while it can and jumps as short as it can.  Why compiled: it
// visits every node and edge once with small per-step work, which Python did
// at half the encoder's time on the big maps.
#include "order.hpp"

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <utility>

#include "csr.hpp"

namespace pmcdt {

namespace {

using i64 = std::int64_t;

// Squared distance between nodes, exact (coordinates below 2^30).
inline i64 dist2(const i64* xy, i64 a, i64 b) {
    const i64 dx = xy[2 * a] - xy[2 * b], dy = xy[2 * a + 1] - xy[2 * b + 1];
    return dx * dx + dy * dy;
}

inline i64 key_of(i64 a, i64 b) { return a < b ? (a << 32) | b : (b << 32) | a; }

// Neighbours of every node (both directions of every edge, duplicates kept),
// those joined by a `prefer` edge first, then by index.
struct Adjacency {
    std::vector<i64> start, nbr;

    Adjacency(i64 n, const i64* edges, i64 ne, const i64* prefer, i64 np) {
        std::vector<i64> pk(np);
        for (i64 k = 0; k < np; ++k) pk[k] = key_of(prefer[2 * k], prefer[2 * k + 1]);
        std::sort(pk.begin(), pk.end());
        // Per node, (later << 32 | neighbour); later = 0 for a preferred edge.
        Csr<i64> by_node(std::size_t(n), [&](auto&& add) {
            for (i64 k = 0; k < ne; ++k) {
                const i64 a = edges[2 * k], b = edges[2 * k + 1];
                const i64 later = std::binary_search(pk.begin(), pk.end(), key_of(a, b)) ? 0 : 1;
                add(std::size_t(a), (later << 32) | b);
                add(std::size_t(b), (later << 32) | a);
            }
        });
        start.assign(by_node.start.begin(), by_node.start.end());
        nbr = std::move(by_node.items);
        for (i64 v = 0; v < n; ++v) {
            std::sort(nbr.begin() + start[v], nbr.begin() + start[v + 1]);
            for (i64 j = start[v]; j < start[v + 1]; ++j) nbr[j] &= 0xFFFFFFFF;
        }
    }
    i64 degree(i64 v) const { return start[v + 1] - start[v]; }
};

// The unvisited nodes next to a visited one, with O(1) insertion and removal.
class Frontier {
   public:
    explicit Frontier(i64 n) : pos_(n, -1) {}
    bool empty() const { return nodes_.empty(); }
    void add(i64 v) {
        if (pos_[v] >= 0) return;
        pos_[v] = i64(nodes_.size());
        nodes_.push_back(v);
    }
    void remove(i64 v) {
        const i64 p = pos_[v];
        if (p < 0) return;
        const i64 last = nodes_.back();
        nodes_[p] = last;
        pos_[last] = p;
        nodes_.pop_back();
        pos_[v] = -1;
    }
    i64 nearest(const i64* xy, i64 at) const {
        i64 best = -1, best_d = 0;
        for (const i64 v : nodes_) {
            const i64 d = dist2(xy, v, at);
            if (best < 0 || d < best_d || (d == best_d && v < best)) best = v, best_d = d;
        }
        return best;
    }

   private:
    std::vector<i64> pos_, nodes_;
};

// Connected components of the edge graph, to find the nearest node of an
// unvisited one.  The nodes of live components sit in square buckets and a
// query searches rings of buckets outwards until the next ring lies farther
// than the best node found; a query that has to look through many buckets
// (the live components are few and far) tries the live components instead by
// the distance of their bounding boxes.  (Only the boxes, as before, made a
// map of many islands quadratic: 8,000 disjoint squares took 1.6 s.)
class Components {
   public:
    Components(const i64* xy, i64 n, const Adjacency& adj) : xy_(xy), comp_(n, -1) {
        std::vector<i64> todo;
        for (i64 s = 0; s < n; ++s) {
            if (comp_[s] >= 0 || adj.degree(s) == 0) continue;
            const i64 c = i64(members_.size());
            members_.emplace_back();
            comp_[s] = c;
            todo.assign(1, s);
            while (!todo.empty()) {
                const i64 v = todo.back();
                todo.pop_back();
                members_[c].push_back(v);
                for (i64 j = adj.start[v]; j < adj.start[v + 1]; ++j)
                    if (comp_[adj.nbr[j]] < 0) comp_[adj.nbr[j]] = c, todo.push_back(adj.nbr[j]);
            }
            std::array<i64, 4> box{xy[2 * s], xy[2 * s + 1], xy[2 * s], xy[2 * s + 1]};
            for (const i64 v : members_[c]) {
                box[0] = std::min(box[0], xy[2 * v]);
                box[1] = std::min(box[1], xy[2 * v + 1]);
                box[2] = std::max(box[2], xy[2 * v]);
                box[3] = std::max(box[3], xy[2 * v + 1]);
            }
            boxes_.push_back(box);
        }
        const i64 C = i64(members_.size());
        alive_.assign(C, 1);
        live_.resize(C);
        live_pos_.resize(C);
        std::iota(live_.begin(), live_.end(), 0);
        std::iota(live_pos_.begin(), live_pos_.end(), 0);
        build_buckets(n);
    }

    void done(i64 v) {
        const i64 c = comp_[v];
        if (!alive_[c]) return;
        alive_[c] = 0;
        const i64 p = live_pos_[c], last = live_.back();
        live_[p] = last;
        live_pos_[last] = p;
        live_.pop_back();
    }

    // A node of an unvisited component nearest to node `at` (ties: smaller index), or -1.
    i64 nearest(i64 at) {
        if (live_.empty()) return -1;
        const i64 x = xy_[2 * at], y = xy_[2 * at + 1];
        // The bucket of the grid point nearest to `at`: no node is nearer to `at` than to it
        // (projection onto a box shortens distances), so ring bounds from it are bounds.
        const i64 cx = std::clamp((x - x0_) / side_, i64(0), gx_ - 1);
        const i64 cy = std::clamp((y - y0_) / side_, i64(0), gy_ - 1);
        const i64 limit = 64 + 16 * i64(live_.size());
        i64 best = -1, best_d = 0, looked = 0;
        for (i64 r = 0; r <= std::max(gx_, gy_); ++r) {
            if (best >= 0 && r >= 1) {
                const i64 lb = (r - 1) * side_;
                if (lb * lb > best_d) break;
            }
            for (i64 by = cy - r; by <= cy + r; ++by) {
                if (by < 0 || by >= gy_) continue;
                const bool edge_row = by == cy - r || by == cy + r;
                // The ring's cells: its whole first and last rows, two cells of the others.
                for (i64 bx = cx - r; bx <= cx + r; bx += edge_row ? 1 : 2 * r) {
                    if (bx >= 0 && bx < gx_) scan(bucket_[by * gx_ + bx], at, best, best_d);
                    ++looked;
                }
            }
            if (looked > limit) return by_boxes(at);
        }
        return best;
    }

   private:
    void build_buckets(i64 n) {
        i64 count = 0;
        x0_ = y0_ = INT64_MAX;
        i64 x1 = INT64_MIN, y1 = INT64_MIN;
        for (i64 v = 0; v < n; ++v) {
            if (comp_[v] < 0) continue;
            ++count;
            x0_ = std::min(x0_, xy_[2 * v]);
            y0_ = std::min(y0_, xy_[2 * v + 1]);
            x1 = std::max(x1, xy_[2 * v]);
            y1 = std::max(y1, xy_[2 * v + 1]);
        }
        if (count == 0) {
            x0_ = y0_ = 0, gx_ = gy_ = side_ = 1;
            bucket_.resize(1);
            return;
        }
        // About four nodes a bucket, and never more buckets than nodes along one axis.
        const i64 w = x1 - x0_ + 1, h = y1 - y0_ + 1, target = std::max<i64>(1, count / 4);
        side_ = std::max<i64>({1, i64(std::ceil(std::sqrt(double(w) * double(h) / target))),
                               (std::max(w, h) + target - 1) / target});
        gx_ = (w + side_ - 1) / side_;
        gy_ = (h + side_ - 1) / side_;
        bucket_.assign(gx_ * gy_, {});
        for (i64 v = 0; v < n; ++v)
            if (comp_[v] >= 0)
                bucket_[((xy_[2 * v + 1] - y0_) / side_) * gx_ + (xy_[2 * v] - x0_) / side_]
                    .push_back(v);
    }

    // Nodes of a bucket against the best so far; nodes of finished components leave it.
    void scan(std::vector<i64>& b, i64 at, i64& best, i64& best_d) {
        for (std::size_t k = 0; k < b.size();) {
            const i64 v = b[k];
            if (!alive_[comp_[v]]) {
                b[k] = b.back();
                b.pop_back();
                continue;
            }
            const i64 d = dist2(xy_, v, at);
            if (best < 0 || d < best_d || (d == best_d && v < best)) best = v, best_d = d;
            ++k;
        }
    }

    i64 by_boxes(i64 at) {
        const i64 x = xy_[2 * at], y = xy_[2 * at + 1];
        order_.clear();
        for (const i64 c : live_) {
            const auto& b = boxes_[c];
            const i64 gx = std::max({b[0] - x, x - b[2], i64(0)});
            const i64 gy = std::max({b[1] - y, y - b[3], i64(0)});
            order_.emplace_back(gx * gx + gy * gy, c);
        }
        std::sort(order_.begin(), order_.end());
        i64 best = -1, best_d = 0;
        for (const auto& [bound, c] : order_) {
            if (best >= 0 && bound > best_d) break;
            for (const i64 v : members_[c]) {
                const i64 d = dist2(xy_, v, at);
                if (best < 0 || d < best_d || (d == best_d && v < best)) best = v, best_d = d;
            }
        }
        return best;
    }

    const i64* xy_;
    std::vector<i64> comp_;
    std::vector<std::vector<i64>> members_;
    std::vector<std::array<i64, 4>> boxes_;
    std::vector<char> alive_;
    std::vector<i64> live_, live_pos_;  // the live components, and where each sits in live_
    std::vector<std::pair<i64, i64>> order_;
    i64 x0_ = 0, y0_ = 0, side_ = 1, gx_ = 1, gy_ = 1;
    std::vector<std::vector<i64>> bucket_;
};

}  // namespace

std::vector<i64> boundary_walk(const i64* xy, i64 n, const i64* edges, i64 ne,
                               const i64* prefer, i64 np) {
    const Adjacency adj(n, edges, ne, prefer, np);
    std::vector<i64> cursor(adj.start.begin(), adj.start.end() - 1);
    std::vector<char> visited(n, 0);
    Frontier frontier(n);
    Components components(xy, n, adj);
    std::vector<i64> order;
    order.reserve(n);
    // The first walk starts where boundaries meet or end (a degree other than 2), if any.
    i64 v = -1;
    for (i64 u = 0; u < n && v < 0; ++u)
        if (adj.degree(u) != 2 && adj.degree(u) > 0) v = u;
    for (i64 u = 0; u < n && v < 0; ++u)
        if (adj.degree(u) > 0) v = u;
    while (v >= 0) {
        // Walk from v until every neighbour of the last node is visited.
        while (true) {
            visited[v] = 1;
            order.push_back(v);
            frontier.remove(v);
            i64 next = -1;
            for (i64 j = cursor[v]; j < adj.start[v + 1]; ++j) {
                const i64 w = adj.nbr[j];
                if (visited[w]) continue;
                if (next < 0) {
                    next = w;
                    cursor[v] = j + 1;
                } else {
                    frontier.add(w);
                }
            }
            if (next < 0) {
                cursor[v] = adj.start[v + 1];
                break;
            }
            v = next;
        }
        if (!frontier.empty()) {
            v = frontier.nearest(xy, v);
            continue;
        }
        components.done(v);  // no unvisited node borders the walk: its component is done
        v = components.nearest(v);
    }
    for (i64 u = 0; u < n; ++u)
        if (!visited[u]) order.push_back(u);
    return order;
}

std::vector<i64> stream_order(const i64* xy, i64 n, i64 n_original, const i64* map_edges,
                              i64 ne, const i64* prefer, i64 np) {
    const Adjacency adj(n, map_edges, ne, nullptr, 0);
    // Segments between originals: Steiner chains (Steiner points of degree 2) contracted.
    struct Chain {
        i64 u, v;
        std::vector<i64> run;
    };
    std::vector<Chain> chains;
    std::vector<i64> seg;
    for (i64 u = 0; u < n_original; ++u) {
        for (i64 j = adj.start[u]; j < adj.start[u + 1]; ++j) {
            i64 prev = u, w = adj.nbr[j];
            std::vector<i64> run;
            while (w >= n_original && adj.degree(w) == 2 && i64(run.size()) < n) {
                run.push_back(w);
                const i64 a = adj.nbr[adj.start[w]], b = adj.nbr[adj.start[w] + 1];
                const i64 nxt = a == prev ? b : a;
                prev = w;
                w = nxt;
            }
            // Not a chain between two originals, or found from its other end.
            if (w >= n_original || u > w || (u == w && !run.empty())) continue;
            seg.push_back(u);
            seg.push_back(w);
            chains.push_back({u, w, std::move(run)});
        }
    }
    const std::vector<i64> originals =
        boundary_walk(xy, n_original, seg.data(), i64(chains.size()), prefer, np);
    std::vector<i64> pos(n_original);
    for (i64 k = 0; k < n_original; ++k) pos[originals[k]] = k;
    // After each original: the runs of the segments it ends (the one from the node
    // just before it first: its Steiner points are coded along that segment).
    std::vector<std::vector<std::pair<int, const std::vector<i64>*>>> after(n_original);
    std::vector<std::vector<i64>> reversed;
    reversed.reserve(chains.size());  // never reallocates: `after` points into it
    for (const Chain& c : chains) {
        if (c.run.empty()) continue;
        i64 u = c.u, v = c.v;
        const std::vector<i64>* run = &c.run;
        if (pos[u] > pos[v]) {
            std::swap(u, v);
            reversed.emplace_back(c.run.rbegin(), c.run.rend());
            run = &reversed.back();
        }
        after[v].emplace_back(pos[v] == pos[u] + 1 ? 0 : 1, run);
    }
    std::vector<i64> order;
    order.reserve(n);
    std::vector<char> placed(n, 0);
    for (const i64 v : originals) {
        order.push_back(v);
        auto& runs = after[v];
        std::stable_sort(runs.begin(), runs.end(),
                         [](const auto& a, const auto& b) { return a.first < b.first; });
        for (const auto& [later, run] : runs) {
            if (std::any_of(run->begin(), run->end(), [&](i64 s) { return placed[s]; }))
                continue;
            for (const i64 s : *run) {
                order.push_back(s);
                placed[s] = 1;
            }
        }
    }
    for (i64 s = n_original; s < n; ++s)
        if (!placed[s]) order.push_back(s);
    return order;
}

}  // namespace pmcdt
