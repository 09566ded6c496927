// docs/estimator.md §5 and §8 beyond identity 1: the balance identity (2) with the scattered AOV,
// catchers, no-self-shadow, pruning with and without a bootstrap pass, and the shadow-ratio AOV.
#include <gtest/gtest.h>

#include <cmath>

#include "core/io/exr_io.h"
#include "core/render/frame_output.h"
#include "core/render/bootstrap.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

using nlohmann::json;

std::unique_ptr<Scene> load(const json& doc, std::vector<std::string> casters = {},
                            std::vector<std::string> remove = {}) {
    SceneEdits e;
    e.override_casters = true;
    e.casters = std::move(casters);
    e.remove = std::move(remove);
    return load_scene_from_string(doc.dump(), "controls.json", ".", e);
}

json stage() {
    return json::parse(R"({
      "render": {"resolution": [24, 24], "spp": 64, "max_depth": 6},
      "camera": {"eye": [0, 4, 2.5], "target": [0, 0, 0], "fov": 45},
      "objects": [
        {"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse", "albedo": 0.7},
         "transform": [{"scale": 2}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
        {"name": "lamp", "shape": {"type": "quad"}, "material": {"type": "emission", "radiance": 8},
         "transform": [{"scale": 0.5}, {"rotate": {"axis": [1, 0, 0], "angle": 90}}, {"translate": [0.4, 2.5, -0.3]}]},
        {"name": "block", "shape": {"type": "box"}, "material": {"type": "diffuse", "albedo": 0.5},
         "transform": [{"scale": [0.3, 0.2, 0.3]}, {"translate": [0, 0.8, 0]}]},
        {"name": "fog", "medium": {"type": "homogeneous", "density": 2.5, "albedo": 0.7, "g": 0.3},
         "transform": [{"scale": [0.45, 0.3, 0.45]}, {"translate": [-0.3, 0.9, 0.1]}]},
        {"name": "mist", "medium": {"type": "homogeneous", "density": 1.8, "albedo": 0.5},
         "transform": [{"scale": [0.4, 0.35, 0.4]}, {"translate": [0.1, 1.0, -0.1]}]}
      ]
    })");
}

double region_mean(const Image& img, int ch, int c, int region) {
    const int hw = img.width / 2, hh = img.height / 2, x0 = (region % 2) * hw,
              y0 = (region / 2) * hh;
    double s = 0;
    for (int y = y0; y < y0 + hh; ++y)
        for (int x = x0; x < x0 + hw; ++x) s += img.at(x, y, ch + c);
    return s / double(hw * hh);
}

TEST(ShadowControls, BalanceIdentityWithThreeCasters) {
    // Identity 2: sum over all caster sets C of S_C (C = {} is I) minus G, the scattered light
    // of every caster, equals the render with all casters removed.
    json doc = stage();
    doc["shadow_layers"] = {{"aovs", {"scattered"}}};
    std::vector<std::vector<double>> diffs(12);
    std::vector<double> g_values;
    for (int k = 0; k < 8; ++k) {
        auto layered = load(doc, {"fog", "mist", "block"});
        ASSERT_EQ(layered->layer_layout.num_layers(), 7);
        layered->settings.seed = 500 + k;
        const Image a = render_image(*layered);
        auto ref = load(stage(), {}, {"fog", "mist", "block"});
        ref->settings.seed = 600 + k;
        const Image b = render_image(*ref);
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 3; ++c) {
                double sum = region_mean(a, 0, c, r);
                for (int i = 1; i <= 7; ++i) sum += region_mean(a, LayerLayout::channel(i), c, r);
                const double g =
                    region_mean(a, layered->layer_layout.scattered_all_channel(), c, r);
                diffs[r * 3 + c].push_back(sum - g - region_mean(b, 0, c, r));
                g_values.push_back(g);
            }
    }
    for (int i = 0; i < 12; ++i) {
        const MeanError d = mean_error(diffs[i]);
        EXPECT_NEAR(d.mean, 0.0, 4.5 * d.stderr_ + 1e-6)
            << "region " << i / 3 << " channel " << i % 3;
    }
    EXPECT_GT(mean_error(g_values).mean, 1e-3); // G is not trivially zero
}

