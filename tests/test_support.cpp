#include "tests/test_support.h"

#include <OpenImageIO/imageio.h>

#include <gtest/gtest.h>
#include <mutex>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <unistd.h>

#include "core/render/frame_output.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"

namespace umbra::test {

namespace {

// Temporary folders are removed when the test program ends, unless a test failed: then they
// stay for a look at the logs and files (the failure messages name them).
struct TempDirs : ::testing::Environment {
    std::mutex mu;
    std::vector<std::string> dirs;
    void TearDown() override {
        if (!::testing::UnitTest::GetInstance()->Passed()) return;
        std::lock_guard<std::mutex> l(mu);
        for (const std::string& d : dirs) {
            std::error_code ec;
            std::filesystem::remove_all(d, ec);
        }
    }
};

TempDirs& temp_dirs() {
    static TempDirs* dirs =
        static_cast<TempDirs*>(::testing::AddGlobalTestEnvironment(new TempDirs));
    return *dirs;
}

} // namespace

std::string make_temp_dir(const std::string& tag) {
    static std::atomic<int> counter{0};
    const auto p =
        std::filesystem::temp_directory_path() /
        ("umbra-test-" + tag + "-" + std::to_string(::getpid()) + "-" + std::to_string(counter++));
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    TempDirs& dirs = temp_dirs();
    std::lock_guard<std::mutex> l(dirs.mu);
    dirs.dirs.push_back(p.string());
    return p.string();
}

std::string write_file(const std::string& dir, const std::string& name, const std::string& text) {
    const std::string path = (std::filesystem::path(dir) / name).string();
    std::ofstream(path, std::ios::binary) << text;
    return path;
}

std::unique_ptr<Scene> scene_from_json(const std::string& json, const std::string& dir) {
    return load_scene_from_string(json, "test.json", dir);
}

Image render_image(const Scene& scene, int threads, int tile) {
    FrameOptions fo;
    fo.threads = threads;
    fo.tile_size = tile;
    return render_frame(scene, fo).resolve(frame_channel_names(scene));
}

double per_pixel_variance(const std::vector<Image>& images) {
    const size_t k = images.size();
    const int w = images[0].width, h = images[0].height;
    double var = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) {
                double m = 0, q = 0;
                for (const Image& im : images) m += im.at(x, y, c);
                m /= double(k);
                for (const Image& im : images) q += (im.at(x, y, c) - m) * (im.at(x, y, c) - m);
                var += q / double(k - 1);
            }
    return var / (3.0 * w * h);
}

MeanError mean_error(const std::vector<double>& v) {
    MeanError r;
    r.n = v.size();
    if (v.empty()) return r;
    double s = 0;
    for (double x : v) s += x;
    r.mean = s / double(v.size());
    double ss = 0;
    for (double x : v) ss += (x - r.mean) * (x - r.mean);
    const double var = v.size() > 1 ? ss / double(v.size() - 1) : 0;
    r.stderr_ = std::sqrt(var / double(v.size()));
    return r;
}

int run_command(const std::string& cmd, std::string* output) {
    FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
    if (!p) return -1;
    char buf[4096];
    size_t n;
    output->clear();
    while ((n = fread(buf, 1, sizeof buf, p)) > 0) output->append(buf, n);
    const int status = ::pclose(p);
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

void write_image(const std::string& path, int w, int h, int channels, const std::vector<float>& px,
                 PixelFormat format) {
    const OIIO::TypeDesc type = format == PixelFormat::U8     ? OIIO::TypeDesc::UINT8
                                : format == PixelFormat::Half ? OIIO::TypeDesc::HALF
                                                              : OIIO::TypeDesc::FLOAT;
    auto out = OIIO::ImageOutput::create(path);
    if (!out) throw std::runtime_error(path + ": " + OIIO::geterror());
    if (!out->open(path, OIIO::ImageSpec(w, h, channels, type)) ||
        !out->write_image(OIIO::TypeDesc::FLOAT, px.data()) || !out->close())
        throw std::runtime_error(path + ": " + out->geterror());
}

} // namespace umbra::test
