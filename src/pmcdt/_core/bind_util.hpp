// Shared helpers of the binding files: vectors handed to numpy without a copy.
#pragma once

#include <nanobind/nanobind.h>
#include <nanobind/ndarray.h>

#include <vector>

namespace pmcdt {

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
