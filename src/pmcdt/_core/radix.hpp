// The one radix sort of the core: stable LSD on a 64-bit key with 16-bit
// digits, skipping the digits all keys share (small or coarse keys need few
// passes).
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

namespace pmcdt {

// Sorts v by key(v[i]) (a std::uint64_t), stably.
template <class T, class Key>
void radix_sort(std::vector<T>& v, Key key) {
    if (v.size() < 512) {  // the counts would cost more than sorting
        std::stable_sort(v.begin(), v.end(), [&](const T& a, const T& b) { return key(a) < key(b); });
        return;
    }
    std::vector<T> tmp(v.size());
    std::vector<std::uint32_t> count(1 << 16);
    for (int shift = 0; shift < 64; shift += 16) {
        std::fill(count.begin(), count.end(), 0);
        for (const T& x : v) ++count[(key(x) >> shift) & 0xFFFF];
        if (count[(key(v[0]) >> shift) & 0xFFFF] == v.size()) continue;  // one digit value
        std::uint32_t sum = 0;
        for (auto& c : count) {
            const std::uint32_t n = c;
            c = sum;
            sum += n;
        }
        for (const T& x : v) tmp[count[(key(x) >> shift) & 0xFFFF]++] = x;
        v.swap(tmp);
    }
}

}  // namespace pmcdt
