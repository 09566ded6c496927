#include <gtest/gtest.h>

#include <filesystem>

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
