#include "core/media/empty_space.h"

#include <algorithm>

namespace umbra {

void chessboard_distance(const float* majorant, const int n[3], uint8_t* d) {
    const size_t nx = size_t(n[0]), ny = size_t(n[1]), nz = size_t(n[2]);
    for (size_t i = 0; i < nx * ny * nz; ++i) d[i] = majorant[i] > 0 ? 0 : uint8_t(kMaxEmptyReach);
    // One pass: each cell takes 1 + the least distance among its 13 neighbours that come before
    // it in the pass's order (dir = +1: lower z, or same z and lower y, or same row and lower x).
    auto pass = [&](int dir) {
        const int64_t sx = 1, sy = int64_t(nx), sz = int64_t(nx * ny);
        for (size_t k = 0; k < nz; ++k)
            for (size_t j = 0; j < ny; ++j)
                for (size_t l = 0; l < nx; ++l) {
                    const int64_t x = dir > 0 ? int64_t(l) : int64_t(nx - 1 - l);
                    const int64_t y = dir > 0 ? int64_t(j) : int64_t(ny - 1 - j);
                    const int64_t z = dir > 0 ? int64_t(k) : int64_t(nz - 1 - k);
                    const int64_t i = z * sz + y * sy + x * sx;
                    int best = d[size_t(i)];
                    if (best == 0) continue;
                    auto take = [&](int64_t ox, int64_t oy, int64_t oz) {
                        const int64_t a = x + ox, b = y + oy, c = z + oz;
                        if (a < 0 || b < 0 || c < 0 || a >= int64_t(nx) || b >= int64_t(ny) ||
                            c >= int64_t(nz))
                            return;
                        best = std::min(best, d[size_t(c * sz + b * sy + a * sx)] + 1);
                    };
                    const int64_t s = -dir;
                    for (int64_t oy = -1; oy <= 1; ++oy)
                        for (int64_t ox = -1; ox <= 1; ++ox) take(ox, oy, s);
                    for (int64_t ox = -1; ox <= 1; ++ox) take(ox, s, 0);
                    take(s, 0, 0);
                    d[size_t(i)] = uint8_t(std::min(best, kMaxEmptyReach));
                }
    };
    pass(+1);
    pass(-1);
}

} // namespace umbra
