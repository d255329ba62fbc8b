// Adaptive binary range coder and the integer binarisation built on it.
//
// The coder is the classic carry-less-on-decode design (as in LZMA): a 32-bit
// range, a 64-bit low with a pending-byte cache for carries on encode.
// docs/format.md specifies it bit for bit, because every decoder (Python, the
// browser) must reproduce it.
//
// Probabilities are 16-bit and adapt by counting: after n observations a model
// moves by 2/(2n + 3) of the way to the observed bit (a Krichevsky-Trofimov
// like estimate while the model is young), then by 1/64 for good.  Maps are
// small next to the number of contexts, so how fast a fresh model learns
// matters: counting saved 2-6% on the real maps over a fixed 1/32 rate.
//
// Why by hand: the probability model, context selection and byte layout are
// part of our stream format; general-purpose compressors (zlib, brotli) cannot
// use contexts that the decoder derives from the triangulation it has rebuilt.
#pragma once

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <vector>

namespace pmcdt {

constexpr int kProbBits = 16;
constexpr std::uint32_t kProbOne = 1u << kProbBits;
constexpr std::uint32_t kMaxDivisor = 128;  // the final rate: 2/128 = 1/64
constexpr std::uint32_t kTop = 1u << 24;

// P(bit = 0) in units of 2^-16 (never 0 nor 2^16), and how many bits it has seen.
struct BitModel {
    std::uint16_t p = kProbOne / 2;
    std::uint8_t n = 0;

    void update(int bit) {
        const std::uint32_t d = std::min<std::uint32_t>(2u * n + 3u, kMaxDivisor);
        if (bit == 0)
            p = std::uint16_t(p + 2u * (kProbOne - p) / d);
        else
            p = std::uint16_t(p - 2u * p / d);
        if (n < 63) ++n;
    }
};

class RangeEncoder {
   public:
    void encode(BitModel& m, int bit) {
        const std::uint32_t bound = (range_ >> kProbBits) * m.p;
        if (bit == 0) {
            range_ = bound;
        } else {
            low_ += bound;
            range_ -= bound;
        }
        m.update(bit);
        while (range_ < kTop) {
            range_ <<= 8;
            shift_low();
        }
    }

    // n <= 16 bits of v at equal probability in one step (LZMA's direct bits, all at once):
    // the range is split into 2^n equal parts and part v is taken.
    void encode_direct(std::uint32_t v, int n) {
        range_ >>= n;
        low_ += std::uint64_t(v) * range_;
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
            bit = 0;
        } else {
            code_ -= bound;
            range_ -= bound;
            bit = 1;
        }
        m.update(bit);
        while (range_ < kTop) {
            range_ <<= 8;
            code_ = (code_ << 8) | next_byte();
        }
        return bit;
    }

