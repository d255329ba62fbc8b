// Canonical Delaunay triangulation by a radial sweep.
//
// The points are visited in order of their exact squared distance from an
// integer centre c.  Every point visited so far lies in the closed disc of
// radius r around c, and the next point lies on or outside that circle; a
// disc is strictly convex, so the next point is strictly outside the convex
// hull of the points before it (it could only touch the hull at a point of
// the circle, which would be a duplicate).  Each point is therefore joined to
// the hull edges it sees, and Lawson flips with the canonical in-circle test
// restore the Delaunay property (Sloan's sweep-hull; delaunator's layout).
//
// The points are copied into visiting order first: the hull advances like a
// wave and the triangles it leaves behind are created in the same order, so
// coordinates and triangles are both touched nearly sequentially.
#include "delaunay.hpp"
#include "radix.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace pmcdt {

namespace {

struct Key {
    std::uint64_t dist;  // exact squared distance from the centre (< 2^61)
    i32 idx;
};

// A heuristic starting point on the hull for a new point: hull vertices are
// bucketed by the pseudo-angle of their direction from the centre.  Only the
// walk that follows makes decisions, with exact predicates.
struct HullHash {
    std::vector<i32> bucket;
    double cx, cy;
    explicit HullHash(std::size_t n, double cx_, double cy_)
        : bucket(std::max<std::size_t>(1, std::size_t(std::ceil(std::sqrt(double(n))))), -1),
          cx(cx_), cy(cy_) {}
    std::size_t key(Pt p) const {
        const double dx = p.x - cx, dy = p.y - cy;
        const double s = std::fabs(dx) + std::fabs(dy);
        const double q = s > 0 ? dx / s : 0.0;
        const double a = (dy > 0 ? 3.0 - q : 1.0 + q) / 4.0;  // in [0, 1]
        return std::size_t(std::floor(a * double(bucket.size()))) % bucket.size();
    }
};

// Visiting order: by distance from c, ties broken lexicographically so that
// duplicates end up adjacent (and the sweep is deterministic).
std::vector<i32> visiting_order(const std::vector<Pt>& P, i64 cx, i64 cy) {
    const std::size_t n = P.size();
    std::vector<Key> keys(n);
    for (std::size_t i = 0; i < n; ++i) {
        const i64 dx = P[i].x - cx, dy = P[i].y - cy;
        keys[i] = {std::uint64_t(dx * dx + dy * dy), i32(i)};
    }
    radix_sort(keys, [](const Key& k) { return k.dist; });  // by distance
    for (std::size_t i = 0; i < n;) {  // runs of equal distance: lexicographic order
        std::size_t j = i + 1;
        while (j < n && keys[j].dist == keys[i].dist) ++j;
        if (j - i > 1)
            std::sort(keys.begin() + i, keys.begin() + j,
                      [&](const Key& a, const Key& b) { return lex_less(P[a.idx], P[b.idx]); });
        i = j;
    }
    std::vector<i32> order(n);
    for (std::size_t i = 0; i < n; ++i) {
        order[i] = keys[i].idx;
        if (i > 0 && keys[i].dist == keys[i - 1].dist && P[keys[i].idx] == P[keys[i - 1].idx])
            throw_duplicate_points(P, keys[i - 1].idx, keys[i].idx);
    }
    return order;
}

class Sweep {
   public:
    explicit Sweep(const std::vector<Pt>& Q, double cx, double cy)
        : Q_(Q), n_(i32(Q.size())), next_(n_, -1), prev_(n_, -1), hull_tri_(n_, -1),
          hash_(Q.size(), cx, cy) {
        const std::size_t max_tri = n_ >= 3 ? 2 * std::size_t(n_) - 5 : 0;
        mesh_.tri.reserve(3 * max_tri);
        mesh_.opp.reserve(3 * max_tri);
    }

    // Q is in visiting order; returns false when all points are collinear.
    bool run() {
        if (n_ < 3) return false;
        i32 k = 2;
        while (k < n_ && orient(Q_[0], Q_[1], Q_[k]) == 0) ++k;
        if (k == n_) return false;
        seed(k);
        for (i32 i = k + 1; i < n_; ++i) insert(i);
        return true;
    }

    Mesh take() { return std::move(mesh_); }

   private:
    // Points 0..k-1 are collinear and point k is not on their line: fan k
    // over the chain of collinear points.  A line meets the circumcircle of a
    // fan triangle only at that triangle's two chain vertices, so the fan is
    // already Delaunay.
    void seed(i32 k) {
        std::vector<i32> chain(k);
        for (i32 i = 0; i < k; ++i) chain[i] = i;
        std::sort(chain.begin(), chain.end(), [&](i32 a, i32 b) { return lex_less(Q_[a], Q_[b]); });
        if (orient(Q_[chain.front()], Q_[chain.back()], Q_[k]) < 0)
            std::reverse(chain.begin(), chain.end());
        i32 t_prev = -1;
        for (i32 j = 0; j + 1 < k; ++j) {
            const i32 t = mesh_.add_triangle(chain[j], chain[j + 1], k);
            if (t_prev >= 0) mesh_.link(t + 2, t_prev + 1);  // k -> chain[j] with chain[j] -> k
            hull_tri_[chain[j]] = t;                           // chain[j] -> chain[j+1]
            t_prev = t;
        }
        hull_tri_[chain[k - 1]] = t_prev + 1;  // chain[k-1] -> k
        hull_tri_[k] = 2;                      // k -> chain[0], in the first triangle
        for (i32 j = 0; j < k; ++j) {
            next_[chain[j]] = j + 1 < k ? chain[j + 1] : k;
            prev_[chain[j]] = j > 0 ? chain[j - 1] : k;
            hash_add(chain[j]);
        }
        next_[k] = chain[0];
        prev_[k] = chain[k - 1];
        hash_add(k);
    }