TEST(ShadowControls, ScatteredLayerOfOneCasterIsJMinusIMinusS) {
    // For one caster G is its scattered layer: J = I + S - scattered, J = R(caster removed).
    json doc = stage();
    doc["shadow_layers"] = {{"aovs", {"scattered"}}};
    std::vector<std::vector<double>> diffs(12);
    for (int k = 0; k < 8; ++k) {
        auto layered = load(doc, {"fog"});
        layered->settings.seed = 700 + k;
        const Image a = render_image(*layered);
        auto ref = load(stage(), {}, {"fog"});
        ref->settings.seed = 800 + k;
        const Image b = render_image(*ref);
        for (int r = 0; r < 4; ++r)
            for (int c = 0; c < 3; ++c)
                diffs[r * 3 + c].push_back(
                    region_mean(a, 0, c, r) + region_mean(a, 4, c, r) -
                    region_mean(a, layered->layer_layout.scattered_channel(0), c, r) -
                    region_mean(b, 0, c, r));
    }
    for (int i = 0; i < 12; ++i) {
        const MeanError d = mean_error(diffs[i]);
        EXPECT_NEAR(d.mean, 0.0, 4.5 * d.stderr_ + 1e-6) << "region " << i / 3;
    }
}

TEST(ShadowControls, CatchersConfineLayersToCatcherSurfaces) {
    // A back wall beside the floor; only the floor catches. With direct light only, a pixel whose
    // camera ray meets the wall never reaches a catcher vertex: its layer is exactly zero.
    json doc = stage();
    doc["render"]["max_depth"] = 1;
    doc["render"]["filter"] = {{"type", "box"}};
    doc["camera"] = {{"eye", {0, 1.6, 3.2}}, {"target", {0, 0.6, 0}}, {"fov", 55}};
    doc["objects"].push_back(json::parse(R"({"name": "wall", "shape": {"type": "quad"},
        "material": {"type": "diffuse", "albedo": 0.7}, "transform": [{"scale": 2}, {"translate": [0, 1, -1.2]}]})"));
    doc["objects"][1]["transform"][2]["translate"] = {0.2, 2.2,
                                                      1.2}; // light in front: shadow on the wall
    json with_catchers = doc;
    with_catchers["shadow_layers"] = {{"catchers", {"floor"}}};
    auto scene = load(with_catchers, {"block"});
    auto sensor = load(doc, {"block"});
    const Image a = render_image(*scene), b = render_image(*sensor);
    const int wall = scene->find_object("wall"), floor = scene->find_object("floor");
    int wall_pixels = 0, floor_pixels = 0;
    double wall_sensor = 0, floor_layer = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            // Classify by the pixel's corners and centre: all must hit the same object.
            int obj = -2;
            bool same = true;
            for (auto [dx, dy] :
                 {std::pair{0.5f, 0.5f}, {0.f, 0.f}, {1.f, 0.f}, {0.f, 1.f}, {1.f, 1.f}}) {
                const Ray r = scene->camera.generate_ray(x + dx, y + dy, {0.5f, 0.5f});
                SurfaceHit h;
                const int o = scene->accel->intersect(r, 0, kInfinity, &h) ? h.object : -1;
                same &= obj == -2 || obj == o;
                obj = o;
            }
            if (!same) continue;
            if (obj == wall) {
                ++wall_pixels;
                for (int c = 0; c < 3; ++c) EXPECT_EQ(a.at(x, y, 4 + c), 0.0f) << x << "," << y;
                wall_sensor += b.at(x, y, 4);
            } else if (obj == floor) {
                ++floor_pixels;
                floor_layer += a.at(x, y, 4);
            }
        }
    EXPECT_GT(wall_pixels, 20);
    EXPECT_GT(floor_pixels, 20);
    EXPECT_GT(floor_layer, 0.0); // the floor catches the block's shadow
    EXPECT_GT(wall_sensor, 0.0); // without catchers the wall shows it too: the test has teeth
}

