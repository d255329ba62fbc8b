// Context models of the compact profile.  docs/format.md, section "Compact
// profile", is the normative description; keep the two in step.
#include "entropy.hpp"

#include <algorithm>
#include <array>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>

#include "rangecoder.hpp"
#include "topology.hpp"

namespace pmcdt {

namespace {

// Magnitude class of a delta: its bit length, capped at 15.
inline int mag_class(std::int64_t v) {
    const std::uint64_t a = std::uint64_t(v < 0 ? -v : v);
    return a == 0 ? 0 : std::min(64 - __builtin_clzll(a), 15);
}
inline int sign3(std::int64_t v) { return (v > 0) - (v < 0) + 1; }

// Node model.  Original vertices are coded as deltas from the previous
// original: consecutive vertices of a boundary run in nearly the same direction
// with nearly the same step, so dx is coded in the context of the previous dx
// (size class and sign), dy in the context of this dx's size class and the
// previous dy's sign.  The zero and sign flags use those contexts in full, the
// size class (the Elias-gamma prefix) only the size class halved: finer
// contexts lose more in learning than they gain (measured on the real maps),
// and every integer of the section shares one suffix table.  A Steiner point
// lies within a cell of a segment, and the encoder places the Steiner points of
// the segment between the last two originals right after them: such a point is
// coded by its position along that segment (predicted at the middle of what is
// left of it) and a small offset across it.  Other Steiner points are deltas
// from the previous node.
constexpr int kSignContexts = 16 * 3, kSizeContexts = 8;
inline int dx_sign_context(std::int64_t pdx) { return mag_class(pdx) * 3 + sign3(pdx); }
inline int dy_sign_context(std::int64_t dx, std::int64_t pdy) { return mag_class(dx) * 3 + sign3(pdy); }

// How the integers of NODE are binarised: Elias-gamma (version 2.3 and before, and 2.4's
// mode 1) or by size class (2.4's mode 0, rangecoder.hpp).  The models of both are held;
// a coder uses one kind.
struct IntModels {
    bool classes = false;
    SuffixModel suffix;          // Elias-gamma: shared by every integer of the section
    BitModel top[32];            // classes: the bit below the leading one, by class
};

// One kind of signed integer: zero/sign flags by one context, the size by another.
template <int SignContexts, int SizeContexts>
struct SIntModels {
    SignModel sign[SignContexts];
    PrefixModel prefix[SizeContexts];
    ClassTree tree[SizeContexts];

    template <class Coder>
    void encode(Coder& rc, IntModels& im, int zc, int pc, std::int64_t v) {
        if (im.classes)
            encode_class_sint(rc, sign[zc].sign, tree[pc], im.top, v);
        else
            encode_sint(rc, sign[zc], prefix[pc], im.suffix, v);
    }
    std::int64_t decode(RangeDecoder& rc, IntModels& im, int zc, int pc) {
        return im.classes ? decode_class_sint(rc, sign[zc].sign, tree[pc], im.top)
                          : decode_sint(rc, sign[zc], prefix[pc], im.suffix);
    }
};

struct DeltaModels {
    SIntModels<kSignContexts, kSizeContexts> x, y;

