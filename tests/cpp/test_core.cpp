// Unit tests of the compiled core, each part alone: the mesh operations and
// their vertex index, legalisation, the dynamic triangulation, the bucketing
// helper, the PSLG validator, the constrained triangulation, the conformer's
// piece index, split policy and removal pass, the conforming triangulation and
// the topology helpers.  Built and run by `make cpptest` (part of
// `make test`); plain asserts that throw, no framework.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <random>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "bucket_grid.hpp"
#include "conforming.hpp"
#include "conforming_index.hpp"
#include "conforming_removal.hpp"
#include "conforming_split.hpp"
#include "constrained.hpp"
#include "csr.hpp"
#include "delaunay.hpp"
#include "locate.hpp"
#include "pslg.hpp"
#include "topology.hpp"

using namespace pmcdt;

namespace {

int failures = 0;

#define CHECK(cond)                                                                   \
    do {                                                                              \
        if (!(cond)) throw std::runtime_error(std::string(__FILE__ ":") +             \
                                              std::to_string(__LINE__) + ": " #cond); \
    } while (0)

// Runs `body` and reports it; a test fails by throwing.
void run(const char* name, const std::function<void()>& body) {
    try {
        body();
        std::printf("ok    %s\n", name);
    } catch (const std::exception& e) {
        ++failures;
        std::printf("FAIL  %s: %s\n", name, e.what());
    }
}

// Throws unless f throws std::invalid_argument / runtime_error whose message has `part`.
template <class E>
void expect_error(const std::function<void()>& f, const std::string& part) {
    try {
        f();
    } catch (const E& e) {
        if (std::string(e.what()).find(part) == std::string::npos)
            throw std::runtime_error(std::string("wrong message: ") + e.what());
        return;
    }
    throw std::runtime_error("no error, expected one saying: " + part);
}

std::vector<Pt> random_points(std::size_t n, int range, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_int_distribution<int> d(0, range);
    std::set<std::pair<int, int>> seen;
    std::vector<Pt> P;
    while (P.size() < n) {
        const Pt p{d(rng), d(rng)};
        if (seen.insert({p.x, p.y}).second) P.push_back(p);
    }
    return P;
}

// Every live half-edge's opposite points back, and vhe[v] leaves v.
void check_topology(const Mesh& m) {
    for (i32 e = 0; e < i32(m.tri.size()); ++e) {
        if (m.is_dead(e / 3)) continue;
        if (m.opp[e] >= 0) {
            CHECK(m.opp[m.opp[e]] == e);
            CHECK(m.tri[m.opp[e]] == m.tri[next_he(e)]);
        }
    }
    for (i32 v = 0; v < i32(m.vhe.size()); ++v)
        if (m.vhe[v] >= 0) CHECK(m.tri[m.vhe[v]] == v && !m.is_dead(m.vhe[v] / 3));
}

// Every interior edge is locally Delaunay under the canonical test.
void check_delaunay(const Mesh& m, const std::vector<Pt>& P) {
    for (i32 e = 0; e < i32(m.tri.size()); ++e) {
        const i32 o = m.opp[e];
        if (m.is_dead(e / 3) || o < 0) continue;
        CHECK(!incircle_perturbed(P[m.tri[e]], P[m.tri[next_he(e)]], P[m.tri[prev_he(e)]],
                                  P[m.tri[prev_he(o)]]));
    }
}

void test_mesh_operations() {
    // A triangle, a point inside it and one on an edge: vhe stays valid throughout.
    std::vector<Pt> P{{0, 0}, {10, 0}, {0, 10}, {3, 3}, {5, 0}};
    Mesh m;
    m.add_triangle(0, 1, 2);
    m.index_vertices(i32(P.size()));
    std::vector<i32> stack;
    m.split_triangle(0, 3, stack);
    CHECK(m.n_triangles() == 3 && stack.size() == 3);
    check_topology(m);
    stack.clear();
    m.split_edge(0, 4, stack);  // half-edge 0 runs 0 -> 1 in triangle (0, 1, 3)
    check_topology(m);
    m.legalize(P, stack, Legalize::Apex);
    check_topology(m);
    check_delaunay(m, P);
    CHECK(m.has_edge(4, 0) && m.has_edge(4, 1) && !m.has_edge(0, 1));
    CHECK(m.on_hull(4) && !m.on_hull(3));
}

void test_legalize_respects_fixed_edges() {
    // A square's non-Delaunay diagonal stays when fixed, flips when not.
    std::vector<Pt> P{{0, 0}, {10, 1}, {11, 11}, {1, 10}};
    for (const bool fixed : {true, false}) {
        Mesh m;
        m.add_triangle(0, 1, 2);
        m.add_triangle(0, 2, 3);
        m.link(2, 3);  // 2 -> 0 with 0 -> 2
        m.index_vertices(4);
        std::vector<i32> stack{2};
        int flips = 0;
        m.legalize(P, stack, Legalize::All, [&](i32) { return fixed; }, [&](i32) { ++flips; });
        CHECK(flips == (fixed ? 0 : 1));
        CHECK(m.has_edge(0, 2) == fixed && m.has_edge(1, 3) == !fixed);
        check_topology(m);
    }
}

void test_dynamic_insert_and_remove_are_canonical() {
    // Inside a box whose corners come first: every later point is interior.
    std::vector<Pt> P{{0, 0}, {62, 0}, {0, 62}, {62, 62}};
    for (const Pt p : random_points(300, 60, 1)) P.push_back({p.x + 1, p.y + 1});
    std::vector<Pt> first(P.begin(), P.begin() + 200);
    DynamicDelaunay dt(first, delaunay_mesh(first));
    for (std::size_t i = 200; i < P.size(); ++i) {
        const i32 v = dt.add_point(P[i]);
        dt.insert(v, dt.locate(P[i], 0), [](i32, i32) {});
    }
    check_topology(dt.m);
    check_delaunay(dt.m, dt.P);
    // After deletions (a vertex whose star has no strictly convex ear stays, and
    // remove says so) the mesh is the canonical triangulation of the points left.
    std::vector<i32> id(P.size(), -1);
    std::vector<Pt> left(first);
    for (i32 v = 0; v < 200; ++v) id[v] = v;
    for (i32 v = 200; v < i32(dt.P.size()); ++v)
        if (!dt.remove(v)) {
            id[v] = i32(left.size());
            left.push_back(P[v]);
        }
    check_topology(dt.m);
    check_delaunay(dt.m, dt.P);
    std::vector<i32> mine;
    dt.m.for_each_triangle([&](i32 a, i32 b, i32 c) { mine.insert(mine.end(), {id[a], id[b], id[c]}); });
    CHECK(normalized_triangles(mine) == normalized_triangles(delaunay_mesh(left).tri));
    CHECK(left.size() < P.size());
}

void test_csr_is_a_stable_bucketing() {
    const std::vector<int> keys{2, 0, 2, 1, 0, 2};
    const Csr<int> c(3, [&](auto&& add) {
        for (int i = 0; i < int(keys.size()); ++i) add(std::size_t(keys[i]), i);
    });
    CHECK((c.start == std::vector<i32>{0, 2, 3, 6}));
    CHECK((c.items == std::vector<int>{1, 4, 3, 0, 2, 5}));
}

void test_pslg_validator_names_the_fault() {
    const std::vector<Pt> P{{0, 0}, {4, 4}, {0, 4}, {4, 0}, {2, 2}, {8, 8}};
    validate_pslg(P, {0, 4, 4, 1});
    expect_error<std::invalid_argument>([&] { validate_pslg({P.begin(), P.begin() + 4}, {0, 1, 2, 3}); },
                                        "segments 0 and 1 cross");
    expect_error<std::invalid_argument>([&] { validate_pslg(P, {0, 1}); },
                                        "point 4 (2, 2) lies on the interior of segment 0");
    expect_error<std::invalid_argument>([&] { validate_pslg(P, {4, 5, 0, 1}); },
                                        "point 1 (4, 4) lies on the interior of segment 0");
    expect_error<std::invalid_argument>([&] { validate_pslg(P, {0, 1, 1, 0}); },
                                        "are duplicates");
    expect_error<std::invalid_argument>([&] { validate_pslg(P, {0, 9}); }, "outside [0, 6)");
    expect_error<std::invalid_argument>([&] { validate_pslg({{1, 1}, {1, 1}}, {}); },
                                        "duplicate points: 0 and 1");
}

void test_constrained_mesh_contains_its_constraints() {
    // The Delaunay triangulation of this quadrilateral uses 1-3; the constraint forces 0-2.
    const std::vector<Pt> P{{0, 0}, {4, 1}, {5, 5}, {1, 4}};
    Mesh d = delaunay_mesh(P);
    d.index_vertices(4);
    CHECK(d.has_edge(1, 3));
    std::vector<char> on;
    const Mesh m = constrained_mesh(P, {0, 2}, &on);
    check_topology(m);
    CHECK(m.has_edge(0, 2) && !m.has_edge(1, 3));
    CHECK(std::count(on.begin(), on.end(), 1) == 2);
    expect_error<std::invalid_argument>(
        [&] { constrained_mesh({{0, 0}, {4, 4}, {0, 4}, {4, 0}}, {0, 1, 2, 3}); }, "cross");
    expect_error<std::invalid_argument>(
        [&] { constrained_mesh({{0, 0}, {2, 2}, {4, 4}, {0, 4}}, {0, 2}); }, "passes through");
}

// Inserts a Steiner point at q between u and v on segment s (chains and mesh).
i32 add_steiner(DynamicDelaunay& dt, Chains& c, i32 s, i32 u, i32 v, Pt q) {
    const DynamicDelaunay::Loc loc = dt.locate(q, dt.m.vhe[u]);
    const i32 p = dt.add_point(q);
    c.add_steiner(s, u, v);
    dt.insert(p, loc, [](i32, i32) {});
    c.join(s, u, p);
    c.join(s, p, v);
    return p;
}

void test_piece_index_matches_brute_force() {
    // Horizontal segments (they cannot cross) among random points, chains bent by Steiner
    // points one cell off their segment; every answer of the index against a scan of all.
    std::vector<Pt> P;
    for (const Pt p : random_points(300, 200, 7)) {
        bool near = false;  // no random point on or next to a segment
        for (i32 k = 0; k < 8; ++k) near |= std::abs(p.y - (10 + 23 * k)) <= 2;
        if (!near) P.push_back(p);
    }
    std::vector<i32> seg;
    for (i32 k = 0; k < 8; ++k) {
        P.push_back({5, 10 + 23 * k});
        P.push_back({195, 10 + 23 * k + 1});
        seg.insert(seg.end(), {i32(P.size()) - 2, i32(P.size()) - 1});
    }
    DynamicDelaunay dt(P, delaunay_mesh(P));
    Chains c(dt.P, seg);
    PieceIndex index(dt.P, c);
    index.build();
    for (i32 s = 0; s < c.S; ++s) {  // one Steiner point per segment, a cell above it
        const Pt A = dt.P[c.first(s)];
        const i32 p = add_steiner(dt, c, s, c.first(s), c.second(s), {A.x + 40 + 10 * s, A.y + 1});
        index.add_vertex(p);
        index.register_piece(s, c.first(s), p);
        index.register_piece(s, p, c.second(s));
    }
    auto brute_in_other = [&](Pt q, i32 s) {
        bool hit = false;
        for (i32 t = 0; t < c.S; ++t)
            if (t != s)
                c.for_each_piece(t, [&](i32 u, i32 v) {
                    hit |= in_quad(c.frame[t], dt.P[u], dt.P[v], q);
                });
        return hit;
    };
    auto brute_empty = [&](i32 s, i32 u, i32 v, i32 skip) {
        for (i32 w = 0; w < i32(dt.P.size()); ++w)
            if (c.live(w) && w != u && w != v && w != skip &&
                in_quad(c.frame[s], dt.P[u], dt.P[v], dt.P[w]))
                return false;
        return true;
    };
    int hits = 0;
    for (i32 y = 0; y < 200; ++y)
        for (i32 x = 0; x < 200; x += 3) {
            const bool want = brute_in_other({x, y}, 0);
            CHECK(index.in_other_quad({x, y}, 0) == want);
            hits += want;
        }
    CHECK(hits > 50);
    for (i32 s = 0; s < c.S; ++s)
        c.for_each_piece(s, [&](i32 u, i32 v) {
            CHECK(index.quad_empty(s, u, v, -1) == brute_empty(s, u, v, -1));
        });
    // Splitting segment 0 just beyond its Steiner point, higher up, would wrap the quad
    // around it; lower down it would not.
    const i32 a = c.first(0), b = c.second(0), p0 = c.head[0];
    CHECK(!index.split_quads_empty(0, a, b, {dt.P[p0].x + 1, dt.P[p0].y + 1}));
    CHECK(index.split_quads_empty(0, a, b, {dt.P[p0].x + 1, dt.P[p0].y - 1}));
    // Deleted from the index, the Steiner point is no longer seen.
    index.remove_vertex(p0);
    c.alive[p0 - c.N] = 0;
    c.join(0, a, b);
    index.register_piece(0, a, b);
    CHECK(index.quad_empty(0, a, b, -1));
    for (i32 y = 0; y < 200; y += 2)
        for (i32 x = 0; x < 200; x += 5)
            CHECK(index.in_other_quad({x, y}, 1) == brute_in_other({x, y}, 1));
}

void test_removal_pass_keeps_only_needed_points() {
    // A segment that is a Delaunay edge gets three needless Steiner points; a second one,
    // far from it, blocked by (105, 51) and (105, 49), needs its middle one.
    const std::vector<Pt> P{{0, 50}, {40, 50}, {16, 100}, {23, 0}, {100, 50}, {110, 50}, {105, 51}, {105, 49}};
    const std::vector<i32> seg{0, 1, 4, 5};
    DynamicDelaunay dt(P, delaunay_mesh(P));
    Chains c(dt.P, seg);
    PieceIndex index(dt.P, c);
    index.build();
    i32 u = 0;
    for (const i32 x : {10, 20, 30}) u = add_steiner(dt, c, 0, u, 1, {x, 50});
    add_steiner(dt, c, 1, 4, 5, {105, 50});
    for (i32 v = c.N; v < i32(dt.P.size()); ++v) index.add_vertex(v);
    for (i32 s = 0; s < 2; ++s) c.for_each_piece(s, [&](i32 a, i32 b) { index.register_piece(s, a, b); });
    std::vector<i32> ring;
    CHECK(removable(dt, c.N, 0, c.nxt[0], ring) && ring.size() >= 3);
    CHECK(!removable(dt, c.N + 3, 4, 5, ring));
    removal_pass(dt, c, index);
    CHECK((c.alive == std::vector<char>{0, 0, 0, 1}));
    CHECK(c.head[0] == 1 && c.tail[0] == 0 && c.head[1] == c.N + 3);
    check_topology(dt.m);
    check_delaunay(dt.m, dt.P);
    CHECK(dt.has_edge(0, 1) && dt.has_edge(4, c.N + 3) && dt.has_edge(c.N + 3, 5));
}

void test_dyadic_shells() {
    // The coarsest multiple of a power of two in the interval: shells shared by a fan.
    CHECK(dyadic_between(3, 5) == 4);
    CHECK(dyadic_between(5, 7) == 6);
    CHECK(dyadic_between(100, 130) == 128);
    CHECK(dyadic_between(0.3, 0.4) == 0.375);
}

void test_conforming_result_passes_its_verifier() {
    // A segment the Delaunay triangulation lacks, conformed and as a constraint.
    const std::vector<Pt> P{{0, 2}, {10, 2}, {5, 3}, {5, 1}};
    ConformingOptions opt;
    const ConformingResult r = conforming_mesh(P, {0, 1}, opt);
    CHECK(r.points.size() == 5 && r.chain_nodes.size() == 3);
    verify_conforming(r, {0, 1}, 4);
    opt.budget = 0;
    const ConformingResult c = conforming_mesh(P, {0, 1}, opt);
    CHECK(c.constrained == std::vector<i32>{0} && c.points.size() == 4);
    verify_conforming(c, {0, 1}, 4);
    // A broken result is caught.
    ConformingResult bad = r;
    bad.chain_nodes = {0, 1};
    bad.chain_offsets = {0, 2};
    expect_error<std::runtime_error>([&] { verify_conforming(bad, {0, 1}, 4); }, "");
}

// Rays from one apex at angles from the apex's x axis, all of length R, rounded to the grid.
std::vector<Pt> fan(double R, const std::vector<double>& degrees) {
    std::vector<Pt> P{{i32(R + 10), i32(R + 10)}};
    for (const double d : degrees) {
        const double a = d * 3.141592653589793 / 180;
        P.push_back({i32(std::lround(R + 10 + R * std::cos(a))), i32(std::lround(R + 10 + R * std::sin(a)))});
    }
    return P;
}

void test_thin_wedges_conform_or_are_named() {
    // 40 rays 0.005 degrees apart, 200,000 cells long, their ends truncated to the grid
    // (so not on one circle): conformed by shells on grid lines (CGAL's
    // make_conforming_Delaunay_2 adds 4,140 points at doubles).
    std::vector<Pt> P{{10, 10}};
    for (int k = 0; k < 40; ++k) {
        const double a = k * 0.005 * 3.141592653589793 / 180;
        P.push_back({i32(10 + 200000 * std::cos(a)), i32(10 + 200000 * std::sin(a))});
    }
    std::vector<double> geometric{0};
    std::vector<i32> seg;
    for (i32 k = 1; k <= 40; ++k) seg.insert(seg.end(), {0, k});
    ConformingOptions opt;
    const ConformingResult r = conforming_mesh(P, seg, opt);
    verify_conforming(r, seg, i32(P.size()));
    CHECK(r.points.size() - P.size() < 4140);
    // 200 wedges from 1 down to 0.01 degrees on a grid of 10^6: too thin near the apex
    // for any grid point, named at once.
    for (int k = 0; k < 200; ++k) geometric.push_back(geometric.back() + std::pow(0.01, k / 199.0));
    seg.clear();
    for (i32 k = 1; k <= 201; ++k) seg.insert(seg.end(), {0, k});
    expect_error<std::runtime_error>([&] { conforming_mesh(fan(1e6, geometric), seg, opt); },
                                     "cannot be conformed on the grid: they meet at 0.0");
}

void test_topology_helpers() {
    const std::vector<i32> tri{2, 0, 1, 1, 3, 2};
    CHECK((normalized_triangles(tri) == std::vector<i32>{0, 1, 2, 1, 3, 2}));
    const std::vector<i32> e = sorted_edges(tri.data(), 2, 4);
    CHECK((e == std::vector<i32>{0, 1, 0, 2, 1, 2, 1, 3, 2, 3}));
    // The diagonal 1-2 marked: two regions, numbered by their least triangle.
    const std::vector<u8> marked{0, 0, 1, 0, 0};
    i32 n = 0;
    const std::vector<i32> region = label_regions(tri.data(), 2, e.data(), marked.data(), 5, 4, &n);
    CHECK(n == 2 && (region == std::vector<i32>{0, 1}));
    const std::vector<u8> none(5, 0);
    CHECK(label_regions(tri.data(), 2, e.data(), none.data(), 5, 4, &n) == std::vector<i32>(2, 0));
}

}  // namespace

int main() {
    run("mesh operations keep the vertex index", test_mesh_operations);
    run("legalize respects fixed edges", test_legalize_respects_fixed_edges);
    run("dynamic insert and remove are canonical", test_dynamic_insert_and_remove_are_canonical);
    run("csr is a stable bucketing", test_csr_is_a_stable_bucketing);
    run("pslg validator names the fault", test_pslg_validator_names_the_fault);
    run("constrained mesh contains its constraints", test_constrained_mesh_contains_its_constraints);
    run("piece index matches brute force", test_piece_index_matches_brute_force);
    run("removal pass keeps only needed points", test_removal_pass_keeps_only_needed_points);
    run("dyadic shells", test_dyadic_shells);
    run("conforming result passes its verifier", test_conforming_result_passes_its_verifier);
    run("thin wedges conform or are named", test_thin_wedges_conform_or_are_named);
    run("topology helpers", test_topology_helpers);
    if (failures) std::printf("%d failed\n", failures);
    return failures ? 1 : 0;
}