    void hash_add(i32 v) { hash_.bucket[hash_.key(Q_[v])] = v; }

    bool sees(i32 i, i32 v) const { return orient(Q_[v], Q_[next_[v]], Q_[i]) < 0; }

    // A hull vertex near point i's direction; removed vertices have next = self.
    i32 hull_start(i32 i) const {
        const std::size_t m = hash_.bucket.size(), key = hash_.key(Q_[i]);
        for (std::size_t j = 0; j < m; ++j) {
            const i32 v = hash_.bucket[(key + j) % m];
            if (v >= 0 && next_[v] != v) return v;
        }
        throw std::logic_error("pmcdt: hull hash is empty");
    }

    void insert(i32 i) {
        // Find an edge that i sees (i is strictly outside the hull, so one exists).
        // The hash start is near the visible chain but may lie on either side of
        // it (ties in angle are common on grids), so search both ways at once.
        i32 e = hull_start(i);
        for (i32 fwd = e, bwd = e, steps = 0;; ++steps) {
            if (sees(i, fwd)) { e = fwd; break; }
            bwd = prev_[bwd];
            if (sees(i, bwd)) { e = bwd; break; }
            fwd = next_[fwd];
            if (steps > n_) throw std::logic_error("pmcdt: point inside the hull during the sweep");
        }
        // Back up to the first edge of the visible chain.
        while (sees(i, prev_[e])) e = prev_[e];
        const i32 first = e;

        // One triangle (v, i, next(v)) per visible edge v -> next(v).
        i32 t_prev = -1, t_first = -1;
        i32 v = first;
        do {
            const i32 w = next_[v];
            const i32 t = mesh_.add_triangle(v, i, w);
            mesh_.link(t + 2, hull_tri_[v]);             // w -> v against the old hull edge
            if (t_prev >= 0) mesh_.link(t, t_prev + 1);  // v -> i against i -> v
            else t_first = t;
            stack_.push_back(t + 2);
            if (v != first) next_[v] = v;  // v leaves the hull
            t_prev = t;
            v = w;
        } while (sees(i, v));
        const i32 last = v;

        next_[first] = i;
        prev_[i] = first;
        next_[i] = last;
        prev_[last] = i;
        hull_tri_[first] = t_first;   // first -> i
        hull_tri_[i] = t_prev + 1;    // i -> last
        hash_add(i);
        hash_add(first);

        // A flip moves the outer half-edges at prev(f0) and prev(e0) to e0 and f0
        // (Mesh::flip): the hull index follows those on the hull.
        mesh_.legalize(Q_, stack_, Legalize::Apex, [](i32) { return false; }, [this](i32 e0) {
            const i32 f0 = mesh_.opp[e0], e2 = prev_he(e0), f2 = prev_he(f0);
            if (mesh_.opp[f2] < 0) hull_tri_[mesh_.tri[f2]] = e0;
            if (mesh_.opp[e2] < 0) hull_tri_[mesh_.tri[e2]] = f0;
        });
    }

    const std::vector<Pt>& Q_;
    i32 n_;
    std::vector<i32> next_, prev_, hull_tri_;
    HullHash hash_;
    Mesh mesh_;
    std::vector<i32> stack_;
};

}  // namespace

void throw_duplicate_points(const std::vector<Pt>& P, i32 a, i32 b) {
    if (a > b) std::swap(a, b);
    throw std::invalid_argument("duplicate points: " + std::to_string(a) + " and " +
                                std::to_string(b) + " are both (" + std::to_string(P[a].x) +
                                ", " + std::to_string(P[a].y) + ")");
}

void check_distinct(const std::vector<Pt>& P) {
    std::vector<i32> idx(P.size());
    for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i32(i);
    std::sort(idx.begin(), idx.end(), [&](i32 a, i32 b) {
        return lex_less(P[a], P[b]) || (P[a] == P[b] && a < b);
    });
    for (std::size_t i = 1; i < idx.size(); ++i)
        if (P[idx[i]] == P[idx[i - 1]]) throw_duplicate_points(P, idx[i - 1], idx[i]);
}

Mesh delaunay_mesh(const std::vector<Pt>& P) {
    const i32 n = i32(P.size());
    if (n == 0) return {};
    i32 xmin = P[0].x, xmax = P[0].x, ymin = P[0].y, ymax = P[0].y;
    for (const Pt& p : P) {
        xmin = std::min(xmin, p.x);
        xmax = std::max(xmax, p.x);
        ymin = std::min(ymin, p.y);
        ymax = std::max(ymax, p.y);
    }
    const i64 cx = (i64(xmin) + xmax) / 2, cy = (i64(ymin) + ymax) / 2;
    const std::vector<i32> order = visiting_order(P, cx, cy);

    std::vector<Pt> Q(n);
    for (i32 i = 0; i < n; ++i) Q[i] = P[order[i]];
    Sweep sweep(Q, double(cx), double(cy));
    if (!sweep.run()) return {};
    Mesh mesh = sweep.take();
    for (i32& v : mesh.tri) v = order[v];
    return mesh;
}

}  // namespace pmcdt
