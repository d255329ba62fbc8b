// Python bindings of the constrained Delaunay triangulation (nanobind).  The
// validated API lives in pmcdt.constrained.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/pair.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "bind_util.hpp"
#include "constrained.hpp"
#include "delaunay.hpp"
#include "topology.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

using Flags = nb::ndarray<nb::numpy, bool, nb::ndim<1>>;

Flags to_flags(const std::vector<bool>& flags) {
    std::vector<char> f(flags.begin(), flags.end());
    const std::size_t shape[1] = {f.size()};
    auto* owned = new std::vector<char>(std::move(f));
    nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<char>*>(p); });
    return Flags(reinterpret_cast<bool*>(owned->data()), 1, shape, owner);
}

// The sorted edges of the mesh and, per edge, whether it lies on a constraint
// (`on_constraint` per half-edge; empty: none does).
std::pair<std::vector<std::int32_t>, std::vector<bool>> edges_and_flags(
    const Mesh& M, const std::vector<char>& on_constraint, std::int32_t n) {
    std::vector<std::int32_t> edges = sorted_edges(M.tri.data(), M.tri.size() / 3, n);
    const std::size_t ne = edges.size() / 2;
    std::vector<bool> flag(ne, false);
    auto key = [&](std::size_t k) { return std::pair(edges[2 * k], edges[2 * k + 1]); };
    for (std::size_t e = 0; e < on_constraint.size(); ++e) {
        if (!on_constraint[e]) continue;
        std::int32_t a = M.tri[e], b = M.tri[next_he(std::int32_t(e))];
        if (a > b) std::swap(a, b);
        // Binary search over the (from, to)-sorted edge list.
        std::size_t lo = 0, hi = ne;
        while (lo < hi) {
            const std::size_t mid = (lo + hi) / 2;
            if (key(mid) < std::pair(a, b)) lo = mid + 1;
            else hi = mid;
        }
        flag[lo] = true;
    }
    return {std::move(edges), std::move(flag)};
}

// A Delaunay triangulation kept on the C++ side, into which constraints can be
// inserted later: the decoder reads the constraints against the Delaunay edges,
// then puts them into the same mesh instead of triangulating again.
struct MeshHandle {
    std::vector<Pt> P;
    Mesh M;
    std::vector<char> on;  // per half-edge: on a constraint (empty before constrain)
    std::vector<std::int32_t> place;  // canonical_places(M.tri), kept until constrain

    explicit MeshHandle(const PairsIn& points) : P(to_points(points)) {
        nb::gil_scoped_release release;
        M = delaunay_mesh(P);
        place = canonical_places(M.tri);
    }
};

}  // namespace

void bind_constrained(nb::module_& m) {
    nb::class_<MeshHandle>(m, "DelaunayMesh",
                           "Canonical Delaunay triangulation of distinct int32 grid points, "
                           "kept for constraint insertion.")
        .def(nb::init<PairsIn>(), nb::arg("points"))
        .def("triangles", [](const MeshHandle& h) {
            return to_numpy(normalized_triangles(h.M.tri, h.place), 3);
        }, "Triangles (M, 3), as `delaunay` (or `constrained_delaunay` once constrained).")
        .def("halfedges", [](const MeshHandle& h) {
            return to_numpy(normalized_twins(h.M.opp, h.place));
        }, "Per half-edge 3t + i (from vertex i of triangle t to the next), its twin, or -1 "
           "on the hull.")
        .def("constrain", [](MeshHandle& h, PairsIn constraints) {
            std::vector<std::int32_t> C = to_pairs(constraints);
            nb::gil_scoped_release release;
            constrain_mesh(h.M, h.P, C, &h.on);
            h.place = canonical_places(h.M.tri);
            return h.M.n_triangles();
        }, nb::arg("constraints"),
           "Insert constraint edges, as `constrained_delaunay` would; returns the triangle count.")
        .def("edges", [](const MeshHandle& h) {
            std::vector<std::int32_t> edges;
            std::vector<bool> flags;
            {
                nb::gil_scoped_release release;
                auto r = edges_and_flags(h.M, h.on, std::int32_t(h.P.size()));
                edges = std::move(r.first);
                flags = std::move(r.second);
            }
            return std::make_pair(to_numpy(std::move(edges), 2), to_flags(flags));
        }, "Edges (E, 2), from < to, sorted by (from, to), and per edge whether it lies on a "
           "constraint.");
}
