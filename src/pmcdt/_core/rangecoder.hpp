// Adaptive binary range coder and the integer binarisation built on it.
//
// The coder is the classic carry-less-on-decode design (as in LZMA): a 32-bit
// range, a 64-bit low with a pending-byte cache for carries on encode, 12-bit
// probabilities that adapt by a shift of 5.  docs/format.md specifies it bit
// for bit, because every decoder (Python, the browser) must reproduce it.
//
// Why by hand: the probability model, context selection and byte layout are
// part of our stream format; general-purpose compressors (zlib, brotli) cannot
// use contexts that the decoder derives from the triangulation it has rebuilt.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <vector>

namespace pmcdt {

constexpr int kProbBits = 12;
constexpr std::uint16_t kProbInit = 1 << (kProbBits - 1);  // P(bit = 0) = 1/2
constexpr int kAdaptShift = 5;
constexpr std::uint32_t kTop = 1u << 24;

// P(bit = 0) in units of 2^-12.
struct BitModel {
    std::uint16_t p = kProbInit;
};

class RangeEncoder {
   public:
    void encode(BitModel& m, int bit) {
        const std::uint32_t bound = (range_ >> kProbBits) * m.p;
        if (bit == 0) {
            range_ = bound;
            m.p += ((1u << kProbBits) - m.p) >> kAdaptShift;
        } else {
            low_ += bound;
            range_ -= bound;
            m.p -= m.p >> kAdaptShift;
        }
        while (range_ < kTop) {
            range_ <<= 8;
            shift_low();
        }
    }

    std::vector<std::uint8_t> finish() {
        for (int i = 0; i < 5; ++i) shift_low();
        return std::move(out_);
    }

   private:
    // Emits the top byte of low, holding back 0xFF bytes until it is known
    // whether a carry will ripple through them.
    void shift_low() {
        if (std::uint32_t(low_) < 0xFF000000u || (low_ >> 32) != 0) {
            const std::uint8_t carry = std::uint8_t(low_ >> 32);
            std::uint8_t byte = cache_;
            do {
                out_.push_back(std::uint8_t(byte + carry));
                byte = 0xFF;
            } while (--pending_ != 0);
            cache_ = std::uint8_t(low_ >> 24);
        }
        ++pending_;
        low_ = (low_ & 0x00FFFFFFu) << 8;
    }

    std::uint64_t low_ = 0;
    std::uint32_t range_ = 0xFFFFFFFFu;
    std::uint8_t cache_ = 0;
    std::uint64_t pending_ = 1;
    std::vector<std::uint8_t> out_;
};

class RangeDecoder {
   public:
    RangeDecoder(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {
        if (size < 5 || data[0] != 0)
            throw std::invalid_argument("entropy-coded payload is too short or has a bad first byte");
        for (int i = 0; i < 5; ++i) code_ = (code_ << 8) | next_byte();
    }

    int decode(BitModel& m) {
        const std::uint32_t bound = (range_ >> kProbBits) * m.p;
        int bit;
        if (code_ < bound) {
            range_ = bound;
            m.p += ((1u << kProbBits) - m.p) >> kAdaptShift;
            bit = 0;
        } else {
            code_ -= bound;
            range_ -= bound;
            m.p -= m.p >> kAdaptShift;
            bit = 1;
        }
        while (range_ < kTop) {
            range_ <<= 8;
            code_ = (code_ << 8) | next_byte();
        }
        return bit;
    }

    // Bytes read beyond the payload (an encoder never needs more than its flush).
    bool overran() const { return pos_ > size_; }

   private:
    std::uint32_t next_byte() {
        const std::uint32_t b = pos_ < size_ ? data_[pos_] : 0;
        ++pos_;
        return b;
    }

    const std::uint8_t* data_;
    std::size_t size_, pos_ = 0;
    std::uint32_t code_ = 0, range_ = 0xFFFFFFFFu;
};

// Adaptive Elias-gamma binarisation of unsigned integers (v >= 0, v < 2^32 - 1):
// with w = v + 1 and k = floor(log2 w), k is sent in unary (k ones, then a
// zero; prefix bit i uses model prefix[i]), then the k bits of w below its
// leading one, most significant first, bit j of them using model suffix[k][j].
struct UIntModel {
    BitModel prefix[33];
    BitModel suffix[33][32];
};

template <class Coder>
inline void encode_uint(Coder& rc, UIntModel& m, std::uint64_t v) {
    const std::uint64_t w = v + 1;
    int k = 63 - __builtin_clzll(w);
    for (int i = 0; i < k; ++i) rc.encode(m.prefix[i], 1);
    rc.encode(m.prefix[k], 0);
    for (int j = 0; j < k; ++j) rc.encode(m.suffix[k][j], int((w >> (k - 1 - j)) & 1));
}

inline std::uint64_t decode_uint(RangeDecoder& rc, UIntModel& m) {
    int k = 0;
    while (rc.decode(m.prefix[k]) == 1) {
        if (++k > 32) throw std::invalid_argument("corrupt integer prefix");
    }
    std::uint64_t w = 1;
    for (int j = 0; j < k; ++j) w = (w << 1) | std::uint64_t(rc.decode(m.suffix[k][j]));
    return w - 1;
}

// Signed integers: a zero flag, a sign bit, then |v| - 1 as an unsigned.
struct SIntModel {
    BitModel zero, sign;
    UIntModel mag;
};

template <class Coder>
inline void encode_sint(Coder& rc, SIntModel& m, std::int64_t v) {
    rc.encode(m.zero, v != 0);
    if (v == 0) return;
    rc.encode(m.sign, v < 0);
    encode_uint(rc, m.mag, std::uint64_t(v < 0 ? -v : v) - 1);
}

inline std::int64_t decode_sint(RangeDecoder& rc, SIntModel& m) {
    if (rc.decode(m.zero) == 0) return 0;
    const int neg = rc.decode(m.sign);
    const std::int64_t mag = std::int64_t(decode_uint(rc, m.mag)) + 1;
    return neg ? -mag : mag;
}

}  // namespace pmcdt
