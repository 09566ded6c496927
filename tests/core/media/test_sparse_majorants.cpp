// Majorants where the voxels are: a grid whose active bounding box is huge (two voxels 40,000
// voxels apart, 20 KB of file) loads in well under a second and a few MB, and a ray through both
// voxels meets both; on an ordinary grid the brick store renders what the dense one renders.
#include <gtest/gtest.h>

#include <chrono>
#include <openvdb/openvdb.h>

#include "core/media/vdb_medium.h"
#include "tests/test_support.h"
#include "tests/vdb_test_grid.h"

namespace umbra::test {
namespace {

// Optical depth along a ray from the majorant segments: sum of majorant x length.
struct Depth : MajorantVisitor {
    double depth = 0, minor_depth = 0;
    int segments = 0;
    bool visit(const MajorantSegment& s) override {
        depth += double(s.sigma_major) * double(s.t1 - s.t0);
        minor_depth += double(s.sigma_minor) * double(s.t1 - s.t0);
        ++segments;
        return true;
    }
};

TEST(SparseMajorants, TwoVoxelsFarApartLoadSmallAndFastAndBothAreSeen) {
    const std::string dir = make_temp_dir("far_apart");
    const std::string path =
        write_density_grid(dir + "/far.vdb", {{{0, 0, 0}, 1.f}, {{40000, 40000, 40000}, 1.f}});
    const auto start = std::chrono::steady_clock::now();
    const VdbMedium m(path, "density", 1.0f, Transform());
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 0.5);
    EXPECT_LT(m.memory_bytes(), size_t(8) << 20) << m.memory_bytes() << " bytes";
    // The diagonal through both voxels: both cells are bounded, nothing between them is.
    const Vec3 d = normalize(Vec3(1, 1, 1));
    Depth near, both;
    m.march({Vec3(-2.f), d}, 0, 10, near);
    m.march({Vec3(-2.f), d}, 0, 1e6f, both);
    EXPECT_GT(near.depth, 0);
    EXPECT_GT(both.depth, 1.5 * near.depth) << "the far voxel is not seen";
    EXPECT_LE(both.segments, 4) << "empty bricks between the voxels became segments";
    EXPECT_GT(m.sigma_t(Vec3(40000.f), 0), 0.5f);
}

TEST(SparseMajorants, BricksBoundLikeTheDenseGridOnAnOrdinaryGrid) {
    const std::string dir = make_temp_dir("bricks");
    std::vector<std::pair<openvdb::Coord, float>> v;
    for (int i = -20; i <= 20; ++i)
        for (int j = -12; j <= 12; ++j)
            for (int k = -16; k <= 16; ++k)
                if (i * i + 2 * j * j + k * k <= 300)
                    v.push_back({{i, j, k}, 0.5f + 0.01f * float(i + j)});
    const std::string path = write_density_grid(dir + "/ball.vdb", v);
    const Transform xf = Transform::scale(Vec3(0.05f));
    const VdbMedium dense(path, "density", 3.0f, xf);
    VdbMedium::force_sparse_majorants(true);
    const VdbMedium sparse(path, "density", 3.0f, xf);
    VdbMedium::force_sparse_majorants(false);
    uint64_t state = 5;
    auto u = [&] {
        return float((state = state * 6364136223846793005ull + 1442695040888963407ull) >> 40) /
               float(1 << 24);
    };
    double minor_seen = 0;
    for (int r = 0; r < 500; ++r) {
        const Vec3 o(4 * u() - 2, 4 * u() - 2, 4 * u() - 2);
        const Vec3 d = normalize(Vec3(u() - 0.5f, u() - 0.5f, u() - 0.5f));
        Depth a, b;
        dense.march({o, d}, 0, 10, a);
        sparse.march({o, d}, 0, 10, b);
        ASSERT_NEAR(a.depth, b.depth, 1e-4 * (1 + a.depth)) << "ray " << r;
        ASSERT_NEAR(a.minor_depth, b.minor_depth, 1e-4 * (1 + a.minor_depth)) << "ray " << r;
        minor_seen += a.minor_depth;
    }
    EXPECT_GT(minor_seen, 1.0) << "the ball's interior has minorants";
}

} // namespace
} // namespace umbra::test
