// Python bindings of the planar-map build (nanobind).  The API with its checks
// lives in pmcdt.planarmap.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>
#include <nanobind/stl/tuple.h>

#include <stdexcept>
#include <string>
#include <vector>

#include "bind_util.hpp"
#include "planar_build.hpp"
#include "planar_wkb.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

template <class T, int D>
using In = nb::ndarray<const T, nb::ndim<D>, nb::c_contig, nb::device::cpu>;

// Directed segments of closed rings, each turned so that its feature lies on
// its left (shells counter-clockwise, holes clockwise).
std::vector<DirSeg> ring_segments(const In<std::int32_t, 2>& xy, const In<std::int64_t, 1>& off,
                                  const In<std::int32_t, 1>& feature, const In<std::uint8_t, 1>& hole) {
    const std::size_t R = feature.shape(0);
    if (off.shape(0) != R + 1 || hole.shape(0) != R || xy.shape(1) != 2)
        throw std::invalid_argument("ring arrays disagree in length");
    const std::int32_t* c = xy.data();
    const std::int64_t* o = off.data();
    const std::int64_t M = std::int64_t(xy.shape(0));
    std::vector<DirSeg> segs;
    segs.reserve(std::size_t(M));
    for (std::size_t r = 0; r < R; ++r) {
        const std::int64_t lo = o[r], hi = o[r + 1];
        if (lo < 0 || hi < lo || hi > M) throw std::invalid_argument("ring offsets out of range");
        i128 a2 = 0;
        for (std::int64_t k = lo; k + 1 < hi; ++k)
            a2 += i128(c[2 * k]) * c[2 * k + 3] - i128(c[2 * k + 2]) * c[2 * k + 1];
        const bool flip = hole.data()[r] ? a2 > 0 : a2 < 0;
        for (std::int64_t k = lo; k + 1 < hi; ++k) {
            const Pt a{c[2 * k], c[2 * k + 1]}, b{c[2 * k + 2], c[2 * k + 3]};
            segs.push_back(flip ? DirSeg{b, a, feature.data()[r]} : DirSeg{a, b, feature.data()[r]});
        }
    }
    return segs;
}

template <class T>
std::vector<T> vec(const T* p, std::size_t n) { return std::vector<T>(p, p + n); }

std::vector<std::int32_t> flat_points(const std::vector<Pt>& P) {
    std::vector<std::int32_t> v(2 * P.size());
    for (std::size_t i = 0; i < P.size(); ++i) v[2 * i] = P[i].x, v[2 * i + 1] = P[i].y;
    return v;
}

}  // namespace

// The arrangement kept on the C++ side between the features' assignment
// (which Python may settle for thin snap-rounded faces) and the dissolve.
struct ArrangementHandle {
    Arrangement A;
};

template <class T>
nb::ndarray<nb::numpy, T> copy_out(const std::vector<T>& v, std::size_t cols = 0) {
    return to_numpy(std::vector<T>(v), cols);
}

