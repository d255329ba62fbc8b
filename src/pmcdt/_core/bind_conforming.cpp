// Python bindings of the conforming triangulation (nanobind): arrays in,
// arrays out.  The validated API is pmcdt.conforming.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <vector>

#include "conforming.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

using PointsIn = nb::ndarray<const std::int32_t, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using SegmentsIn = nb::ndarray<const std::int32_t, nb::shape<-1, 2>, nb::c_contig, nb::device::cpu>;
using TrianglesIn = nb::ndarray<const std::int32_t, nb::shape<-1, 3>, nb::c_contig, nb::device::cpu>;
using IndexIn = nb::ndarray<const std::int32_t, nb::shape<-1>, nb::c_contig, nb::device::cpu>;

template <class A>
std::vector<i32> flat(const A& a) {
    std::size_t n = 1;
    for (std::size_t d = 0; d < a.ndim(); ++d) n *= a.shape(d);
    return std::vector<i32>(a.data(), a.data() + n);
}

template <class T>
nb::ndarray<nb::numpy, T> owned_array(std::vector<T>&& v, std::size_t rows, std::size_t cols) {
    auto* owned = new std::vector<T>(std::move(v));
    nb::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    if (cols == 0) {
        const std::size_t shape[1] = {rows};
        return nb::ndarray<nb::numpy, T>(owned->data(), 1, shape, owner);
    }
    const std::size_t shape[2] = {rows, cols};
    return nb::ndarray<nb::numpy, T>(owned->data(), 2, shape, owner);
}

std::vector<Pt> points_of(const PointsIn& a) {
    std::vector<Pt> P(a.shape(0));
    const std::int32_t* d = a.data();
    for (std::size_t i = 0; i < P.size(); ++i) P[i] = {d[2 * i], d[2 * i + 1]};
    return P;
}

}  // namespace

void bind_conforming(nb::module_& m) {
    m.def(
        "verify_conforming",
        [](PointsIn points, TrianglesIn triangles, IndexIn chain_offsets, IndexIn chain_nodes,
           IndexIn steiner_segment, IndexIn constrained, SegmentsIn segments) {
            ConformingResult r;
            r.points = points_of(points);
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
            const std::vector<Pt> P = points_of(points);
            const std::vector<i32> seg(segments.data(), segments.data() + 2 * segments.shape(0));
            nb::gil_scoped_release release;
            validate_pslg(P, seg);
        },
        nb::arg("points"), nb::arg("segments"),
        "Raises ValueError naming the offending segments when the graph is not a valid PSLG.");

    m.def(
        "conforming",
        [](PointsIn points, SegmentsIn segments, std::int64_t max_steiner, bool remove_pass,
           bool verify, bool project, std::int64_t budget, double small_angle,
           nb::ndarray<const std::int64_t, nb::ndim<1>, nb::c_contig, nb::device::cpu>
               segment_budget) {
            const std::vector<Pt> P = points_of(points);
            const std::vector<i32> seg(segments.data(), segments.data() + 2 * segments.shape(0));
            if (segment_budget.shape(0) != 0 && segment_budget.shape(0) != segments.shape(0))
                throw std::invalid_argument("conforming: segment_budget needs one entry per segment");
            ConformingResult r;
            {
                nb::gil_scoped_release release;
                ConformingOptions opt;
                opt.max_steiner = max_steiner;
                opt.remove_pass = remove_pass;
                opt.verify = verify;
                opt.project = project;
                opt.budget = budget;
                opt.segment_budget.assign(segment_budget.data(),
                                          segment_budget.data() + segment_budget.shape(0));
                opt.small_angle = small_angle;
                r = conforming_mesh(P, seg, opt);
            }
            const std::size_t n = r.points.size();
            std::vector<std::int64_t> pts(2 * n);
            for (std::size_t i = 0; i < n; ++i) {
                pts[2 * i] = r.points[i].x;
                pts[2 * i + 1] = r.points[i].y;
            }
            const std::size_t nt = r.triangles.size() / 3, no = r.chain_offsets.size(),
                              nc = r.chain_nodes.size(), ns = r.steiner_segment.size(),
                              nk = r.constrained.size();
            return nb::make_tuple(owned_array(std::move(pts), n, 2),
                                  owned_array(std::move(r.triangles), nt, 3),
                                  owned_array(std::move(r.chain_offsets), no, 0),
                                  owned_array(std::move(r.chain_nodes), nc, 0),
                                  owned_array(std::move(r.steiner_segment), ns, 0),
                                  owned_array(std::move(r.constrained), nk, 0), r.inserted);
        },
        nb::arg("points"), nb::arg("segments"), nb::arg("max_steiner") = -1,
        nb::arg("remove_pass") = true, nb::arg("verify") = false, nb::arg("project") = true,
        nb::arg("budget") = -1, nb::arg("small_angle") = 0.017453292519943295,
        nb::arg("segment_budget"),
        "Conforming Delaunay triangulation: (points, triangles, chain_offsets, chain_nodes, "
        "steiner_segment, constrained, inserted).");
}
