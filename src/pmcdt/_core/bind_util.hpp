// Shared helpers of the binding files: vectors handed to numpy without a copy.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <cstdint>
#include <vector>

#include "predicates.hpp"

namespace pmcdt {

// (N, 2) int32 rows in, as points or index pairs.
using PairsIn = nanobind::ndarray<const std::int32_t, nanobind::shape<-1, 2>, nanobind::c_contig,
                                  nanobind::device::cpu>;

inline std::vector<Pt> to_points(const PairsIn& a) {
    std::vector<Pt> P(a.shape(0));
    const std::int32_t* d = a.data();
    for (std::size_t i = 0; i < P.size(); ++i) P[i] = {d[2 * i], d[2 * i + 1]};
    return P;
}

// The index pairs flattened.
inline std::vector<std::int32_t> to_pairs(const PairsIn& a) {
    return std::vector<std::int32_t>(a.data(), a.data() + 2 * a.shape(0));
}

// Moves a flat vector into a (rows, cols) numpy array (cols = 0: 1-D) that owns it.
template <class T>
nanobind::ndarray<nanobind::numpy, T> to_numpy(std::vector<T>&& v, std::size_t cols = 0) {
    auto* owned = new std::vector<T>(std::move(v));
    nanobind::capsule owner(owned, [](void* p) noexcept { delete static_cast<std::vector<T>*>(p); });
    if (cols == 0) {
        const std::size_t shape[1] = {owned->size()};
        return nanobind::ndarray<nanobind::numpy, T>(owned->data(), 1, shape, owner);
    }
    const std::size_t shape[2] = {owned->size() / cols, cols};
    return nanobind::ndarray<nanobind::numpy, T>(owned->data(), 2, shape, owner);
}

}  // namespace pmcdt
