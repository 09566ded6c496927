#include <gtest/gtest.h>

#include <set>

#include "core/film/filter.h"
#include "core/sampling/sampler.h"

namespace umbra {
namespace {

TEST(Sampler, EachDimensionPairIsA02Net) {
    // For 16 samples of a pixel, every 2D dimension pair puts exactly one point in each cell of
    // every elementary partition of the square into 16 boxes (1x16, 2x8, 4x4, 8x2, 16x1).
    for (int dim = 0; dim < 6; ++dim) {
        std::vector<Vec2> pts;
        for (uint32_t i = 0; i < 16; ++i) {
            Sampler s({42, 3, 10, 20, i});
            Vec2 p;
            for (int d = 0; d <= dim; ++d) p = s.get2d();
            ASSERT_GE(p.x, 0.0f);
            ASSERT_LT(p.x, 1.0f);
            pts.push_back(p);
        }
        for (int lx = 0; lx <= 4; ++lx) {
            const int nx = 1 << lx, ny = 16 / nx;
            std::set<int> cells;
            for (const Vec2& p : pts) cells.insert(int(p.x * nx) * ny + int(p.y * ny));
            EXPECT_EQ(cells.size(), 16u) << "dimension pair " << dim << ", " << nx << "x" << ny;
        }
    }
}

// render.sobol_dimensions: with 40 dimensions, dimension pair 30 is a (0,2)-net like the first
// ones; with the default 16 it comes from the PCG stream and is not.
TEST(Sampler, DimensionsPastTheSobolCountAreStratifiedOnlyWhenAsked) {
    for (uint32_t dims : {40u, kDefaultSobolDimensions}) {
        std::vector<Vec2> pts;
        for (uint32_t i = 0; i < 16; ++i) {
            Sampler s({42, 3, 10, 20, i, dims});
            Vec2 p;
            for (int d = 0; d <= 30; ++d) p = s.get2d();
            pts.push_back(p);
        }
        std::set<int> cells;
        for (const Vec2& p : pts) cells.insert(int(p.x * 4) * 4 + int(p.y * 4));
        if (dims == 40)
            EXPECT_EQ(cells.size(), 16u);
        else
            EXPECT_LT(cells.size(), 16u); // 16 independent points: all 16 cells has p = 16!/16^16
    }
}

TEST(Sampler, SameKeySameNumbersDifferentPixelDifferentNumbers) {
    Sampler a({1, 0, 5, 6, 7}), b({1, 0, 5, 6, 7}), c({1, 0, 6, 6, 7}), d({1, 1, 5, 6, 7});
    const Vec2 pa = a.get2d(), pb = b.get2d(), pc = c.get2d(), pd = d.get2d();
    EXPECT_EQ(pa.x, pb.x);
    EXPECT_EQ(pa.y, pb.y);
    EXPECT_NE(pa.x, pc.x);
    EXPECT_NE(pa.x, pd.x); // the frame number is part of the key
    EXPECT_EQ(a.rng().next(), b.rng().next());
}

TEST(Filter, GaussianSamplesFollowTheFilter) {
    const FilterSampler f(FilterType::Gaussian, 1.5f);
    // The sampled offsets' histogram must match the normalised filter.
    constexpr int kBins = 12, kN = 120000;
    std::vector<double> hist(kBins, 0);
    for (int i = 0; i < kN; ++i) {
        const float u = (i + 0.5f) / kN;
        const Vec2 o = f.sample({u, 0.5f});
        ASSERT_LE(std::fabs(o.x), 1.5f);
        hist[std::min(kBins - 1, int((o.x + 1.5f) / 3.0f * kBins))] += 1.0 / kN;
    }
    double norm = 0;
    std::vector<double> expect(kBins);
    for (int b = 0; b < kBins; ++b) {
        for (int k = 0; k < 100; ++k)
            expect[b] += filter_eval_1d(FilterType::Gaussian,
                                        -1.5f + 3.0f * (b + (k + 0.5f) / 100) / kBins, 1.5f);
        norm += expect[b];
    }
    for (int b = 0; b < kBins; ++b) EXPECT_NEAR(hist[b], expect[b] / norm, 2e-3) << "bin " << b;
}

} // namespace
} // namespace umbra
