#include <gtest/gtest.h>

#include <filesystem>
#include <random>

#include "core/io/exr_io.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

TEST(ExrIo, MultiPartRoundTripKeepsNamesChannelsAndAttributes) {
    Image a;
    a.width = 5, a.height = 3;
    a.channel_names = {"R", "G", "B", "A"};
    for (int i = 0; i < 5 * 3 * 4; ++i) a.data.push_back(float(i) * 0.25f - 1);
    Image b = a;
    for (float& v : b.data) v *= 3;
    ExrPart p0{"rgba", &a, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, {{"umbra/spp", "16"}}};
    ExrPart p1{"shadow_x",
               &b,
               {{"shadow_x.R", 0}, {"shadow_x.G", 1}, {"shadow_x.B", 2}},
               {{"umbra/casters", "x"}}};
    const std::string dir = make_temp_dir("exr");
    write_exr(dir + "/f.exr", {p0, p1});
    // Nothing but the final file is left in the folder.
    int files = 0;
    for (const auto& e : std::filesystem::directory_iterator(dir)) (void)e, ++files;
    EXPECT_EQ(files, 1);
    const auto parts = read_exr(dir + "/f.exr");
    ASSERT_EQ(parts.size(), 2u);
    EXPECT_EQ(parts[0].name, "rgba");
    EXPECT_EQ(parts[1].name, "shadow_x");
    EXPECT_EQ(parts[0].attributes.at("umbra/spp"), "16");
    EXPECT_EQ(parts[1].attributes.at("umbra/casters"), "x");
    // OpenEXR stores channels sorted by name: A, B, G, R.
    ASSERT_EQ(parts[0].image.channel_names, (std::vector<std::string>{"A", "B", "G", "R"}));
    EXPECT_EQ(parts[0].image.at(4, 2, 3), a.at(4, 2, 0));
    EXPECT_EQ(parts[1].image.at(1, 1, 2), b.at(1, 1, 0)); // shadow_x.R
}

// Pixels zlib cannot shrink (random floats) make chunks that are stored raw, which readers
// recognise by their size; a chunk whose zlib stream is exactly the raw size must not be taken
// for one (OpenEXR 3.1.5 wrote such chunks as they were, and they read back as garbage). Every
// compression, sizes that end in a partial chunk, every value back exactly.
TEST(ExrIo, IncompressiblePixelsRoundTripWithEveryCompression) {
    const std::string dir = make_temp_dir("exr_random");
    std::uniform_real_distribution<float> u(0.f, 1.f);
    for (ExrCompression comp : {ExrCompression::Zip, ExrCompression::Piz, ExrCompression::None})
        for (auto [w, h] : {std::pair{128, 64}, {37, 45}, {1, 1}, {300, 17}}) {
            std::mt19937 rng(3); // 128 x 64: the first ZIP chunk's stream is the raw size
            Image img;
            img.width = w, img.height = h, img.channel_names = {"R", "G", "B", "A"};
            for (int i = 0; i < w * h * 4; ++i) img.data.push_back(u(rng));
            write_exr(dir + "/r.exr",
                      {{"rgba", &img, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, {}}}, comp);
            const auto parts = read_exr(dir + "/r.exr");
            ASSERT_EQ(parts.size(), 1u);
            int bad = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x)
                    for (int c = 0; c < 4; ++c)
                        bad += parts[0].image.at(x, y, 3 - c) != img.at(x, y, c);
            EXPECT_EQ(bad, 0) << w << "x" << h << " compression " << int(comp);
        }
}

TEST(ExrIo, UnwritableDestinationFailsCleanly) {
    Image a;
    a.width = a.height = 2;
    a.channel_names = {"R"};
    a.data = {1, 2, 3, 4};
    EXPECT_THROW(write_exr("/nonexistent-dir/x.exr", {{"rgba", &a, {{"R", 0}}, {}}}),
                 std::runtime_error);
}

} // namespace
} // namespace umbra::test

#include "core/film/frame_buffer.h"

namespace umbra::test {
namespace {

TEST(FrameBuffer, RefusesMalformedTileResults) {
    FrameBuffer fb(4, 4, 4 + 3 * 2, 2);
    TileResult t;
    t.task = {0, 0, 0, 2, 2, 0, 4};
    t.channels = 10;
    t.num_layers = 2;
    t.base_channels = 4;
    t.sums.assign(4 * 4, 1.0);
    t.layer_begin = {0, 1, 1, 1, 1};
    t.layers = {{1, {1, 2, 3}}};
    EXPECT_NO_THROW(fb.merge(t));
    TileResult bad = t;
    bad.layer_begin = {0, 1, 0, 1, 1}; // not ordered: resolve would read out of bounds
    EXPECT_THROW(fb.merge(bad), std::invalid_argument);
    bad = t;
    bad.layers[0].layer = 3; // a layer the frame lacks
    EXPECT_THROW(fb.merge(bad), std::invalid_argument);
    bad = t;
    bad.task.sample_end = 0; // empty sample range
    EXPECT_THROW(fb.merge(bad), std::invalid_argument);
    bad = t;
    bad.task.x1 = 9; // outside the frame
    EXPECT_THROW(fb.merge(bad), std::invalid_argument);
    const Image img =
        fb.resolve({"R", "G", "B", "A", "l1.R", "l1.G", "l1.B", "l2.R", "l2.G", "l2.B"});
    EXPECT_FLOAT_EQ(img.at(0, 0, 5), 0.5f); // layer 1 green: 2 / 4 samples
    EXPECT_FLOAT_EQ(img.at(1, 0, 4), 0.0f);
}

} // namespace
} // namespace umbra::test
