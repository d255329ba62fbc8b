// Bindings of the compact profile's coders (entropy.hpp).  Bytes in and out
// as Python bytes; arrays as numpy.  Corrupt payloads raise ValueError.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <string>

#include "bind_util.hpp"
#include "entropy.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

template <class T>
using In1 = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;
template <class T>
using In2 = nb::ndarray<const T, nb::ndim<2>, nb::c_contig, nb::device::cpu>;

nb::bytes as_bytes(const std::vector<u8>& v) {
    return nb::bytes(reinterpret_cast<const char*>(v.data()), v.size());
}

const u8* bytes_data(const nb::bytes& b) { return reinterpret_cast<const u8*>(b.c_str()); }

void need(bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(what);
}

// Edges must be sorted (from, to) pairs with from < to < n.
void check_edges(const In2<i32>& edges, std::size_t n, const char* what) {
    const i32* e = edges.data();
    for (std::size_t i = 0; i < edges.shape(0); ++i) {
        const bool ok = e[2 * i] >= 0 && e[2 * i] < e[2 * i + 1] && std::size_t(e[2 * i + 1]) < n &&
                        (i == 0 || e[2 * i - 2] < e[2 * i] ||
                         (e[2 * i - 2] == e[2 * i] && e[2 * i - 1] < e[2 * i + 1]));
        if (!ok) throw std::invalid_argument(std::string(what) + ": edges must be sorted (from, to) "
                                             "pairs, from < to < n");
    }
}

}  // namespace

void bind_entropy(nb::module_& m) {
    m.def("encode_nodes", [](In2<std::int64_t> xy, In1<u8> steiner, int minor) {
        need(xy.shape(1) == 2 && steiner.shape(0) == xy.shape(0), "encode_nodes: shape mismatch");
        std::vector<u8> out;
        {
            nb::gil_scoped_release r;
            out = encode_nodes(xy.data(), steiner.data(), xy.shape(0), minor);
        }
        return as_bytes(out);
    }, nb::arg("xy"), nb::arg("steiner"), nb::arg("minor") = kNodeModeMinor);
    m.def("decode_nodes", [](nb::bytes data, std::size_t n, int minor) {
        std::vector<std::int64_t> xy(2 * n);
        std::vector<u8> steiner(n);
        {
            nb::gil_scoped_release r;
            decode_nodes(bytes_data(data), data.size(), n, minor, xy.data(), steiner.data());
        }
        return nb::make_tuple(to_numpy(std::move(xy), 2), to_numpy(std::move(steiner)));
    }, nb::arg("data"), nb::arg("n"), nb::arg("minor") = kNodeModeMinor);
    m.def("encode_edge_bits", [](In2<i32> edges, In1<u8> bits, In1<u8> steiner, In1<u8> known) {
        need(edges.shape(1) == 2 && bits.shape(0) == edges.shape(0) &&
                 known.shape(0) == edges.shape(0), "encode_edge_bits: shape mismatch");
        const std::size_t n = steiner.shape(0);
        check_edges(edges, n, "encode_edge_bits");
        std::vector<u8> out;
        {
            nb::gil_scoped_release r;
            out = encode_edge_bits(edges.data(), bits.data(), edges.shape(0), steiner.data(), n,
                                   known.data());
        }
        return as_bytes(out);
    });
    m.def("decode_edge_bits", [](nb::bytes data, In2<i32> edges, In1<u8> steiner, In1<u8> known) {
        need(edges.shape(1) == 2 && known.shape(0) == edges.shape(0),
             "decode_edge_bits: edges must be (E, 2), one known flag each");
        const std::size_t n = steiner.shape(0);
        check_edges(edges, n, "decode_edge_bits");
        std::vector<u8> bits;
        {
            nb::gil_scoped_release r;
            bits = decode_edge_bits(bytes_data(data), data.size(), edges.data(), edges.shape(0),
                                    steiner.data(), n, known.data());
        }
        return to_numpy(std::move(bits));
    });
    m.def("encode_constraints", [](In2<i32> cons, In2<i32> edges, std::size_t n) {
        need(cons.shape(1) == 2 && edges.shape(1) == 2, "encode_constraints: shape mismatch");
        check_edges(edges, n, "encode_constraints");
        std::vector<u8> out;
        {
            nb::gil_scoped_release r;
            out = encode_constraints(cons.data(), cons.shape(0), edges.data(), edges.shape(0), n);
        }
        return as_bytes(out);
    });
    m.def("decode_constraints", [](nb::bytes data, std::size_t n_cons, In2<i32> edges,
                                   std::size_t n) {
        need(edges.shape(1) == 2, "decode_constraints: edges must be (E, 2)");
        check_edges(edges, n, "decode_constraints");
        std::vector<i32> out;
        {
            nb::gil_scoped_release r;
            out = decode_constraints(bytes_data(data), data.size(), n_cons, edges.data(),
                                     edges.shape(0), n);
        }
        return to_numpy(std::move(out), 2);
    });
    m.def("encode_regions", [](In1<std::int64_t> feature) {
        return as_bytes(encode_regions(feature.data(), feature.shape(0)));
    });
    m.def("decode_regions", [](nb::bytes data, std::size_t n) {
        return to_numpy(decode_regions(bytes_data(data), data.size(), n));
    });
}
