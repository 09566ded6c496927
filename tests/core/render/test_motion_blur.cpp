// Motion blur (docs/scene-format.md, "Motion blur") against references that do not trust it:
// a moving sphere's blurred edge against its analytic time coverage (the sphere moving, and the
// camera moving instead); a still scene rendering the same bits with no shutter, a zero-length
// one and an open one; a velocity-blurred blob against the average of sub-frame renders of the
// same blob moved by its transform; and the loader's errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <functional>
#include <openvdb/openvdb.h>

#include "core/media/vdb_medium.h"
#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

constexpr int kW = 48, kH = 24;

// A black sphere of radius 0.5 in front of a white sky, seen along -z from (0, 0, 5). It moves
// from x = -2 at frame 0 to x = 2 at frame 2: over the shutter [-0.5, 0.5] of frame 1, from
// x = -1 to x = 1. With `camera_moves`, the sphere stands at x = 0 and the camera moves the other
// way, which the picture cannot tell apart.
std::string moving_sphere_scene(bool camera_moves) {
    const std::string sphere_xf =
        camera_moves ? R"({"translate": [0, 0, 0]})"
                     : R"({"keyframes": [{"frame": 0, "value": {"translate": [-2, 0, 0]}},
                                         {"frame": 2, "value": {"translate": [2, 0, 0]}}]})";
    const std::string camera =
        camera_moves
            ? R"({"keyframes": [{"frame": 0, "value": {"eye": [2, 0, 5], "target": [2, 0, 0], "fov": 30}},
                                {"frame": 2, "value": {"eye": [-2, 0, 5], "target": [-2, 0, 0], "fov": 30}}]})"
            : R"({"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 30})";
    return R"({
      "render": {"resolution": [)" +
           std::to_string(kW) + ", " + std::to_string(kH) +
           R"(], "spp": 256, "max_depth": 1, "seed": 5, "frames": [1, 2],
                 "shutter": [-0.5, 0.5], "filter": {"type": "box"}},
      "camera": )" +
           camera + R"(,
      "objects": [{"name": "ball", "shape": {"type": "sphere", "radius": 0.5},
                   "material": {"type": "diffuse", "albedo": [0, 0, 0]}, "transform": )" +
           sphere_xf + R"(}],
      "lights": [{"type": "environment", "radiance": [1, 1, 1]}]
    })";
}

// The fraction of the shutter during which the ray o + t d (t > 0) meets a sphere of radius r
// whose centre moves linearly from c0 to c1.
double covered_fraction(const Vec3& o, const Vec3& d, const Vec3& c0, const Vec3& c1, double r) {
    // |perp(c(u) - o)|^2 = |a + u b|^2 with a, b the parts perpendicular to d.
    auto perp = [&](const Vec3& v) { return v - d * dot(v, d); };
    const Vec3 a = perp(c0 - o), b = perp(c1 - c0);
    const double A = dot(b, b), B = 2.0 * dot(a, b), C = double(dot(a, a)) - r * r;
    if (A < 1e-12) return C < 0 ? 1 : 0;
    const double disc = B * B - 4 * A * C;
    if (disc <= 0) return 0;
    const double s = std::sqrt(disc);
    const double u0 = std::max(0.0, (-B - s) / (2 * A)), u1 = std::min(1.0, (-B + s) / (2 * A));
    return std::max(0.0, u1 - u0);
}

// Column means over the middle rows: the analytic value (the film point integrated over each
// pixel on a 24 x 24 grid, time exactly) and the render's.
struct Profile {
    std::vector<double> reference, rendered, sigma;
};

