// One test per estimator fix of docs/estimator.md that an identity test does not already pin
// down: the shading-normal rule (§7), dropped NaN/inf samples (§6), scattering before the first
// catcher in the scattered AOVs (§5), environment transforms, grazing rays through
// mesh-bounded media. Each failed before its fix.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "core/io/exr_io.h"
#include "core/render/frame_output.h"
#include "core/job/frame_assembly.h"
#include "core/media/homogeneous_medium.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

using nlohmann::json;

// A low-poly sphere (or its upper part, open below) with smooth vertex normals: the shading
// normal differs from the facets' normals by up to half a facet's angle.
std::string write_low_poly_sphere(const std::string& dir, const std::string& name, int rings_kept) {
    const int seg = 8, rings = 6;
    std::ostringstream o;
    for (int r = 0; r <= rings; ++r)
        for (int s = 0; s < seg; ++s) {
            const double th = M_PI * r / rings, ph = 2 * M_PI * s / seg;
            const double x = std::sin(th) * std::cos(ph), y = std::cos(th),
                         z = std::sin(th) * std::sin(ph);
            o << "v " << x << " " << y << " " << z << "\nvn " << x << " " << y << " " << z << "\n";
        }
    auto id = [&](int r, int s) { return r * seg + (s % seg) + 1; };
    for (int r = 0; r < std::min(rings, rings_kept); ++r)
        for (int s = 0; s < seg; ++s) {
            const int a = id(r, s), b = id(r, s + 1), c = id(r + 1, s + 1), d = id(r + 1, s);
            o << "f " << a << "//" << a << " " << b << "//" << b << " " << c << "//" << c << "\n";
            o << "f " << a << "//" << a << " " << c << "//" << c << " " << d << "//" << d << "\n";
        }
    return write_file(dir, name, o.str());
}

// Mean image radiance (per channel) over `seeds` renders.
std::vector<std::vector<double>> channel_means(const std::string& doc, int seeds, int base) {
    std::vector<std::vector<double>> out(3);
    for (int k = 0; k < seeds; ++k) {
        auto scene = load_scene_from_string(doc, "strategies.json", ".");
        scene->settings.seed = uint64_t(base + k);
        const Image img = render_image(*scene);
        for (int c = 0; c < 3; ++c) {
            double s = 0;
            for (int y = 0; y < img.height; ++y)
                for (int x = 0; x < img.width; ++x) s += img.at(x, y, c);
            out[size_t(c)].push_back(s / (img.width * img.height));
        }
    }
    return out;
}

void expect_strategies_agree(const std::string& mesh, float light_scale) {
    json doc = json::parse(R"({
      "render": {"resolution": [24, 24], "spp": 256, "max_depth": 1},
      "camera": {"eye": [2.2, 1.0, 2.2], "target": [0, -0.1, 0], "fov": 45},
      "objects": [
        {"name": "ball", "shape": {"type": "mesh"}, "material": {"type": "diffuse", "albedo": [0.9, 0.6, 0.3]}},
        {"name": "lamp", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": [4, 5, 6]},
         "transform": [{"rotate": {"axis": [1, 0, 0], "angle": -90}}, {"translate": [0.6, -1.2, 0.3]}]}
      ]
    })");
    doc["objects"][0]["shape"]["file"] = mesh;
    doc["objects"][1]["transform"].insert(doc["objects"][1]["transform"].begin(),
                                          json{{"scale", light_scale}});
    // Radiance scaled so the two lamps deliver comparable power.
    for (auto& v : doc["objects"][1]["material"]["radiance"])
        v = double(v) / (light_scale * light_scale);
    json nee = doc, bsdf = doc;
    nee["render"]["direct_lighting"] = "light";
    bsdf["render"]["direct_lighting"] = "bsdf";
    const auto a = channel_means(nee.dump(), 8, 100), b = channel_means(bsdf.dump(), 8, 200);
    for (int c = 0; c < 3; ++c) {
        const MeanError ma = mean_error(a[size_t(c)]), mb = mean_error(b[size_t(c)]);
        const double se = std::hypot(ma.stderr_, mb.stderr_);
        EXPECT_NEAR(ma.mean, mb.mean, 4.5 * se)
            << mesh << " lamp scale " << light_scale << " channel " << c << ": light sampling "
            << ma.mean << " +- " << ma.stderr_ << ", BSDF sampling " << mb.mean << " +- "
            << mb.stderr_;
        EXPECT_LT(se, 0.02 * ma.mean) << "too noisy to tell";
    }
}

