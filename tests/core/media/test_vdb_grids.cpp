// OpenVDB grids of every scalar precision load as the same medium: float, float stored as half
// (OpenVDB's half-float compression, as Blender's cache writes by default) and double (converted
// at load). A vector grid is refused naming its type; a grid that cannot contribute (empty, or
// nothing above zero, like mantaflow's constant -1 grid) loads with a warning naming it.
#include <gtest/gtest.h>
#include <openvdb/io/File.h>
#include <openvdb/openvdb.h>

#include "core/media/vdb_medium.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

// A smooth blob on 24^3 voxels, of any value type.
template <class GridT> typename GridT::Ptr blob(typename GridT::ValueType scale) {
    auto g = GridT::create(typename GridT::ValueType(0));
    g->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    auto acc = g->getAccessor();
    for (int z = 0; z < 24; ++z)
        for (int y = 0; y < 24; ++y)
            for (int x = 0; x < 24; ++x) {
                const double r2 =
                    ((x - 12) * (x - 12) + (y - 12) * (y - 12) + (z - 12) * (z - 12)) / 144.0;
                if (r2 < 1) acc.setValue({x, y, z}, typename GridT::ValueType((1 - r2) * scale));
            }
    return g;
}

std::string write(const std::string& dir, const std::string& name, openvdb::GridBase::Ptr g) {
    openvdb::initialize();
    g->setName("density");
    openvdb::io::File f(dir + "/" + name);
    f.write({g});
    f.close();
    return dir + "/" + name;
}

TEST(VdbGrids, FloatHalfAndDoubleGridsLoadAsTheSameMedium) {
    const std::string dir = make_temp_dir("vdb_precision");
    const std::string f = write(dir, "float.vdb", blob<openvdb::FloatGrid>(3.0f));
    auto half = blob<openvdb::FloatGrid>(3.0f);
    half->setSaveFloatAsHalf(true);
    const std::string h = write(dir, "half.vdb", half);
    const std::string d = write(dir, "double.vdb", blob<openvdb::DoubleGrid>(3.0));
    const VdbMedium mf(f, "density", 1, Transform()), mh(h, "density", 1, Transform()),
        md(d, "density", 1, Transform());
    EXPECT_EQ(mf.active_voxels(), md.active_voxels());
    EXPECT_EQ(mf.active_voxels(), mh.active_voxels());
    EXPECT_FLOAT_EQ(mf.max_density(), md.max_density());
    EXPECT_NEAR(mf.max_density(), mh.max_density(), 3e-3);
    int inside = 0;
    for (float t = 0.05f; t < 1; t += 0.037f) {
        const Vec3 p(t, 0.5f, 1 - 0.8f * t);
        const float a = mf.sigma_t(p, 0);
        inside += a > 0;
        EXPECT_FLOAT_EQ(md.sigma_t(p, 0), a) << "double converted exactly at these values";
        EXPECT_NEAR(mh.sigma_t(p, 0), a, 2e-3f * a + 1e-6f) << "half keeps 11 bits";
    }
    EXPECT_GT(inside, 10);
}

TEST(VdbGrids, AVectorGridIsRefusedNamingItsType) {
    const std::string dir = make_temp_dir("vdb_vec");
    const std::string v = write(dir, "vel.vdb", openvdb::Vec3SGrid::create(openvdb::Vec3s(0)));
    try {
        VdbMedium m(v, "density", 1, Transform());
        FAIL() << "a vec3 grid loaded as a density";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("grid 'density' is of type vec3s, expected a scalar "
                                             "grid (float, half or double)"),
                  std::string::npos)
            << e.what();
    }
}

TEST(VdbGrids, AGridThatCannotContributeLoadsWithAWarningNamingIt) {
    const std::string dir = make_temp_dir("vdb_useless");
    const std::string neg = write(dir, "neg.vdb", blob<openvdb::FloatGrid>(-1.0f));
    const std::string empty = write(dir, "empty.vdb", openvdb::FloatGrid::create(0.0f));
    testing::internal::CaptureStderr();
    const VdbMedium a(neg, "density", 1, Transform());
    const VdbMedium b(empty, "density", 1, Transform());
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("neg.vdb: grid 'density' has no positive value: this medium is invisible"),
              std::string::npos)
        << err;
    EXPECT_NE(err.find("empty.vdb: grid 'density' is empty"), std::string::npos) << err;
    // A grid with density loads without one.
    testing::internal::CaptureStderr();
    const VdbMedium c(write(dir, "ok.vdb", blob<openvdb::FloatGrid>(1.0f)), "density", 1,
                      Transform());
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