Profile edge_profile(bool camera_moves) {
    auto scene = scene_from_json(moving_sphere_scene(camera_moves));
    EXPECT_TRUE(scene->camera.motion.empty() == !camera_moves);
    EXPECT_EQ(scene->objects[0].motion.moves(), !camera_moves);
    const Image img = render_image(*scene);
    // The still geometry the reference sees: camera at x = 0, the sphere from -1 to 1.
    Camera cam = scene->camera;
    cam.motion.clear();
    cam.camera_to_world = Transform::look_at({0, 0, 5}, {0, 0, 0}, {0, 1, 0});
    cam.fov_y_degrees = 30;
    Profile p;
    const int y0 = kH / 2 - 4, y1 = kH / 2 + 4;
    const int spp = scene->settings.spp;
    for (int x = 0; x < kW; ++x) {
        double ref = 0, rend = 0, sd = 0;
        for (int y = y0; y < y1; ++y) {
            double seen = 0;
            constexpr int kGrid = 24;
            for (int j = 0; j < kGrid; ++j)
                for (int i = 0; i < kGrid; ++i) {
                    const Ray r = cam.generate_ray(float(x) + (float(i) + 0.5f) / kGrid,
                                                   float(y) + (float(j) + 0.5f) / kGrid, {0, 0});
                    seen += 1 - covered_fraction(r.o, r.d, {-1, 0, 0}, {1, 0, 0}, 0.5);
                }
            seen /= kGrid * kGrid;
            ref += seen;
            rend += img.at(x, y, 0);
            // Each sample is 0 or 1: a variance of at most p (1 - p) / spp (stratification
            // only lowers it).
            sd += std::sqrt(seen * (1 - seen) / spp);
        }
        const int n = y1 - y0;
        p.reference.push_back(ref / n);
        p.rendered.push_back(rend / n);
        // The rows' errors need not be independent: the mean of their standard deviations is
        // the safe bound on the mean's.
        p.sigma.push_back(sd / n);
    }
    return p;
}

void expect_profile_matches(const Profile& p) {
    double blurred = 0;
    for (size_t x = 0; x < p.reference.size(); ++x) {
        const double diff = std::fabs(p.rendered[x] - p.reference[x]);
        EXPECT_LE(diff, 5 * p.sigma[x] + 2e-3)
            << "column " << x << ": rendered " << p.rendered[x] << ", analytic " << p.reference[x];
        // Partly covered columns: the blur itself (a still sphere leaves none between 0.05
        // and 0.95 but its anti-aliased edge pixels).
        if (p.reference[x] > 0.05 && p.reference[x] < 0.95) ++blurred;
    }
    EXPECT_GE(blurred, 16) << "the reference should show a wide blurred edge";
}

TEST(MotionBlur, AMovingSpheresBlurredEdgeMatchesItsAnalyticTimeCoverage) {
    expect_profile_matches(edge_profile(false));
}

TEST(MotionBlur, AMovingCameraBlursAStillSphereTheSameWay) {
    expect_profile_matches(edge_profile(true));
}

// A still frame: the same bits without a shutter, with a zero-length one and with an open one
// (the time is drawn outside the sampler's numbered dimensions, and nothing looks at it).
TEST(MotionBlur, AStillSceneRendersTheSameBitsWithAndWithoutAShutter) {
    auto scene_with = [](const std::string& shutter) {
        return R"({
          "render": {"resolution": [24, 16], "spp": 8, "seed": 2)" +
               shutter + R"(},
          "camera": {"eye": [0, 1, 4], "target": [0, 0.3, 0]},
          "objects": [
            {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.7, 0.7, 0.7]},
             "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
            {"name": "ball", "shape": {"type": "sphere", "radius": 0.4, "center": [0, 0.4, 0]},
             "material": {"type": "diffuse", "albedo": [0.8, 0.2, 0.1]}},
            {"name": "fog", "medium": {"type": "homogeneous", "density": 1.5, "albedo": [0.8, 0.8, 0.8]},
             "transform": [{"scale": 0.3}, {"translate": [0.8, 0.5, 0]}]}],
          "lights": [{"type": "point", "position": [1, 2, 1], "intensity": [8, 8, 8]}],
          "shadow_layers": {"casters": ["ball", "fog"]}
        })";
    };
    const Image none = render_image(*scene_from_json(scene_with("")));
    const Image zero = render_image(*scene_from_json(scene_with(R"(, "shutter": [0, 0])")));
    const Image open = render_image(*scene_from_json(scene_with(R"(, "shutter": [-0.25, 0.25])")));
    ASSERT_EQ(none.data.size(), zero.data.size());
    EXPECT_TRUE(none.data == zero.data);
    EXPECT_TRUE(none.data == open.data);
}

