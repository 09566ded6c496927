// A 1023-layer frame (N = 10 casters) through the EXR writer and back with OpenEXR: every part
// present, named, tagged with its caster set, with the same windows and the right pixels.
#include <gtest/gtest.h>

#include <bit>
#include <set>

#include "core/io/exr_io.h"
#include "core/render/frame_output.h"
#include "core/scene/scene_loader.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

TEST(LayeredExr, TenCastersGive1023TaggedPartsThatRoundTrip) {
    std::string objects, casters;
    for (int i = 0; i < 10; ++i) {
        objects +=
            std::string(i ? "," : "") + R"({"name": "piece)" + std::to_string(i) +
            R"(", "shape": {"type": "box"}, "material": {"type": "diffuse"}, "transform": {"translate": [)" +
            std::to_string(3 * i) + ", 0, 0]}}";
        casters += std::string(i ? "," : "") + "\"piece" + std::to_string(i) + "\"";
    }
    auto scene = scene_from_json(R"({"render": {"resolution": [6, 4]},
        "camera": {"eye": [0, 0, 5], "target": [0, 0, 0]},
        "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 1}],
        "objects": [)" + objects +
                                 R"(], "shadow_layers": {"casters": [)" + casters + "]}}");
    ASSERT_EQ(scene->layer_layout.num_layers(), 1023);
    Image img;
    img.width = 6, img.height = 4;
    img.channel_names = frame_channel_names(*scene);
    ASSERT_EQ(img.channels(), 4 + 3 * 1023);
    img.data.resize(size_t(img.width) * img.height * img.channels());
    for (size_t i = 0; i < img.data.size(); ++i) img.data[i] = float(i % 9973) * 0.5f;
    const std::string dir = make_temp_dir("exr1023");
    write_frame_exr(dir + "/frame.exr", *scene, img, {});
    const auto parts = read_exr(dir + "/frame.exr");
    ASSERT_EQ(parts.size(), 1024u);
    EXPECT_EQ(parts[0].name, "rgba");
    std::set<std::string> names;
    for (size_t p = 0; p < parts.size(); ++p) {
        names.insert(parts[p].name);
        EXPECT_EQ(parts[p].image.width, 6);
        EXPECT_EQ(parts[p].image.height, 4);
        if (p == 0) continue;
        const uint32_t mask = scene->layer_layout.mask(int(p));
        const std::string tag = parts[p].attributes.at("umbra/casters");
        EXPECT_EQ(tag, layer_caster_list(*scene, mask));
        EXPECT_EQ(size_t(std::count(tag.begin(), tag.end(), ',') + 1), size_t(std::popcount(mask)));
        // Channels are prefixed with the part name; OpenEXR sorts them: B, G, R.
        ASSERT_EQ(parts[p].image.channel_names.size(), 3u);
        EXPECT_EQ(parts[p].image.channel_names[2], parts[p].name + ".R");
        const int ch = LayerLayout::channel(int(p));
        for (int y = 0; y < 4; ++y)
            for (int x = 0; x < 6; ++x) {
                ASSERT_EQ(parts[p].image.at(x, y, 2), img.at(x, y, ch));     // R
                ASSERT_EQ(parts[p].image.at(x, y, 0), img.at(x, y, ch + 2)); // B
            }
    }
    EXPECT_EQ(names.size(), 1024u); // unique part names
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

std::string many_casters(int n, const std::string& extra) {
    std::string objects, casters;
    for (int i = 0; i < n; ++i) {
        objects += std::string(i ? "," : "") + R"({"name": "c)" + std::to_string(i) +
                   R"(", "shape": {"type": "sphere", "radius": 0.1, "center": [)" +
                   std::to_string(-0.8 + 0.1 * i) +
                   ", 0.3, 0]}, \"material\": {\"type\": \"diffuse\"}}";
        casters += std::string(i ? "," : "") + "\"c" + std::to_string(i) + "\"";
    }
    return R"({"render": {"resolution": [8, 8], "spp": 2},
        "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
        "lights": [{"type": "point", "position": [0, 3, 0], "intensity": 5}],
        "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
                     "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}, )" +
           objects + R"(], "shadow_layers": {"casters": [)" + casters + "]" + extra + "}}";
}

TEST(LayeredExr, SixteenCastersNeedAndUseMaxOrder) {
    // Wide enough, and with enough samples, that every caster's shadow is seen.
    auto sized = [](std::string text) {
        auto doc = nlohmann::json::parse(text);
        doc["render"]["resolution"] = {96, 48};
        doc["render"]["spp"] = 4;
        doc["camera"] = {{"eye", {0, 1.2, 1.6}}, {"target", {0, 0.1, 0}}, {"fov", 65}};
        return doc.dump();
    };
    auto scene = scene_from_json(sized(many_casters(16, R"(, "max_order": 2)")));
    EXPECT_EQ(scene->layer_layout.num_layers(), 16 + 120);
    const Image img = render_image(*scene);
    EXPECT_EQ(img.channels(), 4 + 3 * 136);
    // Same seed, same paths: with max_order 1 the main image and the 16 first-order layers are
    // bit-identical, and each caster's layer holds its shadow.
    auto first = scene_from_json(sized(many_casters(16, R"(, "max_order": 1)")));
    ASSERT_EQ(first->layer_layout.num_layers(), 16);
    const Image one = render_image(*first);
    for (int i = 1; i <= 16; ++i) {
        const uint32_t mask = first->layer_layout.mask(i);
        const int ca = LayerLayout::channel(scene->layer_layout.index(mask, 0));
        const int cb = LayerLayout::channel(i);
        double energy = 0;
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x)
                for (int c = 0; c < 3; ++c) {
                    ASSERT_EQ(img.at(x, y, ca + c), one.at(x, y, cb + c)) << "layer " << i;
                    energy += img.at(x, y, ca + c);
                }
        EXPECT_GT(energy, 0.0) << "caster c" << i - 1 << " casts no shadow";
    }
    for (size_t k = 0; k < size_t(img.width) * img.height; ++k)
        for (int c = 0; c < 4; ++c)
            ASSERT_EQ(img.data[k * img.channels() + c], one.data[k * one.channels() + c]);
    try {
        scene_from_json(many_casters(11, ""));
        FAIL() << "11 casters without max_order were accepted";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("max_order"), std::string::npos) << e.what();
    }
    EXPECT_THROW(scene_from_json(many_casters(17, R"(, "max_order": 1)")), SceneError);
}

} // namespace
} // namespace umbra::test
