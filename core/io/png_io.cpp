#include "core/io/png_io.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <png.h>
#include <stdexcept>
#include <unistd.h>
#include <vector>

namespace umbra {

static uint8_t to_srgb8(float v) {
    if (!(v > 0)) return 0; // also catches NaN
    v = std::min(v, 1.0f);
    const float s = v <= 0.0031308f ? 12.92f * v : 1.055f * std::pow(v, 1 / 2.4f) - 0.055f;
    return uint8_t(std::lround(s * 255));
}

void write_png_preview(const std::string& path, const Image& image, int r, int g, int b,
                       float exposure) {
    const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
    FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) throw std::runtime_error(path + ": cannot open for writing");
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
    png_infop info = png ? png_create_info_struct(png) : nullptr;
    if (!png || !info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        std::fclose(f);
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot write PNG");
    }
    png_init_io(png, f);
    png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB_gAMA_and_cHRM(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    const float scale = std::exp2(exposure);
    std::vector<uint8_t> row(size_t(image.width) * 3);
    for (int y = 0; y < image.height; ++y) {
        for (int x = 0; x < image.width; ++x) {
            row[3 * x] = to_srgb8(image.at(x, y, r) * scale);
            row[3 * x + 1] = to_srgb8(image.at(x, y, g) * scale);
            row[3 * x + 2] = to_srgb8(image.at(x, y, b) * scale);
        }
        png_write_row(png, row.data());
    }
    png_write_end(png, nullptr);
    png_destroy_write_struct(&png, &info);
    if (std::fclose(f) != 0) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot write PNG");
    }
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) {
        std::remove(tmp.c_str());
        throw std::runtime_error(path + ": cannot rename PNG into place: " + ec.message());
    }
}

} // namespace umbra