// A blob of constant density, 1/16-unit voxels, radius 8 voxels, with a uniform velocity grid
// of `vx` units per second over a box large enough for every lookup.
std::string write_blob(const std::string& dir, float vx) {
    openvdb::initialize();
    auto density = openvdb::FloatGrid::create(0.0f);
    auto velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
    for (openvdb::GridBase* g : {static_cast<openvdb::GridBase*>(density.get()),
                                 static_cast<openvdb::GridBase*>(velocity.get())})
        g->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 16));
    auto d = density->getAccessor();
    auto v = velocity->getAccessor();
    for (int i = -24; i <= 24; ++i)
        for (int j = -24; j <= 24; ++j)
            for (int k = -24; k <= 24; ++k) {
                if (i * i + j * j + k * k <= 64) d.setValue({i, j, k}, 1.0f);
                v.setValue({i, j, k}, openvdb::Vec3s(vx, 0, 0));
            }
    density->setName("density");
    velocity->setName("velocity");
    openvdb::io::File f(dir + "/blob.vdb");
    f.write({density, velocity});
    f.close();
    return dir + "/blob.vdb";
}

// Velocity blur advects the velocity too (two semi-Lagrangian steps, as Cycles does): with a
// density and a velocity that are linear in x (so trilinear lookups are exact), a lookup at x and
// shutter offset s seconds reads x - s v(x - s v(x)) exactly, per axis scale included; one step
// would read x - s v(x). Closed form, no renderer involved.
TEST(MotionBlur, VelocityBlurAdvectsTheVelocityToo) {
    openvdb::initialize();
    const std::string dir = make_temp_dir("velocity_two_steps");
    auto density = openvdb::FloatGrid::create(0.0f);
    auto velocity = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
    for (openvdb::GridBase* g : {static_cast<openvdb::GridBase*>(density.get()),
                                 static_cast<openvdb::GridBase*>(velocity.get())})
        g->setTransform(openvdb::math::Transform::createLinearTransform(1.0 / 8));
    auto d = density->getAccessor();
    auto v = velocity->getAccessor();
    for (int i = -96; i <= 96; ++i)
        for (int j = -4; j <= 4; ++j)
            for (int k = -4; k <= 4; ++k) {
                const float x = float(i) / 8;
                d.setValue({i, j, k}, x + 20);                          // density 20 + x
                v.setValue({i, j, k}, openvdb::Vec3s(0.25f * x, 0, 0)); // v = x / 4 per second
            }
    density->setName("density");
    velocity->setName("velocity");
    openvdb::io::File f(dir + "/linear.vdb");
    f.write({density, velocity});
    f.close();
    VdbExtraGrids extra;
    extra.velocity = "velocity";
    extra.velocity_scale = Vec3(2, 1, 1); // x twice: v = x / 2 per second along x
    extra.shutter = {0, 1};               // one frame
    extra.fps = 1;                        // of one second: the offset is u seconds
    const VdbMedium m(dir + "/linear.vdb", "density", 1.0f, Transform(), extra);
    for (const float x : {-4.0f, -1.5f, 0.0f, 2.0f, 5.0f})
        for (const float u : {0.0f, 0.5f, 1.0f}) {
            const float k = 0.5f; // v(x) = k x along x
            const float one = x - u * k * x, two = x - u * k * one;
            EXPECT_NEAR(m.sigma_t({x, 0.1f, -0.2f}, u), 20 + two, 1e-4f)
                << "x " << x << ", u " << u << " (one step would read " << 20 + one << ")";
        }
}

// How the blob scene moves within the shutter [0, 0.5] of frame 1: not at all (an instant at
// sub-frame time `s`), by its velocity grid, by a keyframed transform, or not at all while a
// keyframed point light moves.
enum class Blur { Instant, Velocity, Transform, Light };

// The blob moves at 1.2 units per frame (the velocity grid: 28.8 per second at 24 frames per
// second); the point light at 2.4 units per frame.
constexpr float kBlobPerFrame = 1.2f, kLightPerFrame = 2.4f;

