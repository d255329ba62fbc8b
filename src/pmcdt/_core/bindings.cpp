// Python bindings of the compiled core (nanobind).  Arrays in, arrays out; the
// validated Python API lives in pmcdt.geometry.  Results are handed to numpy
// without a copy: the std::vector moves into a capsule that owns it.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <vector>

#include "canonicalize.hpp"
#include "bind_util.hpp"
#include "delaunay.hpp"

namespace nb = nanobind;
using namespace pmcdt;

void bind_conforming(nanobind::module_&);
void bind_constrained(nanobind::module_&);  // bind_constrained.cpp
void bind_order(nanobind::module_&);        // bind_order.cpp
void bind_planar(nanobind::module_&);       // bind_planar.cpp
void bind_symbols(nanobind::module_&);      // bind_symbols.cpp

namespace {

using PointsIn = PairsIn;
using TrianglesIn = nb::ndarray<const std::int32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;

}  // namespace

void bind_entropy(nb::module_& m);

NB_MODULE(_core, m) {
    m.doc() = "pmcdt compiled core: exact predicates and canonical Delaunay triangulation";

    m.def(
        "delaunay",
        [](PointsIn points) {
            const std::vector<Pt> P = to_points(points);
            std::vector<std::int32_t> tri;
            {
                nb::gil_scoped_release release;
                tri = std::move(delaunay_mesh(P).tri);
            }
            return to_numpy(std::move(tri), 3);
        },
        nb::arg("points"), "Canonical Delaunay triangles (M, 3) of distinct int32 grid points.");

    m.def(
        "delaunay_edges",
        [](PointsIn points) {
            const std::vector<Pt> P = to_points(points);
            std::vector<std::int32_t> edges;
            {
                nb::gil_scoped_release release;
                const Mesh mesh = delaunay_mesh(P);
                edges = sorted_edges(mesh, std::int32_t(P.size()));
            }
            return to_numpy(std::move(edges), 2);
        },
        nb::arg("points"), "Canonical Delaunay edges (E, 2), from < to, sorted by (from, to).");

    m.def(
        "triangle_edges",
        [](TrianglesIn triangles, std::int32_t n) {
            const std::int32_t* t = triangles.data();
            const std::size_t nt = triangles.shape(0);
            for (std::size_t i = 0; i < 3 * nt; ++i)
                if (t[i] < 0 || t[i] >= n)
                    throw std::invalid_argument("triangle " + std::to_string(i / 3) +
                                                " has vertex index " + std::to_string(t[i]) +
                                                " outside [0, " + std::to_string(n) + ")");
            std::vector<std::int32_t> edges;
            {
                nb::gil_scoped_release release;
                edges = sorted_edges(t, nt, n);
            }
            return to_numpy(std::move(edges), 2);
        },
        nb::arg("triangles"), nb::arg("n_points"),
        "Undirected edges (E, 2) of a triangle list, from < to, sorted by (from, to).");

    m.def(
        "canonicalize",
        [](PointsIn points, TrianglesIn triangles) {
            const std::vector<Pt> P = to_points(points);
            std::vector<std::int32_t> tri(triangles.data(), triangles.data() + 3 * triangles.shape(0));
            {
                nb::gil_scoped_release release;
                check_distinct(P);
                tri = std::move(canonicalize(P, std::move(tri)).tri);
            }
            return to_numpy(std::move(tri), 3);
        },
        nb::arg("points"), nb::arg("triangles"),
        "Validates a triangulation and flips it into the canonical Delaunay triangulation.");

    bind_entropy(m);
    bind_conforming(m);
    bind_constrained(m);
    bind_order(m);
    bind_planar(m);
    bind_symbols(m);
}