    template <class Coder>
    void encode(Coder& rc, IntModels& im, std::int64_t dx, std::int64_t dy, std::int64_t pdx,
                std::int64_t pdy) {
        x.encode(rc, im, dx_sign_context(pdx), mag_class(pdx) >> 1, dx);
        y.encode(rc, im, dy_sign_context(dx, pdy), mag_class(dx) >> 1, dy);
    }
    void decode(RangeDecoder& rc, IntModels& im, std::int64_t pdx, std::int64_t pdy,
                std::int64_t& dx, std::int64_t& dy) {
        dx = x.decode(rc, im, dx_sign_context(pdx), mag_class(pdx) >> 1);
        dy = y.decode(rc, im, dy_sign_context(dx, pdy), mag_class(dx) >> 1);
    }
};

struct NodeModels {
    IntModels ints;
    BitModel mode;               // 2.4: 0 = classes, 1 = Elias-gamma
    PrefixModel first_x, first_y;
    BitModel steiner[3 * 16];    // context: steiner_context()
    BitModel on_segment[3];      // context: Steiner points since the last original (capped)
    DeltaModels original, off_segment;
    SIntModels<16, 16> along;    // Steiner points on the segment, by the segment's size class
    SIntModels<1, 1> across;
};

struct NodeState {
    std::int64_t qx = 0, qy = 0;             // previous node
    std::int64_t ax = 0, ay = 0, bx = 0, by = 0;  // the last two originals (A, then B)
    std::int64_t originals = 0;
    std::int64_t pdx = 0, pdy = 0, sdx = 0, sdy = 0;
    std::int64_t t_prev = 0;
    int since = 0;
};

// floor((2p + q) / (2q)) for q > 0: p / q rounded to nearest, ties upwards.
inline std::int64_t round_div(std::int64_t p, std::int64_t q) {
    const std::int64_t num = 2 * p + q, den = 2 * q;
    return num >= 0 ? num / den : -((-num + den - 1) / den);
}

// The segment A -> B seen along its major axis: the point at parameter t
// (0 <= t <= len) has major coordinate A + step * t and minor coordinate
// A + round(t * minor_delta / len).
struct Frame {
    int major;  // 0: x, 1: y
    std::int64_t len, step, minor_delta, a[2];
    explicit Frame(const NodeState& s) {
        const std::int64_t dx = s.bx - s.ax, dy = s.by - s.ay;
        major = std::llabs(dx) >= std::llabs(dy) ? 0 : 1;
        const std::int64_t dm = major == 0 ? dx : dy;
        len = std::llabs(dm);
        step = dm >= 0 ? 1 : -1;
        minor_delta = major == 0 ? dy : dx;
        a[0] = s.ax;
        a[1] = s.ay;
    }
    void point(std::int64_t t, std::int64_t across, std::int64_t& x, std::int64_t& y) const {
        std::int64_t p[2];
        p[major] = a[major] + step * t;
        p[1 - major] = a[1 - major] + round_div(t * minor_delta, len) + across;
        x = p[0];
        y = p[1];
    }
};

// Is the next node a Steiner point?  Long segments are the ones that get split,
// and a split segment often has more than one.
inline int steiner_context(const NodeState& s) {
    return std::min(s.since, 2) * 16 + std::max(mag_class(s.pdx), mag_class(s.pdy));
}

inline void after_node(NodeState& s, std::int64_t x, std::int64_t y, int st) {
    s.qx = x;
    s.qy = y;
    if (st) {
        ++s.since;
        return;
    }
    s.ax = s.bx;
    s.ay = s.by;
    s.bx = x;
    s.by = y;
    ++s.originals;
    s.since = 0;
    s.t_prev = 0;
}

// The first node: Elias-gamma unsigned integers, or 30 direct bits per coordinate (two groups
// of 15) when coding by classes.
template <class Coder>
void encode_first(Coder& rc, NodeModels& m, std::int64_t x, std::int64_t y) {
    if (m.ints.classes) {
        encode_direct_bits(rc, std::uint64_t(x) >> 15, 15);
        encode_direct_bits(rc, std::uint64_t(x) & 0x7FFF, 15);
        encode_direct_bits(rc, std::uint64_t(y) >> 15, 15);
        encode_direct_bits(rc, std::uint64_t(y) & 0x7FFF, 15);
    } else {
        encode_uint(rc, m.first_x, m.ints.suffix, std::uint64_t(x));
        encode_uint(rc, m.first_y, m.ints.suffix, std::uint64_t(y));
    }
}
void decode_first(RangeDecoder& rc, NodeModels& m, std::int64_t& x, std::int64_t& y) {
    if (m.ints.classes) {
        x = std::int64_t(decode_direct_bits(rc, 15) << 15);
        x |= std::int64_t(decode_direct_bits(rc, 15));
        y = std::int64_t(decode_direct_bits(rc, 15) << 15);
        y |= std::int64_t(decode_direct_bits(rc, 15));
    } else {
        x = std::int64_t(decode_uint(rc, m.first_x, m.ints.suffix));
        y = std::int64_t(decode_uint(rc, m.first_y, m.ints.suffix));
    }
}

// A node read as a delta from (bx, by), coded in the context of the previous delta of its
// kind (pdx, pdy), which it then becomes.
inline void decode_delta(RangeDecoder& rc, DeltaModels& model, IntModels& ints,
                         std::int64_t bx, std::int64_t by, std::int64_t& pdx, std::int64_t& pdy,
                         std::int64_t& x, std::int64_t& y) {
    std::int64_t dx, dy;
    model.decode(rc, ints, pdx, pdy, dx, dy);
    x = bx + dx;
    y = by + dy;
    pdx = dx;
    pdy = dy;
}

void check_payload_end(const RangeDecoder& rc, const char* what) {
    if (rc.overran()) throw std::invalid_argument(std::string(what) + ": payload ends early");
}

// The NODE payload in one integer coding; `mode_bit` writes 2.4's mode decision first.
std::vector<u8> encode_nodes_as(const std::int64_t* xy, const u8* steiner, std::size_t n,
                                bool classes, bool mode_bit) {
    RangeEncoder rc;
    auto m = std::make_unique<NodeModels>();
    m->ints.classes = classes;
    if (mode_bit) rc.encode(m->mode, classes ? 0 : 1);
    NodeState s;
    for (std::size_t i = 0; i < n; ++i) {
        const std::int64_t x = xy[2 * i], y = xy[2 * i + 1];
        if (x < 0 || y < 0 || x >= (1 << 30) || y >= (1 << 30))
            throw std::invalid_argument("nodes: node " + std::to_string(i) +
                                        " lies outside the grid [0, 2^30)");
        const int st = steiner[i] ? 1 : 0;
        rc.encode(m->steiner[steiner_context(s)], st);
        if (i == 0) {
            encode_first(rc, *m, x, y);
        } else if (!st) {
            const std::int64_t dx = x - s.bx, dy = y - s.by;
            m->original.encode(rc, m->ints, dx, dy, s.pdx, s.pdy);
            s.pdx = dx;
            s.pdy = dy;
        } else {
            // On the segment of the last two originals, within two cells across it?
            bool on = false;
            std::int64_t t = 0, across = 0;
            if (s.originals >= 2) {
                const Frame f(s);
                const std::int64_t p[2] = {x, y};
                t = f.step * (p[f.major] - f.a[f.major]);
                if (f.len > 0 && t >= 0 && t <= f.len) {
                    std::int64_t bx, by;
                    f.point(t, 0, bx, by);
                    across = f.major == 0 ? y - by : x - bx;
                    on = std::llabs(across) <= 2;
                }
                rc.encode(m->on_segment[std::min(s.since, 2)], on);
                if (on) {
                    const int c = mag_class(f.len);
                    m->along.encode(rc, m->ints, c, c, t - (s.t_prev + f.len) / 2);
                    m->across.encode(rc, m->ints, 0, 0, across);
                    s.t_prev = t;
                }
            }
            if (!on) {
                const std::int64_t dx = x - s.qx, dy = y - s.qy;
                m->off_segment.encode(rc, m->ints, dx, dy, s.sdx, s.sdy);
                s.sdx = dx;
                s.sdy = dy;
            }
        }
        if (i == 0) s.bx = x, s.by = y;
        after_node(s, x, y, st);
    }
    return rc.finish();
}

}  // namespace

std::vector<u8> encode_nodes(const std::int64_t* xy, const u8* steiner, std::size_t n, int minor) {
    if (minor < kNodeModeMinor) return encode_nodes_as(xy, steiner, n, false, false);
    // Both codings: classes (a third of the decisions, so decoding is faster) unless
    // Elias-gamma, which models every bit, is more than 1/128 smaller: on maps whose deltas
    // repeat a few exact values (synthetic grids, fractals, coordinates rounded coarser than
    // the grid).
    std::vector<u8> classes = encode_nodes_as(xy, steiner, n, true, true);
    std::vector<u8> gamma = encode_nodes_as(xy, steiner, n, false, true);
    return gamma.size() + gamma.size() / 128 < classes.size() ? gamma : classes;
}

void decode_nodes(const u8* data, std::size_t size, std::size_t n, int minor, std::int64_t* xy,
                  u8* steiner) {
    RangeDecoder rc(data, size);
    auto m = std::make_unique<NodeModels>();
    if (minor >= kNodeModeMinor) m->ints.classes = rc.decode(m->mode) == 0;
    NodeState s;
    for (std::size_t i = 0; i < n; ++i) {
        const int st = rc.decode(m->steiner[steiner_context(s)]);
        std::int64_t x, y;
        if (i == 0) {
            decode_first(rc, *m, x, y);
        } else if (!st) {
            decode_delta(rc, m->original, m->ints, s.bx, s.by, s.pdx, s.pdy, x, y);
        } else {
            bool on = false;
            if (s.originals >= 2) {
                on = rc.decode(m->on_segment[std::min(s.since, 2)]);
                if (on) {
                    const Frame f(s);
                    if (f.len == 0)  // two equal originals in a row: no segment to be on
                        throw std::invalid_argument("nodes: node " + std::to_string(i) +
                                                    " refers to an empty segment");
                    const int c = mag_class(f.len);
                    const std::int64_t t =
                        m->along.decode(rc, m->ints, c, c) + (s.t_prev + f.len) / 2;
                    const std::int64_t across = m->across.decode(rc, m->ints, 0, 0);
                    if (t < 0 || t > f.len)
                        throw std::invalid_argument("nodes: node " + std::to_string(i) +
                                                    " lies off its segment");
                    f.point(t, across, x, y);
                    s.t_prev = t;
                }
            }
            if (!on) decode_delta(rc, m->off_segment, m->ints, s.qx, s.qy, s.sdx, s.sdy, x, y);
        }
        if (x < 0 || y < 0 || x >= (1 << 30) || y >= (1 << 30))
            throw std::invalid_argument("nodes: node " + std::to_string(i) + " (" +
                                        std::to_string(x) + ", " + std::to_string(y) +
                                        ") lies outside the grid");
        if (i == 0) s.bx = x, s.by = y;
        xy[2 * i] = x;
        xy[2 * i + 1] = y;
        steiner[i] = u8(st);
        after_node(s, x, y, st);
    }
    check_payload_end(rc, "nodes");
}

namespace {

// Edge-bit context: is `to` the node right after `from` in stream order (the
// encoder orders nodes along the boundaries), how many map edges `from` and
// `to` already have among the edges decoded so far, whether each end is a
// Steiner point (a Steiner point has exactly two map edges), and whether the
// walk jumps at `to` (a consecutive pair at `to` that is no edge of the
// triangulation cannot be a map edge, so `to` ends or starts a run of the walk
// and its other map edges go to nodes far away in the order: the edges that
// close rings and start branches; the context halved the section on the real
// maps).
inline int edge_context(i32 from, i32 to, const std::vector<u8>& deg, const u8* steiner,
                        const std::vector<u8>& jump) {
    const int consecutive = to == from + 1;
    const int df = std::min<int>(deg[from], 3), dt = std::min<int>(deg[to], 2);
    return ((((consecutive * 4 + df) * 3 + dt) * 2 + (steiner[from] ? 1 : 0)) * 2 +
            (steiner[to] ? 1 : 0)) * 2 + jump[std::size_t(to)];
}
constexpr int kEdgeContexts = 2 * 4 * 3 * 2 * 2 * 2;

// Helpers over a sorted edge list ((from, to), from < to, sorted as from
// sorted_edges): edge_offsets (topology.hpp) ...

// ... and joins[v] = 1 when (v - 1, v) is an edge (n_nodes + 1 entries, 0 at both ends).
std::vector<u8> consecutive_edges(const i32* edges, std::size_t n_edges, std::size_t n_nodes) {
    std::vector<u8> joins(n_nodes + 1, 0);
    for (std::size_t e = 0; e < n_edges; ++e)
        if (edges[2 * e + 1] == edges[2 * e] + 1) joins[std::size_t(edges[2 * e + 1])] = 1;
    return joins;
}

// jump[v] = 1 when (v - 1, v) or (v, v + 1) is not an edge (or does not exist).
std::vector<u8> walk_jumps(const i32* edges, std::size_t n_edges, std::size_t n_nodes) {
    const std::vector<u8> joins = consecutive_edges(edges, n_edges, n_nodes);
    std::vector<u8> jump(n_nodes);
    for (std::size_t v = 0; v < n_nodes; ++v)
        jump[v] = !joins[v] || v + 1 == n_nodes || !joins[v + 1];
    return jump;
}

}  // namespace

std::vector<u8> encode_edge_bits(const i32* edges, const u8* bits, std::size_t n_edges,
                                 const u8* steiner, std::size_t n_nodes, const u8* known) {
    RangeEncoder rc;
    std::array<BitModel, kEdgeContexts> m{};
    std::vector<u8> deg(n_nodes, 0);
    const std::vector<u8> jump = walk_jumps(edges, n_edges, n_nodes);
    for (std::size_t e = 0; e < n_edges; ++e) {
        const i32 a = edges[2 * e], b = edges[2 * e + 1];
        const int bit = bits[e] ? 1 : 0;
        if (known[e]) {
            if (!bit) throw std::invalid_argument("edge bits: a constraint edge must be a map edge");
        } else {
            rc.encode(m[edge_context(a, b, deg, steiner, jump)], bit);
        }
        if (bit) {
            deg[a] = u8(std::min(deg[a] + 1, 255));
            deg[b] = u8(std::min(deg[b] + 1, 255));
        }
    }
    return rc.finish();
}

std::vector<u8> decode_edge_bits(const u8* data, std::size_t size, const i32* edges,
                                 std::size_t n_edges, const u8* steiner, std::size_t n_nodes,
                                 const u8* known) {
    RangeDecoder rc(data, size);
    std::array<BitModel, kEdgeContexts> m{};
    std::vector<u8> deg(n_nodes, 0), bits(n_edges);
    const std::vector<u8> jump = walk_jumps(edges, n_edges, n_nodes);
    for (std::size_t e = 0; e < n_edges; ++e) {
        const i32 a = edges[2 * e], b = edges[2 * e + 1];
        const int bit = known[e] ? 1 : rc.decode(m[edge_context(a, b, deg, steiner, jump)]);
        bits[e] = u8(bit);
        if (bit) {
            deg[a] = u8(std::min(deg[a] + 1, 255));
            deg[b] = u8(std::min(deg[b] + 1, 255));
        }
    }
    check_payload_end(rc, "edge bits");
    return bits;
}

namespace {

// Constraint models.  A constraint joins two nodes that the Delaunay
// triangulation does not join (else it would not be needed), and the encoder
// walks the nodes along the boundaries, so nearly every constraint joins
// consecutive nodes: one bit per consecutive pair that is not a Delaunay edge
// says whether it is a constraint (in the context of the previous such bit);
// the few others follow as gaps.
struct ConstraintModels {
    BitModel consecutive[2];
    UIntModel from_gap, span;
};

bool has_edge(const i32* edges, const std::vector<std::size_t>& start, i32 a, i32 b) {
    const i32* lo = edges + 2 * start[a];
    std::size_t count = start[a + 1] - start[a];
    while (count > 0) {  // binary search over the `to` of a's edges (sorted)
        const std::size_t half = count / 2;
        if (lo[2 * half + 1] < b) {
            lo += 2 * (half + 1);
            count -= half + 1;
        } else {
            count = half;
        }
    }
    return lo < edges + 2 * start[a + 1] && lo[1] == b;
}

}  // namespace

std::vector<u8> encode_constraints(const i32* cons, std::size_t n_cons, const i32* edges,
                                   std::size_t n_edges, std::size_t n_nodes) {
    const auto start = edge_offsets(edges, n_edges, n_nodes);
    const auto joins = consecutive_edges(edges, n_edges, n_nodes);
    std::vector<u8> is_next(n_nodes, 0);
    std::vector<std::pair<i32, i32>> others;
    for (std::size_t c = 0; c < n_cons; ++c) {
        const i32 a = cons[2 * c], b = cons[2 * c + 1];
        if (c > 0 && std::make_pair(cons[2 * c - 2], cons[2 * c - 1]) >= std::make_pair(a, b))
            throw std::invalid_argument("constraints: not sorted and distinct");
        if (a < 0 || b <= a || std::size_t(b) >= n_nodes)
            throw std::invalid_argument("constraints: bad pair (" + std::to_string(a) + ", " +
                                        std::to_string(b) + ")");
        if (has_edge(edges, start, a, b))
            throw std::invalid_argument("constraints: (" + std::to_string(a) + ", " +
                                        std::to_string(b) + ") is a Delaunay edge");
        if (b == a + 1)
            is_next[std::size_t(a)] = 1;
        else
            others.emplace_back(a, b);
    }
    RangeEncoder rc;
    auto m = std::make_unique<ConstraintModels>();
    int prev = 0;
    for (i32 i = 0; i + 1 < i32(n_nodes); ++i) {
        if (joins[std::size_t(i) + 1]) continue;
        rc.encode(m->consecutive[prev], is_next[std::size_t(i)]);
        prev = is_next[std::size_t(i)];
    }
    i32 last = 0;
    for (const auto& [a, b] : others) {
        encode_uint(rc, m->from_gap, std::uint64_t(a - last));
        encode_uint(rc, m->span, std::uint64_t(b - a - 2));
        last = a;
    }
    return rc.finish();
}

std::vector<i32> decode_constraints(const u8* data, std::size_t size, std::size_t n_cons,
                                    const i32* edges, std::size_t n_edges, std::size_t n_nodes) {
    const auto start = edge_offsets(edges, n_edges, n_nodes);
    const auto joins = consecutive_edges(edges, n_edges, n_nodes);
    RangeDecoder rc(data, size);
    auto m = std::make_unique<ConstraintModels>();
    std::vector<i32> out;
    int prev = 0;
    for (i32 i = 0; i + 1 < i32(n_nodes); ++i) {
        if (joins[std::size_t(i) + 1]) continue;
        prev = rc.decode(m->consecutive[prev]);
        if (prev) {
            if (out.size() / 2 == n_cons)
                throw std::invalid_argument("constraints: more than the header's " +
                                            std::to_string(n_cons));
            out.push_back(i);
            out.push_back(i + 1);
        }
    }
    std::vector<std::pair<i32, i32>> pairs;
    std::int64_t last = 0, last_b = -1;
    for (std::size_t c = out.size() / 2; c < n_cons; ++c) {
        const std::int64_t a = last + std::int64_t(decode_uint(rc, m->from_gap));
        const std::int64_t b = a + 2 + std::int64_t(decode_uint(rc, m->span));
        if (b >= std::int64_t(n_nodes))
            throw std::invalid_argument("constraints: (" + std::to_string(a) + ", " +
                                        std::to_string(b) + ") refers to a node that does not exist");
        if (a == last && b <= last_b)
            throw std::invalid_argument("constraints: not sorted and distinct");
        if (has_edge(edges, start, i32(a), i32(b)))
            throw std::invalid_argument("constraints: (" + std::to_string(a) + ", " +
                                        std::to_string(b) + ") is a Delaunay edge");
        pairs.emplace_back(i32(a), i32(b));
        last = a;
        last_b = b;
    }
    check_payload_end(rc, "constraints");
    for (const auto& [a, b] : pairs) {
        out.push_back(a);
        out.push_back(b);
    }
    return out;
}

namespace {

// Region symbols: the encoder numbers features in order of first appearance,
// so a region is usually the next new feature.  Kind 0 = next new feature,
// 1 = no feature (outside or a gap), 2 = a feature seen before: its rank in
// the list of features by last use follows.  The walk visits neighbouring
// components one after the other, so the islands of one country come in a
// row: the rank is usually 0 (on countries-50m it made the section 2.5 times
// smaller than the feature's index).
struct RegionModels {
    BitModel is_new[3], is_none[3];
    UIntModel index;
};

}  // namespace

std::vector<u8> encode_regions(const std::int64_t* feature, std::size_t n_regions) {
    RangeEncoder rc;
    auto m = std::make_unique<RegionModels>();
    std::int64_t seen = 0;
    int prev = 0;
    std::vector<std::int64_t> recent;  // features by last use, most recent last
    for (std::size_t r = 0; r < n_regions; ++r) {
        const std::int64_t f = feature[r];
        if (f > seen || f < -1)
            throw std::invalid_argument("region " + std::to_string(r) + ": feature index " +
                                        std::to_string(f) + " is not in first-appearance order");
        const int kind = f == seen ? 0 : (f == -1 ? 1 : 2);
        rc.encode(m->is_new[prev], kind == 0);
        if (kind != 0) {
            rc.encode(m->is_none[prev], kind == 1);
            if (kind == 2) {
                const auto it = std::find(recent.rbegin(), recent.rend(), f);
                encode_uint(rc, m->index, std::uint64_t(it - recent.rbegin()));
                recent.erase(std::next(it).base());
            }
        }
        if (kind == 0) ++seen;
        if (kind != 1) recent.push_back(f);
        prev = kind;
    }
    return rc.finish();
}

std::vector<std::int64_t> decode_regions(const u8* data, std::size_t size, std::size_t n_regions) {
    RangeDecoder rc(data, size);
    auto m = std::make_unique<RegionModels>();
    std::vector<std::int64_t> out(n_regions);
    std::int64_t seen = 0;
    int prev = 0;
    std::vector<std::int64_t> recent;  // features by last use, most recent last
    for (std::size_t r = 0; r < n_regions; ++r) {
        int kind = 0;
        if (!rc.decode(m->is_new[prev])) kind = rc.decode(m->is_none[prev]) ? 1 : 2;
        std::int64_t f = kind == 0 ? seen++ : -1;
        if (kind == 2) {
            const std::uint64_t rank = decode_uint(rc, m->index);
            if (rank >= recent.size())
                throw std::invalid_argument("regions: region " + std::to_string(r) +
                                            " refers to feature rank " + std::to_string(rank) +
                                            ", only " + std::to_string(recent.size()) +
                                            " features have appeared");
            const auto it = recent.end() - 1 - std::ptrdiff_t(rank);
            f = *it;
            recent.erase(it);
        }
        if (kind != 1) recent.push_back(f);
        out[r] = f;
        prev = kind;
    }
    check_payload_end(rc, "regions");
    return out;
}

}  // namespace pmcdt