std::string blob_scene(const std::string& vdb, Blur blur, float s, bool light_moves, int seed,
                       int spp) {
    const std::string shutter = blur == Blur::Instant ? "" : R"(, "shutter": [0, 0.5])";
    std::string blob_xf = R"({"translate": [)" +
                          std::to_string(light_moves ? 0 : kBlobPerFrame * s) + R"(, 0.55, 0]})";
    if (blur == Blur::Transform)
        blob_xf = R"({"keyframes": [{"frame": 1, "value": {"translate": [0, 0.55, 0]}},
                                    {"frame": 2, "value": {"translate": [)" +
                  std::to_string(kBlobPerFrame) + R"(, 0.55, 0]}}]})";
    std::string lamp =
        R"([)" + std::to_string(-1 + (light_moves ? kLightPerFrame * s : 0)) + R"(, 2, 0.5])";
    if (blur == Blur::Light)
        lamp = R"({"keyframes": [{"frame": 1, "value": [-1, 2, 0.5]},
                                 {"frame": 2, "value": [)" +
               std::to_string(-1 + kLightPerFrame) + R"(, 2, 0.5]}]})";
    return R"({
      "render": {"resolution": [40, 24], "spp": )" +
           std::to_string(spp) + R"(, "max_depth": 3, "seed": )" + std::to_string(seed) + shutter +
           R"(},
      "camera": {"eye": [0, 0.8, 3.2], "target": [0, 0.4, 0], "fov": 35},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.7, 0.7, 0.7]},
         "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "blob", "medium": {"type": "vdb", "file": ")" +
           vdb + R"(", "density_scale": 6, "albedo": [0.9, 0.9, 0.9])" +
           (blur == Blur::Velocity ? R"(, "velocity_grid": "velocity")" : "") + R"(},
         "transform": )" +
           blob_xf + R"(}],
      "lights": [{"type": "point", "position": )" +
           lamp + R"(, "intensity": [12, 12, 12]},
                 {"type": "environment", "radiance": [0.3, 0.35, 0.4]}],
      "shadow_layers": {"casters": ["blob"]}
    })";
}

// A scene for the comparison below: blurred over the shutter [0, 0.5] (`blurred`), or the instant
// at sub-frame time s, rendered with `seed` at `spp`.
using SceneAt = std::function<std::string(bool blurred, float s, int seed, int spp)>;

// A blur over the shutter [0, 0.5] is the average of instants over it: the blurred render
// against the mean of 16 sub-frame instants (midpoints), each side with K independent seeds so
// that the noise of their difference is measured, not assumed; in 4 x 4 blocks of the red
// channel of the main image and of the shadow layer (the scene is grey). Returns the ratio of
// the summed squared mean differences to their summed variance (near 1 without bias), and the
// same ratio for the instant at the shutter's opening (a test that can see the motion).
std::pair<double, double> blur_against_subframes(const SceneAt& scene_at) {
    const std::string dir = make_temp_dir("blur_subframes");
    constexpr int kSub = 16, kSpp = 256, kSeeds = 4;
    std::vector<Image> blurred, subframes;
    for (int seed = 11; seed < 11 + kSeeds; ++seed) {
        blurred.push_back(render_image(*scene_from_json(scene_at(true, 0, seed, kSpp), dir)));
        Image sum;
        for (int i = 0; i < kSub; ++i) {
            const float s = 0.5f * (float(i) + 0.5f) / kSub;
            Image one = render_image(
                *scene_from_json(scene_at(false, s, seed * 100 + i, kSpp / kSub), dir));
            if (sum.data.empty())
                sum = one;
            else
                for (size_t k = 0; k < sum.data.size(); ++k) sum.data[k] += one.data[k];
        }
        for (float& f : sum.data) f /= kSub;
        subframes.push_back(sum);
    }
    const Image opening =
        render_image(*scene_from_json(scene_at(false, 0, 99, kSpp * kSeeds), dir));
    const int w = blurred[0].width, h = blurred[0].height, nc = blurred[0].channels();
    std::vector<int> channels = {0};
    for (int c = 0; c < nc; ++c) {
        const std::string& name = blurred[0].channel_names[size_t(c)];
        if (name.rfind("shadow_", 0) == 0 && name.size() > 2 &&
            name.substr(name.size() - 2) == ".R")
            channels.push_back(c);
    }
    EXPECT_EQ(channels.size(), 2u);
    double d2 = 0, var = 0, opening_d2 = 0;
    for (int c : channels)
        for (int by = 0; by < h; by += 4)
            for (int bx = 0; bx < w; bx += 4) {
                auto block = [&](const Image& img) {
                    double v = 0;
                    for (int y = by; y < by + 4; ++y)
                        for (int x = bx; x < bx + 4; ++x) v += img.at(x, y, c) / 16.0;
                    return v;
                };
                std::vector<double> d;
                double ref = 0;
                for (int k = 0; k < kSeeds; ++k) {
                    d.push_back(block(blurred[size_t(k)]) - block(subframes[size_t(k)]));
                    ref += block(subframes[size_t(k)]) / kSeeds;
                }
                const MeanError me = mean_error(d);
                d2 += me.mean * me.mean;
                var += me.stderr_ * me.stderr_;
                const double od = block(opening) - ref;
                opening_d2 += od * od;
            }
    return {d2 / var, opening_d2 / var};
}

