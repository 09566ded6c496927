// The dense copy of a small grid returns exactly what the tree returns: stored voxels, inactive
// ones, tiles, the background beyond, and at the copy's faces, where stencils fall back to the
// tree.
#include <gtest/gtest.h>

#include <openvdb/openvdb.h>

#include "core/media/vdb_medium.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

TEST(DenseDensity, LookupsMatchTheTreeBitForBit) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    auto acc = grid->getAccessor();
    uint64_t state = 17;
    auto u = [&] {
        return float((state = state * 6364136223846793005ull + 1442695040888963407ull) >> 40) /
               float(1 << 24);
    };
    for (int i = -20; i <= 20; ++i)
        for (int j = -14; j <= 14; ++j)
            for (int k = -9; k <= 9; ++k)
                if (i * i + 2 * j * j + 4 * k * k <= 380) acc.setValue({i, j, k}, 0.3f + u());
    acc.setValueOff({25, 3, 0}, 0.7f);                    // stored, inactive: still read
    grid->tree().addTile(1, {32, 0, 0}, 0.45f, true);     // an active 8^3 tile
    grid->tree().addTile(1, {-48, -8, 16}, 0.25f, false); // and an inactive one
    const std::string path = make_temp_dir("dense_density") + "/grid.vdb";
    {
        openvdb::io::File f(path);
        f.write({grid});
    }
    // A rotation and a scale: index space is not world space.
    const Transform xf =
        Transform::rotate(25.0f, Vec3(0.3f, 1, 0.2f)) * Transform::scale(Vec3(0.05f));
    VdbMedium::dense_density(false);
    const VdbMedium tree(path, "density", 4.0f, xf);
    VdbMedium::dense_density(true);
    const VdbMedium dense(path, "density", 4.0f, xf);
    EXPECT_GT(dense.memory_bytes(), tree.memory_bytes()) << "no dense copy was made";
    int inside = 0;
    for (int n = 0; n < 200000; ++n) {
        // Index points over the voxels, the tiles and beyond, some on voxel corners exactly.
        Vec3 q(100 * u() - 60, 50 * u() - 25, 50 * u() - 25);
        if (n % 4 == 0) q = Vec3(std::floor(q.x), std::floor(q.y), std::floor(q.z));
        const Vec3 p = xf.point(q);
        const float a = tree.sigma_t(p, 0), b = dense.sigma_t(p, 0);
        ASSERT_EQ(a, b) << "at index " << q.x << " " << q.y << " " << q.z;
        inside += a > 0;
    }
    EXPECT_GT(inside, 10000) << "too few lookups met the density";
}

} // namespace
} // namespace umbra::test
