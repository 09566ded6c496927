// Transmittance against Beer-Lambert, and the two estimators (delta tracking for free flights,
// ratio tracking for shadow rays) against each other, on homogeneous and OpenVDB media.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include "core/media/homogeneous_medium.h"
#include "core/media/tracking.h"
#include "core/media/vdb_medium.h"
#include "core/sampling/rng.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

// Fraction of delta-tracked free flights that escape the segment, with its binomial error.
MeanError escape_fraction(const MediumSet& ms, const Ray& ray, float tmax, int n, uint64_t seed) {
    Pcg32 rng(seed, 1);
    TrackingStats ts;
    std::vector<double> v;
    v.reserve(n);
    for (int i = 0; i < n; ++i)
        v.push_back(ms.delta_track(ray, 0, tmax, 0, rng, ts).collided ? 0 : 1);
    return mean_error(v);
}

MeanError ratio_estimate(const MediumSet& ms, int m, const Ray& ray, float tmax, int n,
                         uint64_t seed, uint64_t* lookups = nullptr) {
    Pcg32 rng(seed, 2);
    TrackingStats ts;
    std::vector<double> v;
    v.reserve(n);
    for (int i = 0; i < n; ++i) v.push_back(ms.transmittance(m, ray, tmax, rng, ts).x);
    if (lookups) *lookups = ts.density_lookups;
    return mean_error(v);
}

TEST(Transmittance, HomogeneousSlabMatchesBeerLambert) {
    // Slab of thickness 0.6 along x (box scaled to [-0.3, 0.3] in x), sigma_t = 2.5.
    const HomogeneousBoxMedium slab(2.5f, Transform::scale({0.3f, 5, 5}));
    const MediumSet ms({&slab});
    const Ray ray{{-2, 0.1f, 0.2f}, {1, 0, 0}};
    const double expected = std::exp(-2.5 * 0.6);
    Pcg32 rng(1, 1);
    TrackingStats ts;
    EXPECT_NEAR(ms.transmittance(0, ray, 10, rng, ts).x, expected, 1e-5);
    const MeanError e = escape_fraction(ms, ray, 10, 200000, 11);
    EXPECT_NEAR(e.mean, expected, 4 * e.stderr_);
    // Oblique ray: path length 0.6 / cos.
    const Vec3 d = normalize(Vec3(1, 0.5f, 0));
    const Ray oblique{{-2, -0.5f, 0}, d};
    const double exp2 = std::exp(-2.5 * 0.6 / d.x);
    const MeanError e2 = escape_fraction(ms, oblique, 10, 200000, 12);
    EXPECT_NEAR(e2.mean, exp2, 4 * e2.stderr_);
    // A segment ending inside the slab sees only part of it.
    EXPECT_NEAR(ms.transmittance(0, ray, 2.0f, rng, ts).x, std::exp(-2.5 * 0.3), 1e-5);
}

std::string write_vdb(const std::string& dir, const std::string& name,
                      openvdb::FloatGrid::Ptr grid) {
    openvdb::initialize();
    grid->setName("density");
    const std::string path = dir + "/" + name;
    openvdb::io::File f(path);
    f.write({grid});
    f.close();
    return path;
}

TEST(Transmittance, ConstantVdbBoxMatchesBeerLambert) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 32));
    auto acc = grid->getAccessor();
    for (int z = 0; z < 32; ++z)
        for (int y = 0; y < 32; ++y)
            for (int x = 0; x < 32; ++x) acc.setValue({x, y, z}, 1.0f);
    const std::string dir = make_temp_dir("vdb");
    const std::string path = write_vdb(dir, "box.vdb", grid);
    const VdbMedium vdb(path, "density", 2.0f, Transform());
    const MediumSet ms({&vdb});
    // Along x through voxel centres (index y = z = 16): trilinear density is 1 on [0, 31] and
    // ramps linearly over one voxel at each end, so the optical depth is 2 * 32/32 = 2.
    const Ray ray{{-1, 0.5f, 0.5f}, {1, 0, 0}};
    const double expected = std::exp(-2.0);
    const MeanError r = ratio_estimate(ms, 0, ray, 10, 100000, 21);
    EXPECT_NEAR(r.mean, expected, 4 * r.stderr_ + 1e-6);
    const MeanError e = escape_fraction(ms, ray, 10, 100000, 22);
    EXPECT_NEAR(e.mean, expected, 4 * e.stderr_);
    EXPECT_EQ(vdb.active_voxels(), 32u * 32u * 32u);
}