std::pair<double, double> blur_against_subframes(const std::string& vdb, Blur blur) {
    const bool light = blur == Blur::Light;
    return blur_against_subframes([&](bool blurred, float s, int seed, int spp) {
        return blob_scene(vdb, blurred ? blur : Blur::Instant, s, light, seed, spp);
    });
}

// Unbiased, the ratio is near 1: measured for the velocity blur over eight sets of seeds, 0.53
// to 1.26 (mean 0.98); 2 is the bound. The instant at the opening must be far off (~1000 for
// the blob, measured), or the test could not see motion at all.
TEST(MotionBlur, VelocityBlurOfABlobEqualsTheAverageOfSubFrameRenders) {
    const std::string dir = make_temp_dir("velocity_blur");
    // The density at p and time offset s reads p - v s: the blob stands at v s, as the instants
    // put it. The shutter is not centred, so the direction of the motion matters.
    const auto [ratio, opening] =
        blur_against_subframes(write_blob(dir, kBlobPerFrame * 24), Blur::Velocity);
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

TEST(MotionBlur, AMediumMovedByItsTransformEqualsTheAverageOfSubFrameRenders) {
    const std::string dir = make_temp_dir("transform_blur");
    const auto [ratio, opening] = blur_against_subframes(write_blob(dir, 0), Blur::Transform);
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

TEST(MotionBlur, AMovingPointLightEqualsTheAverageOfSubFrameRenders) {
    const std::string dir = make_temp_dir("light_blur");
    const auto [ratio, opening] = blur_against_subframes(write_blob(dir, 0), Blur::Light);
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

// A lamp (an emissive quad facing down) over a floor and a ball, the caster. Over the shutter
// [0, 0.5] of frame 1 it slides along x and grows: it is 0.25 wide at frame 1 and 0.75 at
// frame 2, so its triangles' areas change with time and light sampling must use the area at the
// path's time. It is hidden from the camera, as Blender's lights are: 16 instants of a sharp bright
// quad seen directly would be a staircase beside its continuous blur. It moves by a keyframed
// transform, or by one mesh file per motion step
// (`deform`: a deforming emitter, its object standing still); an instant places it at s.
enum class LampMotion { Transform, Deform };

// The lamp's transform at sub-frame time s (frames after frame 1), as a transform step list.
std::string lamp_transform(float s) {
    const float half = 0.125f + 0.25f * s, x = -0.8f + 2.4f * s;
    return R"([{"scale": [)" + std::to_string(half) + ", " + std::to_string(half) +
           R"(, 1]}, {"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [)" +
           std::to_string(x) + R"(, 1.4, 0.2]}])";
}

// The lamp as an OBJ in world space at sub-frame time s (the quad above, placed).
std::string write_lamp_obj(const std::string& dir, const std::string& name, float s) {
    const float half = 0.125f + 0.25f * s, x = -0.8f + 2.4f * s;
    std::ofstream f(dir + "/" + name);
    // The unit quad's corners scaled, turned +90 degrees about x (+z to -y: facing down).
    for (auto [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}})
        f << "v " << x + half * float(u) << " 1.4 " << 0.2f + half * float(v) << "\n";
    f << "f 1 2 3\nf 1 3 4\n";
    return dir + "/" + name;
}

std::string lamp_scene(const std::string& dir, bool blurred, LampMotion motion, float s, int seed,
                       int spp) {
    std::string lamp;
    if (!blurred) {
        lamp = R"("shape": {"type": "quad"}, "transform": )" + lamp_transform(s);
    } else if (motion == LampMotion::Transform) {
        lamp = R"("shape": {"type": "quad"}, "transform": {"keyframes": [{"frame": 1, "value": )" +
               lamp_transform(0) + R"(}, {"frame": 2, "value": )" + lamp_transform(1) + "}]}";
    } else {
        // Three motion steps over [0, 0.5]: at 0, 0.25 and 0.5 frames.
        const std::string f0 = write_lamp_obj(dir, "lamp0.obj", 0),
                          f1 = write_lamp_obj(dir, "lamp1.obj", 0.25f),
                          f2 = write_lamp_obj(dir, "lamp2.obj", 0.5f);
        lamp = R"("shape": {"type": "mesh", "file": ")" + f0 + R"(", "motion_files": [")" + f0 +
               R"(", ")" + f1 + R"(", ")" + f2 + R"("]})";
    }
    return R"({
      "render": {"resolution": [40, 24], "spp": )" +
           std::to_string(spp) + R"(, "max_depth": 3, "seed": )" + std::to_string(seed) +
           (blurred ? R"(, "shutter": [0, 0.5], "motion_steps": 3)" : "") + R"(},
      "camera": {"eye": [0, 1.2, 3.4], "target": [0, 0.4, 0], "fov": 40},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.7, 0.7, 0.7]},
         "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "ball", "shape": {"type": "sphere", "radius": 0.3, "center": [0, 0.3, 0]},
         "material": {"type": "diffuse", "albedo": [0.6, 0.6, 0.6]}},
        {"name": "lamp", )" +
           lamp + R"(, "material": {"type": "emission", "radiance": [30, 30, 30]},
         "visible_to_camera": false}],
      "lights": [{"type": "environment", "radiance": [0.05, 0.05, 0.05]}],
      "shadow_layers": {"casters": ["ball"]}
    })";
}