TEST(ShadingNormals, LightAndBsdfSamplingAgreeOnAClosedLowPolySphere) {
    const std::string dir = make_temp_dir("shading");
    const std::string mesh = write_low_poly_sphere(dir, "sphere.obj", 6);
    expect_strategies_agree(mesh, 0.3f);
    expect_strategies_agree(mesh, 3.0f);
}

TEST(ShadingNormals, LightAndBsdfSamplingAgreeOnAnOpenLowPolyShell) {
    // Open below: a BSDF-sampled direction below a facet can leave through the opening and reach
    // the lamp underneath, which light sampling never counts — unless one rule governs both.
    const std::string dir = make_temp_dir("shading");
    const std::string mesh = write_low_poly_sphere(dir, "shell.obj", 4);
    expect_strategies_agree(mesh, 0.3f);
    expect_strategies_agree(mesh, 3.0f);
}

TEST(InvalidSamples, LeaveTheirPixelsCountAndAreRecorded) {
    // Two emitters side by side seen head-on; the right one's radiance is made NaN after loading
    // (what a broken texture or shader would produce). A pixel straddling the edge keeps the mean
    // of its valid samples, all 1: it must be exactly 1, not the covered fraction.
    auto scene = scene_from_json(R"({
      "render": {"resolution": [16, 8], "spp": 16, "filter": {"type": "box"}},
      "camera": {"eye": [0, 0, 5], "target": [0, 0, 0], "fov": 20},
      "objects": [
        {"name": "left", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": 1},
         "transform": [{"scale": [1, 1, 1]}, {"translate": [-0.95, 0, 0]}]},
        {"name": "right", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": 1},
         "transform": [{"scale": [1, 1, 1]}, {"translate": [1.05, 0, 0]}]}
      ]
    })");
    const int right = scene->find_object("right");
    scene->lights[scene->objects[right].area_light].emission = Rgb(std::nanf(""));
    FrameOptions fo;
    fo.threads = 2;
    fo.tile_size = 4;
    const FrameBuffer fb = render_frame(*scene, fo);
    ASSERT_GT(fb.stats().invalid_samples, 0u);
    const Image img = fb.resolve(frame_channel_names(*scene));
    int straddling = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float v = img.at(x, y, 0);
            ASSERT_TRUE(std::isfinite(v));
            ASSERT_TRUE(v == 0.0f || v == 1.0f) << x << "," << y << ": " << v;
        }
    // The quads fill the view and meet at x = 0.05, inside column 8: its pixels have both kinds
    // of samples, and keep the value of the valid ones.
    for (int y = 0; y < img.height; ++y) straddling += img.at(8, y, 0) == 1.0f;
    EXPECT_EQ(straddling, img.height);
    EXPECT_EQ(img.at(9, 0, 0), 0.0f); // all samples dropped
    const auto [fx, fy] = fb.first_dropped_pixel();
    EXPECT_EQ(fx, 8);
    EXPECT_EQ(fy, 0);

    const std::string dir = make_temp_dir("invalid");
    testing::internal::CaptureStderr();
    write_assembled_frame(dir + "/f.exr", *scene, fb, 1.0, {});
    const std::string err = testing::internal::GetCapturedStderr();
    EXPECT_NE(err.find("NaN or infinite"), std::string::npos) << err;
    EXPECT_NE(err.find("first at pixel " + std::to_string(fx) + "," + std::to_string(fy)),
              std::string::npos)
        << err;
    const auto parts = read_exr(dir + "/f.exr");
    EXPECT_EQ(parts[0].attributes.at("umbra/invalid_samples"),
              std::to_string(fb.stats().invalid_samples));
}

TEST(InvalidSamples, FrameBufferDividesByValidSamplesOnly) {
    FrameBuffer fb(2, 1, 4);
    TileResult t;
    t.task = {1, 0, 0, 2, 1, 0, 4};
    t.sums = {4, 4, 4, 4, 3, 3, 3, 3}; // pixel 0: 4 valid samples of 1; pixel 1: 3 of 1
    t.layer_begin = {0, 0, 0};
    t.dropped = {{1, 1}};
    fb.merge(t);
    const Image img = fb.resolve({"R", "G", "B", "A"});
    EXPECT_EQ(img.at(0, 0, 0), 1.0f);
    EXPECT_EQ(img.at(1, 0, 0), 1.0f);
    t.dropped = {{1, 5}}; // more dropped samples than the task has
    EXPECT_THROW(fb.merge(t), std::invalid_argument);
}

