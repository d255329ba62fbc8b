// Python bindings of the conforming triangulation (nanobind): arrays in,
// arrays out.  The validated API is pmcdt.conforming.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <vector>

#include "bind_util.hpp"
#include "conforming.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

using PointsIn = PairsIn;
using SegmentsIn = PairsIn;
using TrianglesIn = nb::ndarray<const std::int32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using IndexIn = nb::ndarray<const std::int32_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

template <class A>
std::vector<i32> flat(const A& a) {
    std::size_t n = 1;
    for (std::size_t d = 0; d < a.ndim(); ++d) n *= a.shape(d);
    return std::vector<i32>(a.data(), a.data() + n);
}

}  // namespace

void bind_conforming(nb::module_& m) {
    m.def(
        "verify_conforming",
        [](PointsIn points, TrianglesIn triangles, IndexIn chain_offsets, IndexIn chain_nodes,
           IndexIn steiner_segment, IndexIn constrained, SegmentsIn segments) {
            ConformingResult r;
            r.points = to_points(points);
            r.triangles = flat(triangles);
            r.chain_offsets = flat(chain_offsets);
            r.chain_nodes = flat(chain_nodes);
            r.steiner_segment = flat(steiner_segment);
            r.constrained = flat(constrained);
            const std::vector<i32> seg = flat(segments);
            const i32 n_input = i32(r.points.size() - r.steiner_segment.size());
            nb::gil_scoped_release release;
            verify_conforming(r, seg, n_input);
        },
        nb::arg("points"), nb::arg("triangles"), nb::arg("chain_offsets"), nb::arg("chain_nodes"),
        nb::arg("steiner_segment"), nb::arg("constrained"), nb::arg("segments"),
        "Checks a conforming result exactly; raises RuntimeError naming the first failure.");

    m.def(
        "validate_pslg",
        [](PointsIn points, SegmentsIn segments) {
            const std::vector<Pt> P = to_points(points);
            const std::vector<i32> seg = to_pairs(segments);
            nb::gil_scoped_release release;
            validate_pslg(P, seg);
        },
        nb::arg("points"), nb::arg("segments"),
        "Raises ValueError naming the offending segments when the graph is not a valid PSLG.");

    m.def(
        "conforming",
        [](PointsIn points, SegmentsIn segments, std::int64_t max_steiner, bool verify,
           std::int64_t budget,
           nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>
               segment_budget) {
            const std::vector<Pt> P = to_points(points);
            const std::vector<i32> seg = to_pairs(segments);
            if (segment_budget.shape(0) != 0 && segment_budget.shape(0) != segments.shape(0))
                throw std::invalid_argument("conforming: segment_budget needs one entry per segment");
            ConformingResult r;
            {
                nb::gil_scoped_release release;
                ConformingOptions opt;
                opt.max_steiner = max_steiner;
                opt.verify = verify;
                opt.budget = budget;
                opt.segment_budget.assign(segment_budget.data(),
                                          segment_budget.data() + segment_budget.shape(0));
                r = conforming_mesh(P, seg, opt);
            }
            const std::size_t n = r.points.size();
            std::vector<std::int64_t> pts(2 * n);
            for (std::size_t i = 0; i < n; ++i) {
                pts[2 * i] = r.points[i].x;
                pts[2 * i + 1] = r.points[i].y;
            }
            return nb::make_tuple(to_numpy(std::move(pts), 2),
                                  to_numpy(std::move(r.triangles), 3),
                                  to_numpy(std::move(r.chain_offsets), 0),
                                  to_numpy(std::move(r.chain_nodes), 0),
                                  to_numpy(std::move(r.steiner_segment), 0),
                                  to_numpy(std::move(r.constrained), 0));
        },
        nb::arg("points"), nb::arg("segments"), nb::arg("max_steiner") = -1,
        nb::arg("verify") = false, nb::arg("budget") = -1, nb::arg("segment_budget"),
        "Conforming Delaunay triangulation: (points, triangles, chain_offsets, chain_nodes, "
        "steiner_segment, constrained).");
}