// A moving, growing area light: light sampling picks the point where the lamp is at the path's
// time with that time's density, and BSDF-sampled hits on it are weighted with the same
// density, so the blur equals the average of instants. With the frame's area instead, the
// lamp's direct light would be off by the ratio of its areas (up to 4x at the shutter's close).
TEST(MotionBlur, AMovingAndGrowingAreaLightEqualsTheAverageOfSubFrameRenders) {
    const std::string dir = make_temp_dir("area_light_blur");
    const auto [ratio, opening] = blur_against_subframes([&](bool b, float s, int seed, int spp) {
        return lamp_scene(dir, b, LampMotion::Transform, s, seed, spp);
    });
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

// The same motion given as one mesh per motion step (a deforming mesh, render.motion_steps 3):
// the step vertices are interpolated as Embree interpolates them, for rays and for light
// sampling alike.
TEST(MotionBlur, ADeformingEmitterEqualsTheAverageOfSubFrameRenders) {
    const std::string dir = make_temp_dir("deform_blur");
    const auto [ratio, opening] = blur_against_subframes([&](bool b, float s, int seed, int spp) {
        return lamp_scene(dir, b, LampMotion::Deform, s, seed, spp);
    });
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

// A smooth card turning about y within the shutter [0, 0.5], given as one OBJ (with vertex
// normals) per motion step: rays and shading normals both follow the step vertices and normals,
// interpolated linearly between steps. The instants are the same interpolation written out.
std::string write_card_obj(const std::string& dir, const std::string& name, float s) {
    // Steps at s = 0, 0.25, 0.5 turn the card by 0, 30 and 60 degrees; between steps the
    // vertices and normals move linearly, as the renderer interpolates them.
    auto at_step = [](int k, float x, float* px, float* pz, float* nx, float* nz) {
        const float a = float(k) * 0.5235988f, c = std::cos(a), sn = std::sin(a);
        *px = x * c, *pz = -x * sn;
        const float bend = x * 0.6f; // normals lean outwards: smooth shading matters
        const float lx = bend, lz = 1.0f, l = std::sqrt(lx * lx + lz * lz);
        *nx = (lx * c + lz * sn) / l, *nz = (-lx * sn + lz * c) / l;
    };
    const float f = std::min(s / 0.25f, 2.0f);
    const int k = std::min(int(f), 1);
    const float w = f - float(k);
    std::ofstream out(dir + "/" + name);
    const float xs[2] = {-0.5f, 0.5f};
    for (float y : {0.0f, 0.9f})
        for (float x : xs) {
            float p0x, p0z, n0x, n0z, p1x, p1z, n1x, n1z;
            at_step(k, x, &p0x, &p0z, &n0x, &n0z);
            at_step(k + 1, x, &p1x, &p1z, &n1x, &n1z);
            out << "v " << p0x + (p1x - p0x) * w << " " << y << " " << p0z + (p1z - p0z) * w
                << "\n";
            out << "vn " << n0x + (n1x - n0x) * w << " 0 " << n0z + (n1z - n0z) * w << "\n";
        }
    out << "f 1//1 2//2 4//4\nf 1//1 4//4 3//3\n";
    return dir + "/" + name;
}

std::string card_scene(const std::string& dir, bool blurred, float s, int seed, int spp) {
    std::string card;
    if (blurred) {
        const std::string f0 = write_card_obj(dir, "card0.obj", 0),
                          f1 = write_card_obj(dir, "card1.obj", 0.25f),
                          f2 = write_card_obj(dir, "card2.obj", 0.5f);
        card = R"({"type": "mesh", "file": ")" + f0 + R"(", "motion_files": [")" + f0 + R"(", ")" +
               f1 + R"(", ")" + f2 + R"("]})";
    } else {
        const std::string name = "card_at_" + std::to_string(int(s * 1e6)) + ".obj";
        card = R"({"type": "mesh", "file": ")" + write_card_obj(dir, name, s) + R"("})";
    }
    return R"({
      "render": {"resolution": [40, 24], "spp": )" +
           std::to_string(spp) + R"(, "max_depth": 2, "seed": )" + std::to_string(seed) +
           (blurred ? R"(, "shutter": [0, 0.5], "motion_steps": 3)" : "") + R"(},
      "camera": {"eye": [0, 0.6, 2.6], "target": [0, 0.45, 0], "fov": 40},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]},
         "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "card", "shape": )" +
           card + R"(, "material": {"type": "diffuse", "albedo": [0.8, 0.8, 0.8]}}],
      "lights": [{"type": "point", "position": [-1.2, 1.5, 1.8], "intensity": [6, 6, 6]}],
      "shadow_layers": {"casters": ["card"]}
    })";
}

