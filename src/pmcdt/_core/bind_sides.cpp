// Bindings of the triangle labels from directed edge sides (sides.hpp).  The validated API
// is pmcdt.embed.triangle_features.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <stdexcept>
#include <vector>

#include "bind_util.hpp"
#include "sides.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {
using Tri = nb::ndarray<const std::int32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using Pairs = nb::ndarray<const std::int64_t, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using Labels = nb::ndarray<const std::int64_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;
}  // namespace

void bind_sides(nb::module_& m) {
    m.def(
        "side_labels",
        [](Tri tri, std::int32_t n_nodes, Pairs pairs, Labels left, Labels right) {
            if (left.shape(0) != pairs.shape(0) || right.shape(0) != pairs.shape(0))
                throw std::invalid_argument("side_labels: one left and one right label per pair");
            std::vector<std::int64_t> out;
            {
                nb::gil_scoped_release release;
                out = side_labels(tri.data(), tri.shape(0), n_nodes, pairs.data(), left.data(),
                                  right.data(), pairs.shape(0));
            }
            return to_numpy(std::move(out));
        },
        nb::arg("triangles"), nb::arg("n_nodes"), nb::arg("pairs"), nb::arg("left"),
        nb::arg("right"),
        "Label of every triangle from directed pairs with their left and right labels (sides.hpp).");
}