// The grid set a Blender 3.4 smoke-and-fire bake writes in one file: density and flame stored
// as half, temperature as double (another tool's bake), velocity and colour as vectors, and a
// constant -1 grid. Emission, temperature and colour load beside the density; the constant grid
// asked to emit loads with a warning naming it; the velocity cannot be a density.
TEST(VdbGrids, ABlenderStyleGridSetLoadsWithWarningsForGridsThatCannotContribute) {
    openvdb::initialize();
    const std::string dir = make_temp_dir("vdb_blender");
    auto density = blob<openvdb::FloatGrid>(2.0f), flame = blob<openvdb::FloatGrid>(1.0f);
    density->setSaveFloatAsHalf(true);
    flame->setSaveFloatAsHalf(true);
    auto temperature = blob<openvdb::DoubleGrid>(1.0);
    auto velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    auto color = openvdb::Vec3SGrid::create(openvdb::Vec3s(0));
    auto phi = openvdb::FloatGrid::create(-1.0f);
    for (auto* g : {&velocity, &color})
        (*g)->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    phi->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    {
        auto v = velocity->getAccessor();
        auto c = color->getAccessor();
        auto p = phi->getAccessor();
        auto d = density->getConstAccessor();
        for (int z = 0; z < 24; ++z)
            for (int y = 0; y < 24; ++y)
                for (int x = 0; x < 24; ++x) {
                    const float dv = d.getValue({x, y, z});
                    if (dv > 0) {
                        v.setValue({x, y, z}, openvdb::Vec3s(0, 1, 0));
                        // Premultiplied by density, as mantaflow stores it: colour (0.5, 0.25, 1).
                        c.setValue({x, y, z}, openvdb::Vec3s(0.5f, 0.25f, 1) * dv);
                    }
                    if (x < 8 && y < 8 && z < 8) p.setValue({x, y, z}, -1.0f);
                }
    }
    density->setName("density");
    flame->setName("flame");
    temperature->setName("temperature");
    velocity->setName("velocity");
    color->setName("color");
    phi->setName("phi");
    const std::string file = dir + "/fluid_data_0001.vdb";
    {
        openvdb::io::File f(file);
        f.write({density, flame, temperature, velocity, color, phi});
        f.close();
    }
    VdbExtraGrids extra;
    extra.emission = "flame";
    extra.temperature = "temperature";
    extra.temperature_scale = 1500;
    extra.color = "color";
    extra.color_premultiplied = true;
    testing::internal::CaptureStderr();
    const VdbMedium fire(file, "density", 1, Transform(), extra);
    EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
    EXPECT_TRUE(fire.emissive);
    const Vec3 centre(0.5f, 0.5f, 0.5f);
    const Rgb a = fire.albedo_at(centre, 0);
    EXPECT_NEAR(a.x, 0.5f, 0.01f) << "divided back by the density";
    EXPECT_NEAR(a.y, 0.25f, 0.01f);
    EXPECT_NEAR(a.z, 1.0f, 0.01f);
    // Flame 1 at the centre times emission_scale 1, plus a blackbody at 1500 K (blue-less red).
    const Rgb le = fire.emission_at(centre, 0);
    EXPECT_GT(le.x, le.z);
    EXPECT_GT(le.x, 1.0f);

    extra.emission = "phi";
    testing::internal::CaptureStderr();
    const VdbMedium cold(file, "density", 1, Transform(), extra);
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("grid 'phi' has no positive value: it emits nothing"), std::string::npos)
        << err;
    try {
        VdbMedium v(file, "velocity", 1, Transform());
        FAIL() << "a vector grid loaded as density";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("grid 'velocity' is of type vec3s"), std::string::npos)
            << e.what();
    }
    extra = {};
    extra.color = "flame";
    EXPECT_THROW(VdbMedium(file, "density", 1, Transform(), extra), std::runtime_error)
        << "a scalar grid is no colour";
}

} // namespace
} // namespace umbra::test
