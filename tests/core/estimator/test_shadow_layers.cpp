// The reference identities (docs/estimator.md §8), tested statistically with
// tests/core/estimator/identity_check.h: a shadow layer rendered in one pass equals the
// image-subtraction reference (inclusion-exclusion over "removed" and "black" standard renders).
// Coloured albedos and lights make R, G and B independent checks.
#include <gtest/gtest.h>

#include <cmath>

#include "core/render/frame_output.h"
#include "core/scene/scene_loader.h"
#include "tests/core/estimator/identity_check.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

constexpr int kSeeds = 8;

Image render_with(const std::string& json, const SceneEdits& edits, uint64_t seed) {
    auto scene = load_scene_from_string(json, "identity.json", ".", edits);
    scene->settings.seed = seed;
    return render_image(*scene, 2, 16);
}

// 2x2 regions x RGB of the part whose first channel is `ch`.
std::vector<double> region_means(const Image& img, int ch) {
    std::vector<double> out(12, 0.0);
    const int hw = img.width / 2, hh = img.height / 2;
    for (int y = 0; y < 2 * hh; ++y)
        for (int x = 0; x < 2 * hw; ++x)
            for (int c = 0; c < 3; ++c)
                out[((y / hh) * 2 + x / hw) * 3 + c] += img.at(x, y, ch + c);
    for (double& v : out) v /= double(hw) * hh;
    return out;
}

// The samples per pixel (16 seeds) each identity needs to see a 2% bias of its layer.
IdentityOptions spp(int n) {
    IdentityOptions o;
    o.spp = n;
    return o;
}

// A floor under an area light, seen from above; casters hover in between.
std::string stage(const std::string& casters_json) {
    return identity_stage(casters_json);
}

const std::string kSolid = R"(,
        {"name": "block", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": [0.3, 0.6, 0.5]},
         "transform": [{"scale": [0.3, 0.2, 0.3]}, {"translate": [0, 0.8, 0]}]})";
const std::string kFog = R"(,
        {"name": "fog", "medium": {"type": "homogeneous", "density": 2.5, "albedo": [0.8, 0.6, 0.4], "g": 0.3},
         "transform": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, 0.1]}]})";
const std::string kFog2 = R"(,
        {"name": "mist", "medium": {"type": "homogeneous", "density": 1.8, "albedo": [0.4, 0.5, 0.7]},
         "transform": [{"scale": [0.4, 0.35, 0.4]}, {"translate": [0.1, 1.0, -0.1]}]})";

TEST(ShadowLayers, SolidCasterMatchesRemovedMinusBlack) {
    expect_identity(stage(kSolid), {"block"}, "block",
                    {{+1, removed({"block"})}, {-1, removed({}, {"block"})}}, spp(128));
}

TEST(ShadowLayers, MediumCasterMatchesRemovedMinusBlack) {
    expect_identity(stage(kFog), {"fog"}, "fog",
                    {{+1, removed({"fog"})}, {-1, removed({}, {"fog"})}}, spp(128));
}

TEST(ShadowLayers, MutualShadowOfOverlappingMedia) {
    // S_{fog,mist} = R(both removed) - R(mist removed, fog black) - R(fog removed, mist black)
    //              + R(both black)
    expect_identity(stage(kFog + kFog2), {"fog", "mist"}, "fog,mist",
                    {{+1, removed({"fog", "mist"})},
                     {-1, removed({"mist"}, {"fog"})},
                     {-1, removed({"fog"}, {"mist"})},
                     {+1, removed({}, {"fog", "mist"})}},
                    spp(640));
}

TEST(ShadowLayers, MediumAndSolidTogether) {
    expect_identity(stage(kFog + kSolid), {"fog", "block"}, "block,fog",
                    {{+1, removed({"fog", "block"})},
                     {-1, removed({"block"}, {"fog"})},
                     {-1, removed({"fog"}, {"block"})},
                     {+1, removed({}, {"fog", "block"})}},
                    spp(800));
}

