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
#include "topology.hpp"

namespace nb = nanobind;
using namespace pmcdt;

void bind_conforming(nanobind::module_&);
void bind_constrained(nanobind::module_&);  // bind_constrained.cpp
void bind_order(nanobind::module_&);        // bind_order.cpp
void bind_planar(nanobind::module_&);       // bind_planar.cpp
void bind_sides(nanobind::module_&);        // bind_sides.cpp
void bind_symbols(nanobind::module_&);      // bind_symbols.cpp

namespace {

using PointsIn = PairsIn;
using TrianglesIn = nb::ndarray<const std::int32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using IndexIn = nb::ndarray<const std::int32_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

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
                tri = std::move(delaunay_mesh(P).tri);  // the rest of the mesh freed first
                normalize_triangles(tri);
            }
            return to_numpy(std::move(tri), 3);
        },
        nb::arg("points"), "Canonical Delaunay triangles (M, 3) of distinct int32 grid points.");

    m.def(
        "normalize_triangles",
        [](TrianglesIn triangles, IndexIn twins) {
            const std::size_t m = triangles.shape(0);
            if (twins.shape(0) != 0 && twins.shape(0) != 3 * m)
                throw std::invalid_argument("normalize_triangles: one twin per half-edge, or none");
            std::vector<std::int32_t> tri(triangles.data(), triangles.data() + 3 * m);
            std::vector<std::int32_t> opp(twins.data(), twins.data() + twins.shape(0));
            std::vector<std::int32_t> order(m);
            {
                nb::gil_scoped_release release;
                for (const std::int32_t h : opp)
                    if (h < -1 || h >= std::int32_t(3 * m))
                        throw std::invalid_argument("normalize_triangles: twin out of range");
                const std::vector<std::int32_t> place = canonical_places(tri);
                for (std::size_t t = 0; t < m; ++t) order[std::size_t(place[t] / 3)] = std::int32_t(t);
                if (!opp.empty()) opp = normalized_twins(opp, place);
                tri = normalized_triangles(tri, place);
            }
            return nb::make_tuple(to_numpy(std::move(tri), 3), to_numpy(std::move(order)),
                                  to_numpy(std::move(opp)));
        },
        nb::arg("triangles"), nb::arg("twins"),
        "Triangles (M, 3) in the canonical order, per row the input row it came from, and the "
        "half-edge twins renumbered to match (empty in, empty out).");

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
            std::vector<std::int32_t> edges;  // indices checked by geometry.as_triangles
            {
                nb::gil_scoped_release release;
                edges = sorted_edges(triangles.data(), triangles.shape(0), n);
            }
            return to_numpy(std::move(edges), 2);
        },
        nb::arg("triangles"), nb::arg("n_points"),
        "Undirected edges (E, 2) of a triangle list, from < to, sorted by (from, to).");

    m.def(
        "label_regions",
        [](TrianglesIn tri, PairsIn edges,
           nb::ndarray<const std::uint8_t, nb::ndim<1>, nb::c_contig, nb::device::cpu> marked,
           std::int32_t n_nodes) {
            if (marked.shape(0) != edges.shape(0))
                throw std::invalid_argument("label_regions: one mark per edge");
            std::int32_t count = 0;
            std::vector<std::int32_t> region;
            {
                nb::gil_scoped_release release;
                region = label_regions(tri.data(), tri.shape(0), edges.data(), marked.data(),
                                       edges.shape(0), n_nodes, &count);
            }
            return nb::make_tuple(to_numpy(std::move(region)), count);
        },
        nb::arg("triangles"), nb::arg("edges"), nb::arg("marked"), nb::arg("n_nodes"),
        "Regions of triangles between marked edges, numbered in canonical triangle order.");

    m.def(
        "canonicalize",
        [](PointsIn points, TrianglesIn triangles) {
            const std::vector<Pt> P = to_points(points);
            std::vector<std::int32_t> tri(triangles.data(), triangles.data() + 3 * triangles.shape(0));
            {
                nb::gil_scoped_release release;
                check_distinct(P);
                tri = std::move(canonicalize(P, std::move(tri)).tri);
                normalize_triangles(tri);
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
    bind_sides(m);
    bind_symbols(m);
}
