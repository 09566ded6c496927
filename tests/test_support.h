#pragma once
// Shared helpers for the tests: temporary folders, scenes from JSON text, renders, statistics.
#include <memory>
#include <string>
#include <vector>

#include "core/film/frame_buffer.h"
#include "core/scene/scene.h"

namespace umbra::test {

// A fresh folder under the system temp dir, unique per call.
std::string make_temp_dir(const std::string& tag);
std::string write_file(const std::string& dir, const std::string& name, const std::string& text);
std::unique_ptr<Scene> scene_from_json(const std::string& json, const std::string& dir = ".");
Image render_image(const Scene& scene, int threads = 2, int tile = 16);

// Writes an image file through OpenImageIO (the format from the extension): `px` holds
// w * h * channels floats in [0, 1] for 8-bit files, any value for half/float ones.
enum class PixelFormat { U8, Half, Float };
void write_image(const std::string& path, int w, int h, int channels, const std::vector<float>& px,
                 PixelFormat format);

// Mean and standard error of a set of independent values.
struct MeanError {
    double mean = 0, stderr_ = 0;
    size_t n = 0;
};
MeanError mean_error(const std::vector<double>& v);
// The per-pixel variance of the first three channels across renders of one scene with
// different seeds (at least two, all the same size), averaged over pixels and channels.
double per_pixel_variance(const std::vector<Image>& images);

// Runs a shell command, returning its exit status; stdout+stderr go to `output`.
int run_command(const std::string& cmd, std::string* output);

} // namespace umbra::test