// A heterogeneous grid: smooth blobs with a sharp spike, so majorants matter.
openvdb::FloatGrid::Ptr noise_grid() {
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 48));
    auto acc = grid->getAccessor();
    Pcg32 rng(5, 5);
    for (int z = 0; z < 48; ++z)
        for (int y = 0; y < 48; ++y)
            for (int x = 0; x < 48; ++x) {
                const float fx = x / 48.0f, fy = y / 48.0f, fz = z / 48.0f;
                float d = 0.5f + 0.5f * std::sin(9 * fx) * std::cos(7 * fy + 2 * fz);
                d *= std::exp(-8 * ((fx - 0.5f) * (fx - 0.5f) + (fz - 0.5f) * (fz - 0.5f)));
                if (x == 30 && y == 20 && z == 24) d = 6; // a spike in one leaf
                if (d > 1e-3f) acc.setValue({x, y, z}, d * (0.8f + 0.4f * rng.uniform()));
            }
    return grid;
}

// A ray from a plane in front of noise_grid() toward a point in or near it.
Ray ray_at_the_grid(Pcg32& rng) {
    const Vec3 o(rng.uniform() * 3 - 1.5f, rng.uniform() * 3 - 1.5f, -2);
    const Vec3 target(rng.uniform() * 1.6f - 0.6f, rng.uniform() * 1.6f - 0.6f, rng.uniform());
    return {o, normalize(target - o)};
}

TEST(Transmittance, VdbMajorantsBoundDensity) {
    const std::string dir = make_temp_dir("vdbmaj");
    const VdbMedium vdb(write_vdb(dir, "noise.vdb", noise_grid()), "density", 3.0f,
                        Transform::rotate(30, {0, 1, 1}) * Transform::translate({0.2f, 0, 0}));
    Pcg32 rng(9, 9);
    std::vector<MajorantSegment> segs;
    int checked = 0, below_global = 0;
    for (int i = 0; i < 2000; ++i) {
        const Ray ray = ray_at_the_grid(rng);
        segs.clear();
        vdb.majorants(ray, 0, 10, segs);
        for (size_t s = 0; s < segs.size(); ++s) {
            ASSERT_LT(segs[s].t0, segs[s].t1);
            if (s) {
                ASSERT_LE(segs[s - 1].t1, segs[s].t0 + 1e-5f);
            }
            for (int k = 0; k < 8; ++k) {
                const float t = segs[s].t0 + (segs[s].t1 - segs[s].t0) * rng.uniform();
                ASSERT_LE(vdb.sigma_t(ray.at(t), 0), segs[s].sigma_major * (1 + 1e-5f))
                    << "ray " << i << " segment " << s;
                ++checked;
            }
            if (segs[s].sigma_major < 3.0f * vdb.max_density() * 0.5f) ++below_global;
        }
        // Outside every segment the density must be zero.
        for (int k = 0; k < 8; ++k) {
            const float t = 10 * rng.uniform();
            bool inside = false;
            for (const auto& s : segs) inside |= t >= s.t0 && t <= s.t1;
            if (!inside) {
                ASSERT_EQ(vdb.sigma_t(ray.at(t), 0), 0.0f);
            }
        }
    }
    EXPECT_GT(checked, 1000);
    // The hierarchy is useful: most segments are well below the global maximum.
    EXPECT_GT(below_global, checked / 16);
}

