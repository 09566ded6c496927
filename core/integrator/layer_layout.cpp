#include "core/integrator/layer_layout.h"

#include <bit>
#include <stdexcept>

namespace umbra {

LayerLayout::LayerLayout(int num_casters, int max_order) : num_casters_(num_casters) {
    if (num_casters < 0 || num_casters > kMaxCasters)
        throw std::invalid_argument("at most " + std::to_string(kMaxCasters) +
                                    " casters are supported");
    const int k = max_order <= 0 ? num_casters : std::min(max_order, num_casters);
    if (num_casters > kMaxDenseCasters && (max_order <= 0 || max_order > 3))
        throw std::invalid_argument("more than " + std::to_string(kMaxDenseCasters) +
                                    " casters need max_order of at most 3");
    const uint32_t n = 1u << num_casters;
    index_.assign(n, -1);
    masks_.assign(1, 0);
    index_[0] = 0;
    for (uint32_t m = 1; m < n; ++m)
        if (std::popcount(m) <= k) {
            index_[m] = int(masks_.size());
            masks_.push_back(m);
        }
}

} // namespace umbra
