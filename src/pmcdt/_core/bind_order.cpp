// Bindings of the node order (order.hpp).  The validated API is
// pmcdt.codec.order (int64 arrays, indices checked there).
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <vector>

#include "bind_util.hpp"
#include "order.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {
using Pairs = nb::ndarray<const std::int64_t, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
}

void bind_order(nb::module_& m) {
    m.def(
        "boundary_walk",
        [](Pairs points, Pairs edges, Pairs prefer) {
            std::vector<std::int64_t> out;
            {
                nb::gil_scoped_release release;
                out = boundary_walk(points.data(), points.shape(0), edges.data(),
                                    edges.shape(0), prefer.data(), prefer.shape(0));
            }
            return to_numpy(std::move(out));
        },
        nb::arg("points"), nb::arg("edges"), nb::arg("prefer"),
        "A permutation of the nodes that follows the graph of the edges (order.hpp).");
    m.def(
        "stream_order",
        [](Pairs points, std::int64_t n_original, Pairs map_edges, Pairs prefer) {
            std::vector<std::int64_t> out;
            {
                nb::gil_scoped_release release;
                out = stream_order(points.data(), points.shape(0), n_original,
                                   map_edges.data(), map_edges.shape(0), prefer.data(),
                                   prefer.shape(0));
            }
            return to_numpy(std::move(out));
        },
        nb::arg("points"), nb::arg("n_original"), nb::arg("map_edges"), nb::arg("prefer"),
        "The compact profile's node order (order.hpp).");
}
