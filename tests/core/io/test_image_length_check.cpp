// Length fields of image files checked against the file's size before OpenEXR or libpng
// allocates what they claim (docs/reliability.md): true lengths pass, a damaged one is a short
// error naming the file and the field.
#include <gtest/gtest.h>

#include <fstream>
#include <iterator>

#include "core/io/exr_io.h"
#include "core/io/image_length_check.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

std::string read_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string error_of(const std::string& path) {
    try {
        check_image_lengths(path);
    } catch (const std::runtime_error& e) {
        return e.what();
    }
    return "";
}

// A PNG's chunks: the IHDR chunk made to claim 1.3 GB (as the tEXt chunk of the fuzzer's
// regression input does) is refused; the file as written passes and opens.
TEST(ImageLengthCheck, RefusesAPngChunkLongerThanTheFile) {
    const std::string dir = make_temp_dir("png-check");
    write_image(dir + "/ok.png", 6, 5, 3, std::vector<float>(6 * 5 * 3, 0.5f), PixelFormat::U8);
    EXPECT_EQ(error_of(dir + "/ok.png"), "");
    std::string bytes = read_bytes(dir + "/ok.png");
    ASSERT_EQ(bytes.substr(12, 4), "IHDR");
    bytes[8] = char(0x4f), bytes[9] = char(0x01), bytes[10] = 0, bytes[11] = 0;
    std::ofstream(dir + "/bad.png", std::ios::binary) << bytes;
    const std::string e = error_of(dir + "/bad.png");
    EXPECT_NE(e.find(dir + "/bad.png: damaged PNG file: chunk 'IHDR' claims 1325465600 bytes"),
              std::string::npos)
        << e;
    EXPECT_LT(e.size(), 200u) << e;
    // The fuzzer's input itself (its first byte chose the file's name).
    const std::string fuzz = read_bytes(std::string(UMBRA_SOURCE_DIR) +
                                        "/tests/fuzz/corpus/texture/regression-huge-png-text");
    ASSERT_GT(fuzz.size(), 100u);
    std::ofstream(dir + "/text.png", std::ios::binary) << fuzz.substr(1);
    EXPECT_NE(error_of(dir + "/text.png").find("chunk 'tEXt' claims"), std::string::npos);
}

} // namespace
} // namespace umbra::test