TEST(ShadowControls, NoSelfShadowRemovesAMediumsShadowOnItself) {
    // A lit fog ball in empty space that is its own catcher: every contribution comes from paths
    // whose first catcher vertex is in the fog, so without self-shadowing its layer is exactly
    // zero; with it, the fog's shadow on itself shows. (Under the sensor measure a medium never
    // shadows itself: a collision in a FRESH caster is a skip/interact choice.)
    json doc = json::parse(R"({
      "render": {"resolution": [16, 16], "spp": 16, "max_depth": 4},
      "camera": {"eye": [0, 0, 4], "target": [0, 0, 0], "fov": 35},
      "objects": [{"name": "fog", "medium": {"type": "homogeneous", "density": 3, "albedo": 0.8}}],
      "lights": [{"type": "point", "position": [2, 3, 2], "intensity": 20}]
    })");
    doc["shadow_layers"] = {{"catchers", {"fog"}}};
    json off = doc;
    off["shadow_layers"]["no_self_shadow"] = {"fog"};
    auto with_self = load(doc, {"fog"}), without = load(off, {"fog"});
    const Image a = render_image(*with_self), b = render_image(*without);
    double layer_on = 0;
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) {
            layer_on += a.at(x, y, 4);
            for (int c = 0; c < 3; ++c) {
                ASSERT_EQ(b.at(x, y, 4 + c), 0.0f);
                ASSERT_EQ(a.at(x, y, c), b.at(x, y, c)); // the main image is untouched
            }
        }
    EXPECT_GT(layer_on, 0.1);
}

TEST(ShadowControls, NegligibleLayersArePrunedAndListed) {
    // "far" sits behind the camera: its shadow is nowhere in view.
    json doc = stage();
    doc["objects"].push_back(json::parse(R"({"name": "far", "shape": {"type": "box"},
        "material": {"type": "diffuse"}, "transform": [{"scale": 0.1}, {"translate": [0, 6, 6]}]})"));
    doc["shadow_layers"] = {{"prune_threshold", 1e-4}};
    auto scene = load(doc, {"block", "far"});
    scene->settings.spp = 8;
    ASSERT_EQ(scene->layer_layout.num_layers(), 3);
    const Image img = render_image(*scene);
    const std::string dir = make_temp_dir("prune");
    write_frame_exr(dir + "/f.exr", *scene, img, {});
    const auto parts = read_exr(dir + "/f.exr");
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[1].attributes.at("umbra/casters"), "block");
    EXPECT_EQ(parts[0].attributes.at("umbra/pruned_layers"), "far;block,far");

    // With a bootstrap pass the pruned layers are never computed.
    doc["shadow_layers"]["bootstrap_spp"] = 2;
    auto boot = load(doc, {"block", "far"});
    EXPECT_EQ(bootstrap_prune_layers(*boot, 2), 2);
    EXPECT_EQ(boot->layer_layout.num_layers(), 1);
    EXPECT_EQ(boot->layer_layout.index(1), 1);  // {block}
    EXPECT_EQ(boot->layer_layout.index(2), -1); // {far}
    const Image bi = render_image(*boot);
    EXPECT_EQ(bi.channels(), 4 + 3);
}