TEST(ScatteredAov, CountsScatteringBeforeTheFirstCatcher) {
    // A lit fog caster in front of a black background; the floor, out of view, is the catcher.
    // Every bit of radiance in the fog's pixels comes from paths that scattered in the fog before
    // any catcher vertex, so the fog's scattered AOV equals the main image there.
    auto scene = scene_from_json(R"({
      "render": {"resolution": [16, 16], "spp": 8, "max_depth": 3, "filter": {"type": "box"}},
      "camera": {"eye": [0, 0, 4], "target": [0, 0, 0], "fov": 30},
      "objects": [
        {"name": "fog", "medium": {"type": "homogeneous", "density": 2, "albedo": [0.9, 0.7, 0.5]},
         "transform": {"scale": 0.6}},
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
         "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}, {"translate": [0, -3, 0]}]}
      ],
      "lights": [{"type": "point", "position": [2, 3, 2], "intensity": 20}],
      "shadow_layers": {"casters": ["fog"], "catchers": ["floor"], "aovs": ["scattered"]}
    })");
    const Image img = render_image(*scene);
    const int sc = scene->layer_layout.scattered_channel(0);
    ASSERT_GE(sc, 0);
    double main = 0;
    for (int c = 0; c < 3; ++c) {
        const float v = img.at(8, 8, c);
        main += v;
        EXPECT_FLOAT_EQ(img.at(8, 8, sc + c), v) << "channel " << c;
    }
    EXPECT_GT(main, 0.01);
}

TEST(Environment, TransformMustBeARotation) {
    const std::string dir = make_temp_dir("envxf");
    Image img;
    img.width = 8, img.height = 4;
    img.channel_names = {"R", "G", "B", "A"};
    img.data.assign(size_t(8) * 4 * 4, 1.0f);
    write_exr(dir + "/sky.exr", {{"rgba", &img, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, {}}});
    auto doc = [&](const std::string& xf) {
        return R"({"camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
                   "objects": [], "lights": [{"type": "environment", "file": "sky.exr", "transform": )" +
               xf + "}]}";
    };
    EXPECT_NO_THROW(scene_from_json(doc(R"({"rotate": {"axis": [0, 1, 0], "angle": 40}})"), dir));
    EXPECT_NO_THROW(scene_from_json(
        doc(R"([{"rotate": {"axis": [1, 0, 0], "angle": 10}}, {"scale": 2}])"), dir));
    try {
        scene_from_json(doc(R"({"scale": [1, 2, 1]})"), dir);
        FAIL() << "a non-uniform scale was accepted";
    } catch (const std::exception& e) {
        EXPECT_NE(std::string(e.what()).find("lights[0].transform"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("must be a rotation"), std::string::npos) << e.what();
    }
}

TEST(MeshBoundedMedium, GrazingRaysThroughEdgesAndVerticesKeepTheParity) {
    // An octahedron |x| + |y| + |z| <= 1: rays that touch it only at an edge or a vertex cross
    // nothing, and rays through it see exactly the analytic chord.
    TriangleMesh mesh;
    mesh.positions = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    mesh.indices = {0, 2, 4, 2, 1, 4, 1, 3, 4, 3, 0, 4, 2, 0, 5, 1, 2, 5, 3, 1, 5, 0, 3, 5};
    const float sigma = 0.7f;
    HomogeneousMeshMedium m(sigma, mesh);
    auto optical_depth = [&](const Ray& r, float tmax) {
        double tau = 0;
        MajorantLambda sum([&](const MajorantSegment& s) {
            tau += double(s.sigma_major) * (s.t1 - s.t0);
            return true;
        });
        m.march(r, 0, tmax, sum);
        return tau;
    };
    // Through the edge from (1,0,0) to (0,1,0) at its midpoint, and past the top vertex.
    EXPECT_EQ(optical_depth({{0.5f, 0.5f, -3}, {0, 0, 1}}, 100), 0.0);
    EXPECT_EQ(optical_depth({{-3, 0, 1}, {1, 0, 0}}, 100), 0.0);
    EXPECT_EQ(optical_depth({{0.25f, -3, 0.75f}, {0, 1, 0}}, 100), 0.0); // edge (1,0,0)-(0,0,1)
    // Through the middle along an axis: the chord is 2 (through the vertices at -1 and +1).
    EXPECT_NEAR(optical_depth({{0, 0, -3}, {0, 0, 1}}, 100), 2.0 * sigma, 1e-4);
    // Through a face: x = y = 0.25, the chord |z| <= 0.5.
    EXPECT_NEAR(optical_depth({{0.25f, 0.25f, -3}, {0, 0, 1}}, 100), 1.0 * sigma, 1e-4);
    // A ray starting inside and ending inside sees only its own length.
    EXPECT_NEAR(optical_depth({{0, 0, -0.5f}, {0, 0, 1}}, 0.6f), 0.6 * sigma, 1e-4);
}

} // namespace
} // namespace umbra::test
