// White furnace tests: in a uniform environment of radiance 1, a non-absorbing object (surface or
// medium) must look exactly like the environment. Any error in BSDF/phase sampling weights, MIS
// or next-event estimation shows up as a deviation from 1.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/test_support.h"

namespace umbra::test {
namespace {

std::string furnace_scene(const std::string& object) {
    return R"({
      "render": {"resolution": [32, 32], "spp": 16, "max_depth": 256, "seed": 3},
      "camera": {"eye": [0, 0, 4], "target": [0, 0, 0], "fov": 30},
      "objects": [)" +
           object + R"(],
      "lights": [{"type": "environment", "radiance": 1}]
    })";
}

void expect_unit_image(const Image& img) {
    std::vector<double> v;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            for (int c = 0; c < 3; ++c) v.push_back(img.at(x, y, c));
    const MeanError m = mean_error(v);
    // Pixels are independent, so the mean over them has this standard error.
    EXPECT_NEAR(m.mean, 1.0, 4 * m.stderr_ + 1e-4) << "stderr " << m.stderr_;
    EXPECT_LT(m.stderr_, 0.02);
}

TEST(Furnace, DiffuseSphereAlbedoOne) {
    auto scene = scene_from_json(furnace_scene(
        R"({"name": "ball", "shape": {"type": "sphere", "radius": 1}, "material": {"type": "diffuse", "albedo": 1}})"));
    expect_unit_image(render_image(*scene));
}

// With a sphere and a fog as shadow casters, the main image is still the standard render's, so
// it must still be 1 everywhere, whichever way a path goes on at its caster events
// (docs/estimator.md §2.2): a wrong weight on a branch that feeds the main image shows here.
TEST(Furnace, MainImageWithCastersUnderEveryCasterEventStrategy) {
    for (const char* events : {"auto", "light_first", "split", "choose"}) {
        std::string json = furnace_scene(
            R"({"name": "ball", "shape": {"type": "sphere", "radius": 0.6}, "material": {"type": "diffuse", "albedo": 1},
                "transform": {"translate": [-0.5, 0, 0]}},
               {"name": "fog", "medium": {"type": "homogeneous", "density": 3, "albedo": 1, "g": 0.3},
                "transform": [{"scale": 0.6}, {"translate": [0.5, 0.2, 0.3]}]})");
        auto doc = nlohmann::json::parse(json);
        doc["render"]["spp"] = 64;
        doc["shadow_layers"] = {{"casters", {"ball", "fog"}}, {"caster_events", events}};
        const Image img = render_image(*scene_from_json(doc.dump()));
        std::vector<double> v;
        for (int i = 0; i < img.width * img.height; ++i)
            for (int c = 0; c < 3; ++c)
                v.push_back(img.data[size_t(img.channels()) * size_t(i) + size_t(c)]);
        const MeanError m = mean_error(v);
        EXPECT_NEAR(m.mean, 1.0, 4 * m.stderr_ + 1e-4) << events << ", stderr " << m.stderr_;
        EXPECT_LT(m.stderr_, 0.003) << events;
    }
}

TEST(Furnace, HomogeneousMediumAlbedoOne) {
    auto scene = scene_from_json(furnace_scene(
        R"({"name": "fog", "medium": {"type": "homogeneous", "density": 2, "albedo": 1, "g": 0.5}})"));
    expect_unit_image(render_image(*scene));
}

