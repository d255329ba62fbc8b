// Compressed rows: items bucketed by a key with a stable counting sort (count,
// prefix sum, fill), the one bucketing used across the core.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pmcdt {

// Bucket offsets: `emit(add)` calls add(bucket) once per item; bucket b then owns
// positions [start[b], start[b + 1]).
template <class I, class Emit>
std::vector<I> bucket_offsets(std::size_t n_buckets, Emit&& emit) {
    std::vector<I> start(n_buckets + 1, 0);
    emit([&](std::size_t b) { ++start[b + 1]; });
    for (std::size_t b = 0; b < n_buckets; ++b) start[b + 1] += start[b];
    return start;
}

// Items by bucket.  `emit(add)` calls add(bucket, item) for every entry, the same
// sequence each of the two times it is called; within a bucket items keep that order.
template <class T>
struct Csr {
    std::vector<std::int32_t> start;
    std::vector<T> items;

    Csr() = default;
    template <class Emit>
    Csr(std::size_t n_buckets, Emit&& emit) {
        start = bucket_offsets<std::int32_t>(
            n_buckets, [&](auto&& count) { emit([&](std::size_t b, const T&) { count(b); }); });
        items.resize(std::size_t(start.back()));
        std::vector<std::int32_t> fill(start.begin(), start.end() - 1);
        emit([&](std::size_t b, const T& x) { items[std::size_t(fill[b]++)] = x; });
    }
    std::int32_t begin(std::size_t b) const { return start[b]; }
    std::int32_t end(std::size_t b) const { return start[b + 1]; }
};

}  // namespace pmcdt
