// A contribution goes only to layers that exist: with 16 media casters on one line of sight and
// max_order 3, a path through all of them enumerates the subsets of at most three partial
// casters (697), not all 65,536, and never a layer beyond max_order or one a bootstrap pass
// disabled. The layers that do exist keep their values (the frame is the same, bit for bit,
// as the frame's layout dropped the rest before).
#include <gtest/gtest.h>

#include <bit>

#include "core/integrator/path_tracer.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

std::string sixteen_slabs(int max_order) {
    std::string objects, casters;
    for (int i = 0; i < 16; ++i) {
        objects += std::string(i ? "," : "") + R"({"name": "m)" + std::to_string(i) +
                   R"(", "medium": {"type": "homogeneous", "density": 0.05, "albedo": 0.8},
                   "transform": [{"scale": [2, 2, 0.05]}, {"translate": [0, 0, )" +
                   std::to_string(-0.2 * i) + "]}]}";
        casters += std::string(i ? "," : "") + "\"m" + std::to_string(i) + "\"";
    }
    return R"({"render": {"resolution": [8, 8], "spp": 4, "max_depth": 2},
        "camera": {"eye": [0, 0, 4], "target": [0, 0, 0], "fov": 10},
        "lights": [{"type": "environment", "radiance": 1}],
        "objects": [)" +
           objects + R"(], "shadow_layers": {"casters": [)" + casters +
           "], \"max_order\": " + std::to_string(max_order) + "}}";
}

TEST(LayerEnumeration, APathThroughSixteenCastersPushesOnlyLayersThatExist) {
    const auto scene = scene_from_json(sixteen_slabs(3));
    const LayerLayout& layout = scene->layer_layout;
    ASSERT_EQ(layout.num_layers(), 16 + 120 + 560);
    const PathTracer tracer(*scene);
    size_t traced = 0, contributions = 0, widest = 0;
    for (uint32_t s = 0; s < 64; ++s) {
        Sampler sampler({1, 1, 4, 4, s});
        Ray ray = scene->camera.generate_ray(4.5f, 4.5f, {0.5f, 0.5f});
        RenderStats stats;
        ContributionList out;
        tracer.trace(ray, sampler, stats, out);
        ++traced;
        contributions += out.size();
        size_t from_one_light = 0;
        for (const LayerContribution& c : out) {
            ASSERT_LE(std::popcount(c.mask), 3) << "a layer beyond max_order";
            ASSERT_GE(layout.index(c.mask), 0);
            ++from_one_light;
        }
        widest = std::max(widest, from_one_light);
    }
    // Seen through all sixteen slabs: the environment's light splits over the subsets of the
    // partial casters, at most 697 per light sample and never 65,536.
    EXPECT_GT(widest, 100u) << "the line of sight does not cross the slabs";
    EXPECT_LE(contributions, traced * 697 * 4);
}

TEST(LayerEnumeration, DisabledLayersGetNothingAndTheRestKeepTheirValues) {
    auto all = scene_from_json(sixteen_slabs(2));
    auto some = scene_from_json(sixteen_slabs(2));
    // Disable every layer of two casters containing m0.
    for (int i = 1; i < 16; ++i) some->shadow_layers.disabled_layers.push_back(1u | (1u << i));
    some->update_layer_layout();
    ASSERT_EQ(some->layer_layout.num_layers(), all->layer_layout.num_layers() - 15);
    const PathTracer tracer(*some);
    for (uint32_t s = 0; s < 16; ++s) {
        Sampler sampler({1, 1, 4, 4, s});
        RenderStats stats;
        ContributionList out;
        tracer.trace(some->camera.generate_ray(4.5f, 4.5f, {0.5f, 0.5f}), sampler, stats, out);
        for (const LayerContribution& c : out) ASSERT_GE(some->layer_layout.index(c.mask), 0);
    }
    const Image a = render_image(*all), b = render_image(*some);
    for (int i = 1; i <= some->layer_layout.num_layers(); ++i) {
        const uint32_t mask = some->layer_layout.mask(i);
        const int ja = LayerLayout::channel(all->layer_layout.index(mask)),
                  jb = LayerLayout::channel(i);
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x)
                for (int c = 0; c < 3; ++c)
                    ASSERT_EQ(a.at(x, y, ja + c), b.at(x, y, jb + c)) << "layer " << mask;
    }
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x)
            for (int c = 0; c < 4; ++c) ASSERT_EQ(a.at(x, y, c), b.at(x, y, c)) << "main image";
}

} // namespace
} // namespace umbra::test