TEST(ShadowLayers, SingleLayersOfTwoCasters) {
    // With two casters, S_{fog} alone is R(fog removed) - R(fog black) with the block present.
    expect_identity(stage(kFog + kSolid), {"fog", "block"}, "fog",
                    {{+1, removed({"fog"})}, {-1, removed({}, {"fog"})}}, spp(1152));
}

TEST(ShadowLayers, IndirectShadowFromACasterLitOnlyByAReflector) {
    // A spot light shines up at a white panel; the floor sees only the panel's bounce light, so
    // the fog's shadow on the floor is purely indirect.
    const std::string json = R"({
      "render": {"resolution": [24, 24], "spp": 96, "max_depth": 4},
      "camera": {"eye": [0, 1.2, 3.5], "target": [0, 0.3, 0], "fov": 50},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": 0.8},
         "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "panel", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": 0.9},
         "transform": [{"scale": 1.5}, {"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [0, 2, 0]}]},
        {"name": "fog", "medium": {"type": "homogeneous", "density": 8, "albedo": [0.4, 0.5, 0.6]},
         "transform": [{"scale": [0.5, 0.25, 0.5]}, {"translate": [0, 0.6, 0]}]}
      ],
      "lights": [{"type": "spot", "position": [0, 1.5, 0], "target": [0, 2, 0], "intensity": 30,
                  "cone_angle": 60, "falloff_angle": 5}]
    })";
    expect_identity(json, {"fog"}, "fog", {{+1, removed({"fog"})}, {-1, removed({}, {"fog"})}},
                    spp(1792));
}

TEST(ShadowLayers, MainImageKeepsTheStandardExpectation) {
    // Identity 3 in its single-pass form: the layered render's main image is the image.
    const std::string json = stage(kFog + kSolid);
    SceneEdits layered;
    layered.override_casters = true;
    layered.casters = {"fog", "block"};
    std::vector<std::vector<double>> diffs(12);
    for (int k = 0; k < kSeeds; ++k) {
        const auto a = region_means(render_with(json, layered, 300 + k), 0);
        const auto b = region_means(render_with(json, removed({}), 400 + k), 0);
        for (int i = 0; i < 12; ++i) diffs[i].push_back(a[i] - b[i]);
    }
    for (int i = 0; i < 12; ++i) {
        const MeanError d = mean_error(diffs[i]);
        EXPECT_NEAR(d.mean, 0.0, 4.5 * d.stderr_ + 1e-6) << "region " << i / 3;
    }
}

TEST(ShadowLayers, LayersBeyondMaxOrderAreAbsentAndOthersUnchanged) {
    SceneEdits e;
    e.override_casters = true;
    e.casters = {"fog", "mist", "block"};
    auto full = load_scene_from_string(stage(kFog + kFog2 + kSolid), "t.json", ".", e);
    EXPECT_EQ(full->layer_layout.num_layers(), 7);
    auto json = nlohmann::json::parse(stage(kFog + kFog2 + kSolid));
    json["shadow_layers"] = {{"max_order", 1}};
    auto limited = load_scene_from_string(json.dump(), "t.json", ".", e);
    EXPECT_EQ(limited->layer_layout.num_layers(), 3);
    full->settings.spp = limited->settings.spp = 4;
    const Image a = render_image(*full), b = render_image(*limited);
    // Same seed, same paths: the main image and the first-order layers are bit-identical.
    for (const char* layer : {"fog", "mist", "block"}) {
        const int ca = layer_channel(*full, layer), cb = layer_channel(*limited, layer);
        ASSERT_GE(ca, 0);
        ASSERT_GE(cb, 0);
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x) ASSERT_EQ(a.at(x, y, ca), b.at(x, y, cb));
    }
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) ASSERT_EQ(a.at(x, y, 0), b.at(x, y, 0));
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

