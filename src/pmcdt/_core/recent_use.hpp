// Features by last use, for the move-to-front ranks of the region coder (entropy.cpp): a
// Fenwick tree over use times gives a feature's rank (how many features were used after
// it) and the feature of a rank in O(log n) each, where a list took O(rank), quadratic on
// maps with a million features.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace pmcdt {

class RecentUse {
public:
    // Room for `uses` uses in all of features 0 .. max_feature.
    RecentUse(std::size_t uses, std::size_t max_feature)
        : tree_(uses + 1, 0), feature_at_(uses + 1, -1), slot_of_(max_feature + 1, 0) {
        top_ = 1;
        while (top_ * 2 <= uses) top_ *= 2;
    }

    std::size_t size() const { return size_; }

    // Feature f used now (it must not be in the list).
    void push(std::int64_t f) {
        const std::size_t s = ++now_;
        feature_at_[s] = f;
        slot_of_[std::size_t(f)] = s;
        add(s, 1);
        ++size_;
    }

    // How many features were used after f (which is in the list), and f taken out.
    std::size_t take(std::int64_t f) {
        const std::size_t s = slot_of_[std::size_t(f)];
        const std::size_t rank = size_ - prefix(s);
        add(s, -1);
        --size_;
        return rank;
    }

    // The feature used `rank` features before the last (rank < size()), taken out.
    std::int64_t take_rank(std::size_t rank) {
        std::size_t k = size_ - rank, s = 0;  // the k-th present slot in time order
        for (std::size_t step = top_; step; step /= 2)
            if (s + step < tree_.size() && std::size_t(tree_[s + step]) < k) {
                s += step;
                k -= std::size_t(tree_[s]);
            }
        ++s;
        add(s, -1);
        --size_;
        return feature_at_[s];
    }

private:
    void add(std::size_t s, std::int32_t d) {
        for (; s < tree_.size(); s += s & (~s + 1)) tree_[s] += d;
    }
    std::size_t prefix(std::size_t s) const {
        std::int64_t sum = 0;
        for (; s; s -= s & (~s + 1)) sum += tree_[s];
        return std::size_t(sum);
    }

    std::vector<std::int32_t> tree_;
    std::vector<std::int64_t> feature_at_;
    std::vector<std::size_t> slot_of_;
    std::size_t top_ = 1, now_ = 0, size_ = 0;
};

}  // namespace pmcdt