// Energy-compensated rough interfaces (core/materials/lobes.h) vanish within 1%: the mean over
// the image must be that close to 1, and the render precise enough (stderr < 0.25%) for a 1%
// loss to fail it. Without compensation a white conductor at roughness 1 loses about 10%.
void expect_invisible(const std::string& material, int spp = 16) {
    std::string scene = furnace_scene(
        R"({"name": "ball", "shape": {"type": "sphere"}, "material": )" + material + "}");
    const std::string key = R"("spp": 16)";
    scene.replace(scene.find(key), key.size(), "\"spp\": " + std::to_string(spp));
    const Image img = render_image(*scene_from_json(scene));
    std::vector<double> v;
    for (int i = 0; i < img.width * img.height; ++i)
        for (int c = 0; c < 3; ++c) v.push_back(img.data[4 * size_t(i) + size_t(c)]);
    const MeanError m = mean_error(v);
    EXPECT_NEAR(m.mean, 1.0, 0.01) << material << " stderr " << m.stderr_;
    EXPECT_LT(m.stderr_, 0.0025) << material;
}

TEST(Furnace, RoughConductorsWhite) {
    for (const char* r : {"0.2", "0.6", "1"})
        expect_invisible(std::string(R"({"type": "conductor", "albedo": 1, "roughness": )") + r +
                         "}");
}

TEST(Furnace, RoughDielectrics) {
    for (const char* r : {"0.3", "0.8"})
        expect_invisible(
            std::string(R"({"type": "dielectric", "ior": 1.5, "roughness": )") + r + "}", 64);
}

TEST(Furnace, PrincipledWhiteMetalAndGlass) {
    expect_invisible(R"({"type": "principled", "base_color": 1, "metallic": 1, "roughness": 0.8})");
    expect_invisible(
        R"({"type": "principled", "base_color": 1, "transmission": 1, "roughness": 0.6, "ior": 1.45})",
        32);
}

TEST(Furnace, PrincipledPlasticAddsItsLayersAsCycles) {
    // Cycles 3.4 adds the specular layer to a full-strength diffuse, so a white plastic returns
    // a few percent more than it receives (Burley's diffuse adds its retro-reflection too);
    // Umbra keeps that, for the Blender round trip's sake (docs/scene-format.md).
    const Image img = render_image(*scene_from_json(furnace_scene(
        R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "principled", "base_color": 1, "roughness": 0.5}})")));
    std::vector<double> v;
    for (int i = 0; i < img.width * img.height; ++i) v.push_back(img.data[4 * size_t(i) + 1]);
    const MeanError m = mean_error(v);
    EXPECT_GT(m.mean, 1.02) << "layers scaled, not added";
    EXPECT_LT(m.mean, 1.15);
}

TEST(Furnace, ThinSheetAndAlphaCutOut) {
    expect_invisible(R"({"type": "dielectric", "thin": true, "ior": 1.5})");
    expect_invisible(R"({"type": "diffuse", "albedo": 1, "alpha": 0.5})");
}

TEST(Furnace, GlassSphere) {
    auto scene = scene_from_json(furnace_scene(
        R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "glass", "ior": 1.5}})"));
    expect_unit_image(render_image(*scene));
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

TEST(Furnace, MirrorAlbedoOne) {
    auto scene = scene_from_json(furnace_scene(
        R"({"name": "ball", "shape": {"type": "sphere"}, "material": {"type": "conductor", "albedo": 1, "roughness": 0}})"));
    expect_unit_image(render_image(*scene));
}

TEST(Furnace, MeshBoundedMediumAlbedoOne) {
    // A closed box mesh bounding the medium: the boundary crossings must neither lose nor add
    // energy.
    const std::string dir = make_temp_dir("furnace");
    write_file(dir, "cube.obj", R"(v -1 -1 -1
v 1 -1 -1
v 1 1 -1
v -1 1 -1
v -1 -1 1
v 1 -1 1
v 1 1 1
v -1 1 1
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)");
    auto scene = scene_from_json(
        furnace_scene(
            R"({"name": "fog", "medium": {"type": "homogeneous", "density": 3, "albedo": 1,
                       "bounds": {"type": "mesh", "file": "cube.obj"}}, "transform": {"rotate": {"axis": [1, 1, 0], "angle": 30}}})"),
        dir);
    expect_unit_image(render_image(*scene));
}

} // namespace
} // namespace umbra::test