void bind_planar(nb::module_& m) {
    nb::class_<ArrangementHandle>(m, "PlanarArrangement",
                                  "The noded arrangement of polygon rings and its fine faces.")
        .def_prop_ro("snapped", [](const ArrangementHandle& h) { return h.A.N.snapped; },
                     "Whether noding needed snap rounding (else exact).")
        .def_prop_ro("noded_vertices", [](const ArrangementHandle& h) { return h.A.N.points.size(); })
        .def_prop_ro("noded_segments", [](const ArrangementHandle& h) { return h.A.N.edges.size() / 2; })
        .def("fine", [](const ArrangementHandle& h) {
            nb::dict d;
            d["area2"] = copy_out(h.A.fine_area2);
            d["perimeter"] = copy_out(h.A.fine_perimeter);
            d["cover_off"] = copy_out(h.A.cover_off);
            d["cover_feature"] = copy_out(h.A.cover_feature);
            std::vector<std::uint8_t> sus(h.A.suspect.begin(), h.A.suspect.end());
            d["suspect"] = to_numpy(std::move(sus));
            return d;
        }, "Fine faces: twice their areas, perimeters, covering features (CSR), and whether each "
           "lies next to an edge snap rounding moved.")
        .def("noded", [](const ArrangementHandle& h) {
            std::vector<std::int32_t> ids(2 * h.A.left.size());
            for (std::size_t k = 0; k < h.A.left.size(); ++k) ids[2 * k] = h.A.left[k], ids[2 * k + 1] = h.A.right[k];
            return nb::make_tuple(to_numpy(flat_points(h.A.N.points), 2), copy_out(h.A.N.edges, 2),
                                  to_numpy(std::move(ids), 2));
        }, "The noded graph: points, segments, and the fine face left and right of each.")
        .def("dissolve", [](const ArrangementHandle& h, In<std::int32_t, 1> winner) {
            const std::vector<std::int32_t> w = vec(winner.data(), winner.shape(0));
            for (const std::int32_t v : w)
                if (v < -1) throw std::invalid_argument("fine face winner below -1");
            PlanarBuild B;
            {
                nb::gil_scoped_release release;
                B = dissolve(h.A, w);
            }
            nb::dict d;
            d["dissolved"] = B.dissolved;
            d["points"] = to_numpy(flat_points(B.points), 2);
            d["segments"] = to_numpy(std::move(B.segments), 2);
            d["segment_features"] = to_numpy(std::move(B.segment_features), 2);
            d["segment_faces"] = to_numpy(std::move(B.segment_faces), 2);
            d["face_feature"] = to_numpy(std::move(B.face_feature));
            d["face_area2"] = to_numpy(std::move(B.face_area2));
            d["face_perimeter"] = to_numpy(std::move(B.face_perimeter));
            return d;
        }, nb::arg("winner"), "The map once each fine face has its feature (-1: none).");

    m.def(
        "planar_arrangement",
        [](In<std::int32_t, 2> xy, In<std::int64_t, 1> ring_off, In<std::int32_t, 1> ring_feature,
           In<std::uint8_t, 1> ring_hole, std::int32_t n_features, bool snap) {
            std::vector<DirSeg> segs = ring_segments(xy, ring_off, ring_feature, ring_hole);
            for (const DirSeg& s : segs)
                if (s.feature < 0 || s.feature >= n_features)
                    throw std::invalid_argument("ring feature index out of range");
            auto* h = new ArrangementHandle();
            try {
                nb::gil_scoped_release release;
                h->A = arrange_rings(std::move(segs), snap);
            } catch (...) {
                delete h;
                throw;
            }
            return h;
        },
        nb::arg("xy"), nb::arg("ring_offsets"), nb::arg("ring_feature"), nb::arg("ring_hole"),
        nb::arg("n_features"), nb::arg("snap") = false, nb::rv_policy::take_ownership,
        "Arrangement of closed rings (int32 grid coordinates): noding, faces, windings.");

    m.def(
        "wkb_rings",
        [](In<std::uint8_t, 1> buf, In<std::int64_t, 1> offsets, double limit) {
            if (offsets.shape(0) < 1) throw std::invalid_argument("WKB offsets must not be empty");
            WkbRings R;
            {
                nb::gil_scoped_release release;
                R = wkb_rings(buf.data(), buf.shape(0), offsets.data(), offsets.shape(0) - 1, limit);
            }
            return nb::make_tuple(to_numpy(std::move(R.xy), 2), to_numpy(std::move(R.ring_off)),
                                  to_numpy(std::move(R.ring_feature)), to_numpy(std::move(R.ring_hole)));
        },
        nb::arg("buf"), nb::arg("offsets"), nb::arg("limit"),
        "Rings of one 2D (Multi)Polygon WKB record per feature (buf[offsets[f]:offsets[f + 1]]), "
        "coordinates integers in [0, limit): (xy int32 (M, 2), ring offsets, ring feature, ring "
        "hole).");

    m.def(
        "face_rings",
        [](In<std::int32_t, 2> points, In<std::int32_t, 2> segments, In<std::int32_t, 2> face_ids,
           std::int32_t n_faces) {
            if (points.shape(1) != 2 || segments.shape(1) != 2 || face_ids.shape(0) != segments.shape(0) ||
                face_ids.shape(1) != 2)
                throw std::invalid_argument("points, segments and face ids must be (N, 2), (S, 2), (S, 2)");
            std::vector<Pt> P(points.shape(0));
            for (std::size_t i = 0; i < P.size(); ++i) P[i] = {points.data()[2 * i], points.data()[2 * i + 1]};
            std::vector<std::int32_t> S = vec(segments.data(), 2 * segments.shape(0));
            for (const std::int32_t v : S)
                if (v < 0 || std::size_t(v) >= P.size()) throw std::invalid_argument("segment index out of range");
            std::vector<std::int32_t> L = vec(face_ids.data(), 2 * face_ids.shape(0));
            FaceRings R;
            {
                nb::gil_scoped_release release;
                R = face_rings(P, S, L, n_faces);
            }
            return nb::make_tuple(to_numpy(std::move(R.ring_vertex)), to_numpy(std::move(R.ring_off)),
                                  to_numpy(std::move(R.face_off)));
        },
        nb::arg("points"), nb::arg("segments"), nb::arg("face_ids"), nb::arg("n_faces"),
        "Rings of each face (shell first, then holes) by a half-edge walk: (ring vertices, ring "
        "offsets, face offsets).");
}
