// Context-coded signed integers for the refinement sections of progressive
// streams (docs/format.md, section 10.1): a stateful encoder and decoder that
// take whole batches of (context, value) at a time, so that Python computes the
// contexts of a batch from the geometry it has rebuilt (numpy), then codes the
// batch in one call.  Each context owns a zero flag, a sign flag and an
// Elias-gamma prefix (rangecoder.hpp); every context shares one suffix table.
#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include "bind_util.hpp"
#include "rangecoder.hpp"

namespace nb = nanobind;
using namespace pmcdt;

namespace {

template <class T>
using In1 = nb::ndarray<const T, nb::ndim<1>, nb::c_contig, nb::device::cpu>;

// Values the binarisation holds: |v| - 1 < 2^32 - 1.
constexpr std::int64_t kMaxMagnitude = (std::int64_t(1) << 32) - 1;

struct Models {
    explicit Models(std::size_t n) : sign(n), prefix(n), suffix(std::make_unique<SuffixModel>()) {
        if (n == 0 || n > 4096) throw std::invalid_argument("symbol coder: 1 to 4096 contexts");
    }
    std::vector<SignModel> sign;
    std::vector<PrefixModel> prefix;
    std::unique_ptr<SuffixModel> suffix;
};

void check_contexts(const In1<std::int32_t>& ctx, std::size_t n) {
    const std::int32_t* c = ctx.data();
    for (std::size_t i = 0; i < ctx.shape(0); ++i)
        if (c[i] < 0 || std::size_t(c[i]) >= n)
            throw std::invalid_argument("symbol coder: context " + std::to_string(c[i]) +
                                        " outside [0, " + std::to_string(n) + ")");
}

class SymbolEncoder {
   public:
    explicit SymbolEncoder(std::size_t n) : m_(n) {}

    void put(In1<std::int32_t> ctx, In1<std::int64_t> values) {
        if (ctx.shape(0) != values.shape(0))
            throw std::invalid_argument("symbol coder: one context per value");
        check_contexts(ctx, m_.sign.size());
        const std::int32_t* c = ctx.data();
        const std::int64_t* v = values.data();
        for (std::size_t i = 0; i < ctx.shape(0); ++i) {
            if (v[i] > kMaxMagnitude || v[i] < -kMaxMagnitude)
                throw std::invalid_argument("symbol coder: value " + std::to_string(v[i]) +
                                            " out of range");
            encode_sint(rc_, m_.sign[c[i]], m_.prefix[c[i]], *m_.suffix, v[i]);
        }
    }

    nb::bytes finish() {
        const std::vector<std::uint8_t> out = rc_.finish();
        return nb::bytes(reinterpret_cast<const char*>(out.data()), out.size());
    }

   private:
    Models m_;
    RangeEncoder rc_;
};

class SymbolDecoder {
   public:
    SymbolDecoder(nb::bytes data, std::size_t n)
        : data_(data.c_str(), data.size()),
          m_(n),
          rc_(reinterpret_cast<const std::uint8_t*>(data_.data()), data_.size()) {}

    nb::ndarray<nb::numpy, std::int64_t> get(In1<std::int32_t> ctx) {
        check_contexts(ctx, m_.sign.size());
        std::vector<std::int64_t> out(ctx.shape(0));
        const std::int32_t* c = ctx.data();
        for (std::size_t i = 0; i < out.size(); ++i) {
            out[i] = decode_sint(rc_, m_.sign[c[i]], m_.prefix[c[i]], *m_.suffix);
            if (rc_.overran()) throw std::invalid_argument("payload read past its end");
        }
        return to_numpy(std::move(out));
    }

   private:
    std::string data_;  // owns the bytes the decoder reads
    Models m_;
    RangeDecoder rc_;
};

}  // namespace

void bind_symbols(nb::module_& m) {
    nb::class_<SymbolEncoder>(m, "SymbolEncoder", "Range coder of context-coded signed integers.")
        .def(nb::init<std::size_t>(), nb::arg("n_contexts"))
        .def("put", &SymbolEncoder::put, nb::arg("contexts"), nb::arg("values"))
        .def("finish", &SymbolEncoder::finish);
    nb::class_<SymbolDecoder>(m, "SymbolDecoder", "Decoder of SymbolEncoder payloads.")
        .def(nb::init<nb::bytes, std::size_t>(), nb::arg("data"), nb::arg("n_contexts"))
        .def("get", &SymbolDecoder::get, nb::arg("contexts"));
}