TEST(MotionBlur, ADeformingSmoothMeshIsShadedWhereItIsAtThePathsTime) {
    const std::string dir = make_temp_dir("deform_shading");
    const auto [ratio, opening] = blur_against_subframes(
        [&](bool b, float s, int seed, int spp) { return card_scene(dir, b, s, seed, spp); });
    EXPECT_LT(ratio, 2.0);
    EXPECT_GT(opening, 50.0);
}

// A mesh's deformation steps must each be the same mesh; the count must be the motion steps'.
TEST(MotionBlur, DeformationStepsOfAnotherTopologyOrCountAreRefused) {
    const std::string dir = make_temp_dir("deform_errors");
    write_lamp_obj(dir, "a.obj", 0);
    {
        std::ofstream f(dir + "/tri.obj");
        f << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    }
    auto error_of = [&](const std::string& files) {
        try {
            scene_from_json(
                R"({"render": {"resolution": [8, 8], "shutter": [0, 0.5], "motion_steps": 3},
              "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
              "objects": [{"name": "m", "shape": {"type": "mesh", "file": "a.obj", "motion_files": )" +
                    files + R"(}, "material": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}}],
              "lights": [{"type": "point", "position": [0, 3, 3], "intensity": [1, 1, 1]}]})",
                dir);
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_EQ(error_of(R"(["a.obj", "a.obj", "a.obj"])"), "");
    EXPECT_NE(error_of(R"(["a.obj", "a.obj"])")
                  .find("objects[0].shape.motion_files: expected one mesh file per motion step "
                        "(render.motion_steps is 3), got 2"),
              std::string::npos)
        << error_of(R"(["a.obj", "a.obj"])");
    EXPECT_NE(error_of(R"(["a.obj", "tri.obj", "a.obj"])")
                  .find("objects[0].shape.motion_files[1]: a deformation step must have the "
                        "topology of 'file' (4 vertices, 2 triangles); this one has 3 vertices, "
                        "1 triangles"),
              std::string::npos)
        << error_of(R"(["a.obj", "tri.obj", "a.obj"])");
}

// An object whose `visible` is keyed off is absent on those frames: the frame renders as the
// scene without it, its caster's layer stays in the file, black, and booleans hold between
// keyframes (a fractional keyframe frame included).
TEST(MotionBlur, AnObjectHiddenOnAFrameIsAbsentAndItsLayerBlack) {
    auto scene = [](const std::string& ball_extra) {
        return R"({"render": {"resolution": [24, 16], "spp": 8, "seed": 3, "frames": [1, 4]},
          "camera": {"eye": [0, 1, 4], "target": [0, 0.3, 0]},
          "objects": [
            {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": [0.7, 0.7, 0.7]},
             "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
            {"name": "ball", "shape": {"type": "sphere", "radius": 0.4, "center": [0, 0.4, 0]},
             "material": {"type": "diffuse", "albedo": [0.8, 0.2, 0.1]})" +
               ball_extra + R"(}],
          "lights": [{"type": "point", "position": [1, 2, 1], "intensity": [8, 8, 8]},
                     {"name": "fill", "type": "point", "position": [-1, 2, 1], "intensity": [3, 3, 3],
                      "visible": {"keyframes": [{"frame": 1, "value": true}, {"frame": 2.5, "value": false}]}}],
          "shadow_layers": {"casters": ["ball"]}
        })";
    };
    const std::string keyed =
        R"(, "visible": {"keyframes": [{"frame": 1, "value": true}, {"frame": 2, "value": false},
                                       {"frame": 3, "value": true}]})";
    auto render_frame = [&](const std::string& extra, int frame) {
        LoadOptions lo;
        lo.frame = frame;
        return render_image(*load_scene_from_string(scene(extra), "hidden.json", ".", {}, lo));
    };
    const Image shown = render_frame(keyed, 1), hidden = render_frame(keyed, 2),
                again = render_frame(keyed, 4);
    const Image always = render_frame("", 1), never = render_frame(R"(, "visible": false)", 2);
    EXPECT_TRUE(shown.data == always.data) << "frame 1: the ball is there";
    EXPECT_TRUE(again.data == render_frame("", 4).data) << "frame 4: back (held from frame 3)";
    ASSERT_EQ(hidden.channel_names, shown.channel_names) << "the layer stays in the layout";
    EXPECT_TRUE(hidden.data == never.data);
    EXPECT_FALSE(hidden.data == shown.data);
    double layer = 0;
    for (size_t c = 0; c < hidden.channel_names.size(); ++c)
        if (hidden.channel_names[c].rfind("shadow_ball", 0) == 0)
            for (int y = 0; y < hidden.height; ++y)
                for (int x = 0; x < hidden.width; ++x) layer += std::fabs(hidden.at(x, y, int(c)));
    EXPECT_EQ(layer, 0.0) << "a hidden caster casts nothing";
}