TEST(ShadowControls, ShadowRatioAovIsIOverIPlusS) {
    json doc = stage();
    doc["shadow_layers"] = {{"aovs", {"shadow_ratio", "zero_radiance"}}};
    auto scene = load(doc, {"block"});
    scene->settings.spp = 8;
    FrameOptions fo;
    fo.threads = 2;
    const FrameBuffer fb = render_frame(*scene, fo);
    const Image img = fb.resolve(frame_channel_names(*scene));
    const std::string dir = make_temp_dir("ratio");
    write_frame_exr(dir + "/f.exr", *scene, img, {});
    const auto parts = read_exr(dir + "/f.exr");
    ASSERT_EQ(parts.size(), 4u); // rgba, shadow_block, ratio_block, zero_radiance
    EXPECT_EQ(parts[2].name, "ratio_block");
    EXPECT_EQ(parts[2].attributes.at("umbra/aov"), "shadow_ratio");
    EXPECT_EQ(parts[3].name, "zero_radiance");
    double min_ratio = 1, zero_samples = 0;
    int background = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const double I = img.at(x, y, 0), S = img.at(x, y, 4);
            const double expect = I + S > 0 ? I / (I + S) : 1.0;
            ASSERT_NEAR(parts[2].image.at(x, y, 2), expect, 1e-6); // channel R (sorted B, G, R)
            min_ratio = std::min(min_ratio, expect);
            // The share of the pixel's 8 samples that carried nothing: a multiple of 1/8, all
            // of them where the camera sees only the black background.
            const float z = parts[3].image.at(x, y, 0);
            ASSERT_EQ(z * 8, std::round(z * 8)) << x << "," << y;
            zero_samples += z * 8;
            if (I == 0 && S == 0) {
                ASSERT_EQ(z, 1.0f) << x << "," << y;
                ++background;
            } else {
                ASSERT_LT(z, 1.0f) << x << "," << y;
            }
        }
    EXPECT_LT(min_ratio, 0.9); // the block's shadow is in view
    EXPECT_GT(background, 0);  // the floor does not fill the view
    // Per pixel, the shares add up to the frame's count of zero-radiance paths.
    EXPECT_EQ(zero_samples, double(fb.stats().zero_radiance_paths));
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

TEST(ShadowControls, SplitsByLightAndDirectIndirectSumToTheUnsplitLayer) {
    // Same seed and paths: the splits of a layer partition its contributions, so they add up to
    // the unsplit layer (up to float rounding), and each split is tagged.
    json doc = stage();
    doc["lights"] = json::parse(
        R"([{"name": "sun", "type": "directional", "direction": [0.3, -1, 0.2], "irradiance": 1.5}])");
    auto whole = load(doc, {"block", "fog"});
    json split = doc;
    split["shadow_layers"] = {{"split", {"light", "direct_indirect"}}};
    auto parts = load(split, {"block", "fog"});
    ASSERT_EQ(parts->split_names.size(), 4u); // (sun, lamp) x (direct, indirect)
    ASSERT_EQ(parts->layer_layout.num_layers(), 3 * 4);
    whole->settings.spp = parts->settings.spp = 8;
    const Image a = render_image(*whole), b = render_image(*parts);
    double direct = 0, indirect = 0;
    for (int li = 1; li <= 3; ++li) {
        const uint32_t mask = whole->layer_layout.mask(li);
        for (int y = 0; y < a.height; ++y)
            for (int x = 0; x < a.width; ++x)
                for (int c = 0; c < 3; ++c) {
                    double sum = 0;
                    for (int sp = 0; sp < 4; ++sp) {
                        const double v = b.at(
                            x, y, LayerLayout::channel(parts->layer_layout.index(mask, sp)) + c);
                        sum += v;
                        (sp % 2 ? indirect : direct) += v;
                    }
                    ASSERT_NEAR(sum, a.at(x, y, LayerLayout::channel(li) + c), 1e-4 * (1 + sum));
                }
    }
    for (int y = 0; y < a.height; ++y)
        for (int x = 0; x < a.width; ++x) ASSERT_EQ(a.at(x, y, 0), b.at(x, y, 0)); // main unsplit
    EXPECT_GT(direct, 0.0);
    EXPECT_GT(indirect, 0.0);
    const auto names = layer_part_names(*parts);
    EXPECT_EQ(names[0], "shadow_block__sun_direct"); // lights: listed ones, then area lights
    EXPECT_EQ(names[3], "shadow_block__lamp_indirect");
}

} // namespace
} // namespace umbra::test