TEST(ShadowLayers, EmissiveCasterIsRemovedWithItsLight) {
    // The lamp itself is the caster: a path that skips it must not gather its light either.
    auto doc = nlohmann::json::parse(stage(kSolid));
    // The lamp hangs in view, between the camera and the floor, under a point light.
    doc["objects"][1]["transform"][2]["translate"] = {0.0, 2.0, 0.6};
    doc["lights"] = nlohmann::json::parse(
        R"([{"type": "point", "position": [0.1, 3.0, 0.7], "intensity": 10}])");
    expect_identity(doc.dump(), {"lamp"}, "lamp",
                    {{+1, removed({"lamp"})}, {-1, removed({}, {"lamp"})}}, spp(128));
}

TEST(ShadowLayers, AlphaCountsSkippedCasters) {
    // A caster sphere against an empty background: every sample that meets it is coverage, the
    // skipped half included.
    auto scene = load_scene_from_string(R"({
      "render": {"resolution": [16, 16], "spp": 8, "filter": {"type": "box"}},
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0], "fov": 60},
      "objects": [{"name": "ball", "shape": {"type": "sphere", "radius": 1}, "material": {"type": "diffuse"}},
                  {"name": "fog", "medium": {"type": "homogeneous", "density": 50, "albedo": 0.5},
                   "transform": {"scale": 0.3}}],
      "lights": [{"type": "point", "position": [0, 3, 3], "intensity": 5}],
      "shadow_layers": {"casters": ["ball", "fog"]}
    })",
                                        "alpha.json", ".");
    const Image img = render_image(*scene);
    EXPECT_EQ(img.at(8, 8, 3), 1.0f); // the centre sees the ball (and the fog inside it)
    EXPECT_EQ(img.at(0, 0, 3), 0.0f); // the corner sees nothing
}

// The main image's per-pixel variance across kSeeds seeds (mean over pixels and RGB) of the
// stage with a fog and a block in view, both casters, under `events` (docs/estimator.md §2.2);
// "none": the standard render, no casters.
double main_image_variance(const std::string& events) {
    auto doc = nlohmann::json::parse(stage(kFog + kSolid));
    doc["render"]["spp"] = 8;
    doc["render"]["resolution"] = {32, 32};
    // Equiangular sampling serves media that are no casters only: off, so that the standard
    // render's fog is sampled as the casters' is.
    doc["render"]["medium_light_sampling"] = "distance";
    SceneEdits e;
    e.override_casters = true;
    if (events != "none") {
        e.casters = {"fog", "block"};
        doc["shadow_layers"]["caster_events"] = events;
    }
    std::vector<Image> images;
    for (int k = 0; k < kSeeds; ++k) images.push_back(render_with(doc.dump(), e, 500 + k));
    return per_pixel_variance(images);
}

TEST(ShadowLayers, CasterEventsKeepTheMainImageNearlyAsCleanAsTheStandardRender) {
    const double none = main_image_variance("none");
    const double choose = main_image_variance("choose");
    const double split = main_image_variance("split");
    const double light_first = main_image_variance("light_first");
    const double automatic = main_image_variance("auto");
    std::printf("main-image variance: standard %g, choose %g, light_first %g, split %g, auto %g\n",
                none, choose, light_first, split, automatic);
    // Choosing (the paper's strategy) doubles the weight of what the camera sees of a caster
    // half of the time: clearly noisier. This is what the others are measured against.
    EXPECT_GT(choose, 1.5 * none);
    // Split: the unskipped path is the standard render's, so only float rounding separates
    // the two (the same seeds, the same dimensions).
    EXPECT_NEAR(split / none, 1.0, 0.05);
    // Light first: what the camera sees directly lit is counted once, with weight 1.
    EXPECT_LT(light_first, 0.5 * choose);
    // Auto splits at the fog and takes the light first at the block.
    EXPECT_LT(automatic, 0.8 * light_first);
}

} // namespace
} // namespace umbra::test