TEST(MotionBlur, BadShuttersAreRefusedWithTheirPath) {
    auto error_of = [](const std::string& render, const std::string& extra_object) {
        try {
            scene_from_json(R"({"render": {"resolution": [8, 8])" + render + R"(},
              "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
              "objects": [{"name": "b", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": [0.5, 0.5, 0.5]}})" +
                            extra_object + R"(],
              "lights": [{"type": "point", "position": [0, 3, 3], "intensity": [1, 1, 1]}]})");
        } catch (const SceneError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(error_of(R"(, "shutter": [0.5, -0.5])", "")
                  .find("render.shutter: the shutter closes "
                        "before it opens"),
              std::string::npos);
    EXPECT_NE(error_of(R"(, "shutter": 0.5)", "").find("render.shutter: expected [open, close]"),
              std::string::npos);
    EXPECT_NE(error_of(R"(, "motion_steps": 1)", "").find("render.motion_steps"),
              std::string::npos);
    const std::string emitter = R"(, {"name": "lamp", "shape": {"type": "quad"},
        "material": {"type": "emission", "radiance": [1, 1, 1]},
        "transform": {"keyframes": [{"frame": 1, "value": {"translate": [0, 0, 0]}},
                                    {"frame": 2, "value": {"translate": [1, 0, 0]}}]}})";
    EXPECT_EQ(error_of(R"(, "shutter": [0, 0.5])", emitter), "") << "emitters may move";
    EXPECT_EQ(error_of("", emitter), "") << "a closed shutter: the emitter is where frame 1 has it";
}

} // namespace
} // namespace umbra::test
