// Empty-space skipping: the distance field is exact against brute force, and a majorant walk
// that skips empty cubes meets the same segments, in the same order, as one that walks every
// cell, on the dense store and on the bricks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <openvdb/openvdb.h>

#include "core/media/empty_space.h"
#include "core/media/vdb_medium.h"
#include "tests/test_support.h"
#include "tests/vdb_test_grid.h"

namespace umbra::test {
namespace {

struct Lcg {
    uint64_t state;
    float operator()() {
        state = state * 6364136223846793005ull + 1442695040888963407ull;
        return float(state >> 40) / float(1 << 24);
    }
};

TEST(EmptySpace, ChessboardDistanceMatchesBruteForce) {
    Lcg u{3};
    struct Box {
        int n[3];
        float fill;
    };
    // Sparse and dense fills, one cell, an empty box (capped), and one longer than the cap.
    const Box boxes[] = {{{7, 5, 9}, 0.02f}, {{12, 12, 12}, 0.002f}, {{6, 11, 4}, 0.3f},
                         {{1, 1, 1}, 1.0f},  {{9, 8, 7}, 0.0f},      {{150, 3, 2}, 0.004f}};
    for (const Box& b : boxes) {
        const size_t count = size_t(b.n[0]) * b.n[1] * b.n[2];
        std::vector<float> maj(count, 0.0f);
        for (float& m : maj)
            if (u() < b.fill) m = 1 + u();
        if (b.n[0] == 150) maj[0] = 1; // one far end only: distances up to 149, capped at 64
        std::vector<uint8_t> d(count, 255);
        chessboard_distance(maj.data(), b.n, d.data());
        size_t i = 0;
        for (int z = 0; z < b.n[2]; ++z)
            for (int y = 0; y < b.n[1]; ++y)
                for (int x = 0; x < b.n[0]; ++x, ++i) {
                    int want = kMaxEmptyReach;
                    size_t j = 0;
                    for (int c = 0; c < b.n[2]; ++c)
                        for (int bb = 0; bb < b.n[1]; ++bb)
                            for (int a = 0; a < b.n[0]; ++a, ++j)
                                if (maj[j] > 0)
                                    want =
                                        std::min(want, std::max({std::abs(a - x), std::abs(bb - y),
                                                                 std::abs(c - z)}));
                    ASSERT_EQ(int(d[i]), want) << "box " << b.n[0] << "x" << b.n[1] << "x" << b.n[2]
                                               << " at " << x << "," << y << "," << z;
                }
    }
}

// Every segment a walk meets, in order; one that continues the last (same bounds, a gap of a
// rounding error: at a brick's face the walk may meet a sliver of an empty cell) joins it.
struct Segments : MajorantVisitor {
    std::vector<MajorantSegment> seen;
    bool visit(const MajorantSegment& s) override {
        if (!seen.empty() && seen.back().sigma_major == s.sigma_major &&
            seen.back().sigma_minor == s.sigma_minor && s.t0 - seen.back().t1 < 1e-5f) {
            seen.back().t1 = s.t1;
            return true;
        }
        seen.push_back(s);
        return true;
    }
};

TEST(EmptySpace, SkippingMeetsTheSameSegmentsAsWalkingEveryCell) {
    // Two blobs far apart, a hollow shell and scattered single voxels: wide empty gaps of every
    // size between occupied cells, and occupied cells alone in empty space.
    std::vector<std::pair<openvdb::Coord, float>> v;
    Lcg u{11};
    for (int i = -40; i <= 40; ++i)
        for (int j = -30; j <= 30; ++j)
            for (int k = -40; k <= 40; ++k) {
                const int a = (i + 25) * (i + 25) + j * j + k * k,
                          b = (i - 28) * (i - 28) + (j - 10) * (j - 10) + k * k;
                const int shell = i * i + j * j + (k - 20) * (k - 20);
                if (a <= 100 || b <= 64 || (shell >= 140 && shell <= 170) || u() < 0.0005f)
                    v.push_back({{i, j, k}, 0.2f + u()});
            }
    const std::string path = write_density_grid(make_temp_dir("holes") + "/holes.vdb", v);
    const Transform xf = Transform::scale(Vec3(0.05f));
    for (bool bricks : {false, true}) {
        VdbMedium::force_sparse_majorants(bricks);
        VdbMedium::skip_empty_space(false);
        const VdbMedium walk(path, "density", 2.0f, xf);
        VdbMedium::skip_empty_space(true);
        const VdbMedium skip(path, "density", 2.0f, xf);
        VdbMedium::force_sparse_majorants(false);
        EXPECT_GT(skip.memory_bytes(), walk.memory_bytes()) << "no distance field was built";
        size_t segments = 0;
        for (int r = 0; r < 3000; ++r) {
            // Rays from around the grid through it, and some starting inside.
            const Vec3 o(6 * u() - 3, 5 * u() - 2.5f, 6 * u() - 3);
            const Vec3 aim(4 * u() - 2, 3 * u() - 1.5f, 4 * u() - 2); // inside the grid
            const Vec3 d = normalize(aim - o);
            const float tmin = r % 3 == 0 ? 0.5f * u() : 0.0f;
            Segments a, b;
            walk.march({o, d}, tmin, 8, a);
            skip.march({o, d}, tmin, 8, b);
            ASSERT_EQ(a.seen.size(), b.seen.size())
                << (bricks ? "bricks" : "dense") << " ray " << r;
            for (size_t s = 0; s < a.seen.size(); ++s) {
                const MajorantSegment &x = a.seen[s], &y = b.seen[s];
                ASSERT_NEAR(x.t0, y.t0, 1e-4f * (1 + std::fabs(x.t0)))
                    << "ray " << r << " segment " << s;
                ASSERT_NEAR(x.t1, y.t1, 1e-4f * (1 + std::fabs(x.t1)))
                    << "ray " << r << " segment " << s;
                ASSERT_EQ(x.sigma_major, y.sigma_major) << "ray " << r << " segment " << s;
                ASSERT_EQ(x.sigma_minor, y.sigma_minor) << "ray " << r << " segment " << s;
            }
            segments += a.seen.size();
        }
        EXPECT_GT(segments, 6000u) << "the rays met too little to test";
    }
}

} // namespace
} // namespace umbra::test