    // The n <= 16 bits encode_direct wrote; a part beyond 2^n (only a corrupt payload has one)
    // is rejected.
    std::uint32_t decode_direct(int n) {
        range_ >>= n;
        const std::uint32_t v = code_ / range_;
        if (v >> n) throw std::invalid_argument("corrupt direct bits");
        code_ -= v * range_;
        while (range_ < kTop) {
            range_ <<= 8;
            code_ = (code_ << 8) | next_byte();
        }
        return v;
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
// The prefix (the size class) is what contexts predict; the suffix bits have
// nearly the same skew whatever the context, so coders that use many prefix
// contexts share one suffix table between them (it learns faster).
struct PrefixModel {
    BitModel bit[33];
};
struct SuffixModel {
    BitModel bit[33][32];
};
struct UIntModel {
    PrefixModel prefix;
    SuffixModel suffix;
};

template <class Coder>
inline void encode_uint(Coder& rc, PrefixModel& pm, SuffixModel& sm, std::uint64_t v) {
    const std::uint64_t w = v + 1;
    int k = 63 - __builtin_clzll(w);
    for (int i = 0; i < k; ++i) rc.encode(pm.bit[i], 1);
    rc.encode(pm.bit[k], 0);
    for (int j = 0; j < k; ++j) rc.encode(sm.bit[k][j], int((w >> (k - 1 - j)) & 1));
}
template <class Coder>
inline void encode_uint(Coder& rc, UIntModel& m, std::uint64_t v) {
    encode_uint(rc, m.prefix, m.suffix, v);
}

inline std::uint64_t decode_uint(RangeDecoder& rc, PrefixModel& pm, SuffixModel& sm) {
    int k = 0;
    while (rc.decode(pm.bit[k]) == 1) {
        if (++k > 32) throw std::invalid_argument("corrupt integer prefix");
    }
    std::uint64_t w = 1;
    for (int j = 0; j < k; ++j) w = (w << 1) | std::uint64_t(rc.decode(sm.bit[k][j]));
    return w - 1;
}
inline std::uint64_t decode_uint(RangeDecoder& rc, UIntModel& m) {
    return decode_uint(rc, m.prefix, m.suffix);
}

// Signed integers: a zero flag, a sign bit, then |v| - 1 as an unsigned.  The
// flags and the size class may use different contexts (see NodeModels).
struct SignModel {
    BitModel zero, sign;
};

template <class Coder>
inline void encode_sint(Coder& rc, SignModel& s, PrefixModel& pm, SuffixModel& sm,
                        std::int64_t v) {
    rc.encode(s.zero, v != 0);
    if (v == 0) return;
    rc.encode(s.sign, v < 0);
    encode_uint(rc, pm, sm, std::uint64_t(v < 0 ? -v : v) - 1);
}

inline std::int64_t decode_sint(RangeDecoder& rc, SignModel& s, PrefixModel& pm,
                                SuffixModel& sm) {
    if (rc.decode(s.zero) == 0) return 0;
    const int neg = rc.decode(s.sign);
    const std::int64_t mag = std::int64_t(decode_uint(rc, pm, sm)) + 1;
    return neg ? -mag : mag;
}

// Signed integers by size class (the NODE coding of version 2.4): c = bitlength(|v|), 0 to 30,
// by a 5-level binary tree of bit models (tree[1..31]: one decision per level, node 1 the root,
// the bits of c from the most significant), then for c >= 1 the sign, for c >= 2 the bit below
// the leading one with model top[c], and the c - 2 bits below it as direct bits (the high
// c - 2 - 16 first when there are more than 16).  About 7 decisions where Elias-gamma takes
// 2c + 1: the low bits of a coordinate delta are close to random, modelling them gained
// nothing but time.
struct ClassTree {
    BitModel node[32];
};
constexpr int kClassLimit = 30;

template <class Coder>
inline void encode_direct_bits(Coder& rc, std::uint64_t v, int n) {
    if (n > 16) {
        rc.encode_direct(std::uint32_t(v >> 16), n - 16);
        n = 16;
    }
    if (n > 0) rc.encode_direct(std::uint32_t(v & ((1u << n) - 1)), n);
}
inline std::uint64_t decode_direct_bits(RangeDecoder& rc, int n) {
    std::uint64_t v = 0;
    if (n > 16) {
        v = std::uint64_t(rc.decode_direct(n - 16)) << 16;
        n = 16;
    }
    return n > 0 ? v | rc.decode_direct(n) : v;
}

template <class Coder>
inline void encode_class_sint(Coder& rc, BitModel& sign, ClassTree& t, BitModel* top,
                              std::int64_t v) {
    const std::uint64_t a = std::uint64_t(v < 0 ? -v : v);
    const int c = a == 0 ? 0 : 64 - __builtin_clzll(a);
    if (c > kClassLimit) throw std::invalid_argument("class-coded integer beyond 2^30");
    for (int level = 4, node = 1; level >= 0; --level) {
        const int b = (c >> level) & 1;
        rc.encode(t.node[node], b);
        node = 2 * node + b;
    }
    if (c == 0) return;
    rc.encode(sign, v < 0);
    if (c == 1) return;
    rc.encode(top[c], int((a >> (c - 2)) & 1));
    encode_direct_bits(rc, a & ((std::uint64_t(1) << (c - 2)) - 1), c - 2);
}

inline std::int64_t decode_class_sint(RangeDecoder& rc, BitModel& sign, ClassTree& t,
                                      BitModel* top) {
    int node = 1;
    for (int level = 0; level < 5; ++level) node = 2 * node + rc.decode(t.node[node]);
    const int c = node - 32;
    if (c == 0) return 0;
    if (c > kClassLimit) throw std::invalid_argument("corrupt integer class 31");
    const int neg = rc.decode(sign);
    std::int64_t a = 1;
    if (c >= 2) {
        a = (std::int64_t(2 + rc.decode(top[c])) << (c - 2)) |
            std::int64_t(decode_direct_bits(rc, c - 2));
    }
    return neg ? -a : a;
}

}  // namespace pmcdt