// Velocity blur reads density at p - v(p) s for any time offset s in the shutter: the majorants
// must bound that too, for the dense grid and the bricks alike. A swirling velocity field, up to
// 0.3 units per frame, over the noise grid.
TEST(Transmittance, VelocityBlurredMajorantsBoundTheAdvectedDensity) {
    const std::string dir = make_temp_dir("vdbvel");
    auto density = noise_grid();
    density->setName("density");
    auto vel = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
    vel->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 24));
    vel->setName("vel");
    auto va = vel->getAccessor();
    for (int z = -4; z < 28; ++z)
        for (int y = -4; y < 28; ++y)
            for (int x = -4; x < 28; ++x) {
                const float fx = x / 24.0f - 0.5f, fz = z / 24.0f - 0.5f;
                va.setValue({x, y, z}, openvdb::Vec3s(-fz * 14, 3.6f * std::sin(4 * fx), fx * 14));
            }
    const std::string path = dir + "/swirl.vdb";
    {
        openvdb::io::File f(path);
        f.write({density, vel});
        f.close();
    }
    VdbExtraGrids extra;
    extra.velocity = "vel";
    extra.velocity_scale = Vec3(1.0f);
    extra.shutter = {-0.5f, 0.5f};
    extra.fps = 24;
    // Scale 1 moves lookups up to ~9 voxels (majorant cells dilated whole, dense only: bricks
    // refuse it); 0.2 by ~2 (each voxel's reach grown by the shift, dense and bricks).
    extra.velocity_scale = Vec3(1.0f);
    VdbMedium::force_sparse_majorants(true);
    try {
        const VdbMedium refused(path, "density", 3.0f, Transform(), extra);
        ADD_FAILURE() << "bricks with a long velocity shift must be refused";
    } catch (const std::runtime_error& e) {
        EXPECT_NE(std::string(e.what()).find("at most 8 voxels are supported"), std::string::npos)
            << e.what();
    }
    VdbMedium::force_sparse_majorants(false);
    for (const auto& [scale, sparse] : {std::pair{1.0f, false}, {0.2f, false}, {0.2f, true}}) {
        extra.velocity_scale = Vec3(scale);
        VdbMedium::force_sparse_majorants(sparse);
        const VdbMedium vdb(path, "density", 3.0f, Transform::rotate(20, {1, 0, 1}), extra);
        VdbMedium::force_sparse_majorants(false);
        Pcg32 rng(19, 3);
        std::vector<MajorantSegment> segs;
        int checked = 0, moved = 0;
        for (int i = 0; i < 1500; ++i) {
            const Ray ray = ray_at_the_grid(rng);
            segs.clear();
            vdb.majorants(ray, 0, 10, segs);
            for (int k = 0; k < 24; ++k) {
                const float t = 10 * rng.uniform(), time = rng.uniform();
                const float st = vdb.sigma_t(ray.at(t), time);
                if (st != vdb.sigma_t(ray.at(t), 0.5f)) ++moved; // 0.5: the frame itself
                float bound = 0;
                for (const auto& sg : segs) {
                    if (t >= sg.t0 && t <= sg.t1) bound = std::max(bound, sg.sigma_major);
                    // A blurred lookup reads density elsewhere: nothing bounds it from below.
                    ASSERT_EQ(sg.sigma_minor, 0.0f);
                }
                ASSERT_LE(st, bound * (1 + 1e-5f))
                    << (sparse ? "bricks" : "dense") << ", scale " << scale << ": ray " << i
                    << " t " << t << " time " << time;
                if (st > 0) ++checked;
            }
        }
        EXPECT_GT(checked, 1000);
        EXPECT_GT(moved, checked / 2) << "the velocity must change what lookups read";
    }
}

TEST(Transmittance, RatioTrackingAgreesWithDeltaTracking) {
    const std::string dir = make_temp_dir("vdbagree");
    const VdbMedium vdb(write_vdb(dir, "noise.vdb", noise_grid()), "density", 4.0f, Transform());
    const MediumSet ms({&vdb});
    const Ray rays[] = {{{-0.5f, 0.42f, 0.5f}, {1, 0, 0}},
                        {{0.5f, -0.5f, 0.5f}, normalize(Vec3(0.1f, 1, 0.05f))},
                        {{-0.2f, 0.625f, -0.3f}, normalize(Vec3(1, 0.2f, 1))}};
    for (const Ray& ray : rays) {
        const MeanError r = ratio_estimate(ms, 0, ray, 10, 60000, 31);
        const MeanError e = escape_fraction(ms, ray, 10, 60000, 32);
        const double tol = 4 * std::sqrt(r.stderr_ * r.stderr_ + e.stderr_ * e.stderr_);
        EXPECT_NEAR(r.mean, e.mean, tol);
        EXPECT_GT(e.mean, 0.02);
        EXPECT_LT(e.mean, 0.98);
        // Ratio tracking is the lower-variance estimator.
        EXPECT_LT(r.stderr_, e.stderr_);
    }
}

TEST(Transmittance, OverlappingMediaMultiply) {
    // Two overlapping homogeneous boxes: delta tracking against the summed majorant must see
    // the product of both transmittances.
    const HomogeneousBoxMedium a(1.5f, Transform::scale({0.5f, 3, 3}));
    const HomogeneousBoxMedium b(0.7f, Transform::translate({0.4f, 0, 0}) *
                                           Transform::scale({0.5f, 3, 3}));
    const MediumSet ms({&a, &b});
    const Ray ray{{-2, 0, 0}, {1, 0, 0}};
    const double expected = std::exp(-1.5 * 1.0 - 0.7 * 1.0);
    const MeanError e = escape_fraction(ms, ray, 10, 200000, 41);
    EXPECT_NEAR(e.mean, expected, 4 * e.stderr_);
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

TEST(Transmittance, VdbMatchesQuadratureOfTheTrilinearDensity) {
    // A closed form that does not trust the tracker: the optical depth along a ray is the
    // integral of the trilinearly interpolated grid (OpenVDB's own BoxSampler, in index space),
    // taken by fine quadrature; ratio tracking must average to exp(-depth).
    const std::string dir = make_temp_dir("vdbquad");
    const openvdb::FloatGrid::Ptr grid = noise_grid();
    const float scale = 4.0f;
    const VdbMedium vdb(write_vdb(dir, "noise.vdb", grid), "density", scale, Transform());
    // Residual ratio tracking (the default: minorants as control) and plain ratio tracking.
    const MediumSet residual({&vdb}), plain({&vdb}, {}, false);
    const openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(
        *grid);
    double var_residual = 0, var_plain = 0;
    uint64_t lookups_residual = 0, lookups_plain = 0;
    const Ray rays[] = {{{-0.5f, 0.42f, 0.5f}, {1, 0, 0}},
                        {{0.5f, -0.5f, 0.5f}, normalize(Vec3(0.1f, 1, 0.05f))},
                        {{-0.2f, 0.625f, -0.3f}, normalize(Vec3(1, 0.2f, 1))},
                        {{0.62f, 0.41f, -1}, normalize(Vec3(0.02f, 0.01f, 1))}}; // the spike
    for (const Ray& ray : rays) {
        const int steps = 200000;
        const double len = 3.0;
        double depth = 0;
        for (int i = 0; i < steps; ++i) {
            const Vec3 p = ray.at(float((i + 0.5) * len / steps));
            depth += std::max(0.0f, sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z))) * len / steps;
        }
        const double expected = std::exp(-scale * depth);
        for (const MediumSet* ms : {&residual, &plain}) {
            uint64_t lookups = 0;
            const MeanError r = ratio_estimate(*ms, 0, ray, float(len), 40000, 77, &lookups);
            EXPECT_NEAR(r.mean, expected, 4.5 * r.stderr_ + 1e-4)
                << (ms == &plain ? "ratio" : "residual ratio") << " tracking, ray from " << ray.o.x
                << "," << ray.o.y << "," << ray.o.z << ": optical depth " << scale * depth;
            (ms == &plain ? var_plain : var_residual) += r.stderr_ * r.stderr_;
            (ms == &plain ? lookups_plain : lookups_residual) += lookups;
        }
        EXPECT_GT(expected, 0.01);
        EXPECT_LT(expected, 0.99);
    }
    // The control pays even on this grid, whose voxels are jittered by +-20 % (so minorants are
    // low): measured 0.57x the variance for 0.98x the lookups.
    std::printf("residual / ratio tracking: variance %.3f, lookups %.3f\n",
                var_residual / var_plain, double(lookups_residual) / double(lookups_plain));
    EXPECT_LT(var_residual, 0.7 * var_plain);
    EXPECT_LT(double(lookups_residual), double(lookups_plain));
}

// Minorants: the density is never below a segment's minorant (nor the minorant above its
// majorant), in the dense and the brick store alike; they are useful (mostly well above 0 inside
// the blobs), and an active tile's interior is known exactly.
TEST(Transmittance, VdbMinorantsBoundDensityFromBelow) {
    const std::string dir = make_temp_dir("vdbmin");
    openvdb::FloatGrid::Ptr grid = noise_grid();
    // A tile of 0.7, x in [64, 128) voxels: world x in [1.33, 2.67) at 1/48 per voxel.
    grid->tree().fill(openvdb::CoordBBox({64, 0, 0}, {127, 47, 47}), 0.7f, true);
    ASSERT_GT(grid->tree().activeTileCount(), 0u);
    const std::string path = write_vdb(dir, "noise-tile.vdb", grid);
    for (const bool sparse : {false, true}) {
        VdbMedium::force_sparse_majorants(sparse);
        const VdbMedium vdb(path, "density", 3.0f, Transform::rotate(30, {0, 1, 1}));
        const VdbMedium straight(path, "density", 3.0f, Transform());
        VdbMedium::force_sparse_majorants(false);
        const char* store = sparse ? "bricks" : "dense";
        Pcg32 rng(29, 9);
        std::vector<MajorantSegment> segs;
        int checked = 0, useful = 0, positive = 0;
        for (int i = 0; i < 2000; ++i) {
            const Ray ray = ray_at_the_grid(rng);
            segs.clear();
            vdb.majorants(ray, 0, 10, segs);
            for (const MajorantSegment& sg : segs) {
                ASSERT_GE(sg.sigma_minor, 0.0f) << store;
                ASSERT_LE(sg.sigma_minor, sg.sigma_major) << store;
                for (int k = 0; k < 8; ++k) {
                    const float t = sg.t0 + (sg.t1 - sg.t0) * rng.uniform();
                    const float st = vdb.sigma_t(ray.at(t), 0);
                    ASSERT_GE(st, sg.sigma_minor * (1 - 1e-5f))
                        << store << ": ray " << i << " t " << t;
                    ++checked;
                    if (st > 0.3f) {
                        ++positive;
                        if (sg.sigma_minor > 0.25f * st) ++useful;
                    }
                }
            }
        }
        EXPECT_GT(checked, 1000) << store;
        EXPECT_GT(useful, positive / 3) << store << ": minorants mostly 0 where density is";
        // Along x through the tile: its cells, but for the last (whose interpolation reads the
        // zeros beyond), have minorant = majorant = 0.7 * 3.
        segs.clear();
        straight.majorants({{0, 0.5f, 0.5f}, {1, 0, 0}}, 0, 4, segs);
        double known = 0;
        for (const MajorantSegment& sg : segs)
            if (sg.t0 >= 1.33f && sg.t1 <= 2.67f && sg.sigma_minor == sg.sigma_major) {
                EXPECT_NEAR(sg.sigma_minor, 2.1f, 1e-5f) << store;
                known += sg.t1 - sg.t0;
            }
        EXPECT_NEAR(known, 60.0 / 48, 1e-3) << store << ": the tile's interior";
    }
}

// Decomposition tracking decides every tentative collision as delta tracking does (the same
// random numbers, the same events and throughput factors), with fewer density lookups: on one
// medium, on two overlapping ones, and for a chromatic medium's hero-channel tracking.
TEST(Transmittance, DecompositionTrackingMakesDeltaTrackingsEventsWithFewerLookups) {
    const std::string dir = make_temp_dir("vdbdecomp");
    const std::string path = write_vdb(dir, "noise.vdb", noise_grid());
    VdbMedium vdb(path, "density", 12.0f, Transform());
    VdbMedium tinted(path, "density", 12.0f, Transform());
    tinted.chroma = Rgb(1.0f, 0.6f, 0.3f);
    const HomogeneousBoxMedium fog(0.8f, Transform::translate({0.5f, 0.5f, 0.5f}) *
                                             Transform::scale(Vec3(0.4f)));
    const std::vector<std::vector<const Medium*>> sets = {{&vdb}, {&vdb, &fog}, {&tinted}};
    for (size_t k = 0; k < sets.size(); ++k) {
        const MediumSet with(sets[k]), without(sets[k], {}, false);
        Pcg32 rays(3, 3), a(5, 1), b(5, 1);
        TrackingStats sa, sb;
        int collided = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3 o(rays.uniform() * 2 - 0.5f, rays.uniform() * 2 - 0.5f, -1);
            const Vec3 target(rays.uniform(), rays.uniform(), rays.uniform());
            const Ray ray{o, normalize(target - o)};
            SpectralTrack ta, tb;
            ta.hero = tb.hero = i % 3;
            const bool spectral = tinted.chroma.y != 1 && k == 2;
            const MediumEvent ea = with.delta_track(ray, 0, 5, 0, a, sa, spectral ? &ta : nullptr);
            const MediumEvent eb =
                without.delta_track(ray, 0, 5, 0, b, sb, spectral ? &tb : nullptr);
            ASSERT_EQ(ea.collided, eb.collided) << "set " << k << ", ray " << i;
            ASSERT_EQ(ea.t, eb.t) << "set " << k << ", ray " << i;
            ASSERT_EQ(ea.medium, eb.medium) << "set " << k << ", ray " << i;
            ASSERT_EQ(ta.factor.x, tb.factor.x) << "set " << k << ", ray " << i;
            ASSERT_EQ(ta.factor.z, tb.factor.z) << "set " << k << ", ray " << i;
            collided += ea.collided;
        }
        EXPECT_GT(collided, 2000) << "set " << k;
        std::printf("set %zu: lookups %.3f of delta tracking's\n", k,
                    double(sa.density_lookups) / double(sb.density_lookups));
        EXPECT_LT(double(sa.density_lookups), 0.9 * double(sb.density_lookups)) << "set " << k;
    }
}

} // namespace
} // namespace umbra::test
