// Noise at equal time (issue 15): a scene rendered with K seeds under each of several variants
// (JSON merge patches of the scene: another light selection, the layers off, ...), seeds
// interleaved so every variant sees the same machine load. Per variant: the main image's
// per-pixel variance across the seeds (mean over the pixels of a region and the RGB channels),
// the mean render time, and the efficiency 1 / (time x variance); each against the first
// variant: its variance at equal spp, at equal time (variance x time), and its efficiency.
//   umbra_bench_noise --scene S [--seeds K] [--spp N] [--resolution W] [--region x0,y0,x1,y1]
//                     [--variant NAME='{json merge patch}']...
// With no --variant, the scene as written is the only one. A patch's "bench" object is not part
// of the scene: it switches the VDB media's acceleration structures for that variant,
// {"bench": {"skip_empty_space": false, "dense_density": false}} (both on by default), so
// the code before them is measured in the same run.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/render/frame_output.h"
#include "core/media/vdb_medium.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"

using namespace umbra;
using Clock = std::chrono::steady_clock;

namespace {

struct Variant {
    std::string name;
    std::string text;                       // the patched scene
    std::vector<std::vector<float>> images; // per seed: RGB of the region, row-major
    std::vector<std::vector<float>> layers; // per seed: every layer's RGB over the region
    double seconds = 0;
    bool skip_empty_space = true, dense_density = true;
};

} // namespace

int main(int argc, char** argv) {
    std::string scene_path;
    int seeds = 8, spp = 16, res = 0;
    int x0 = -1, y0 = -1, x1 = -1, y1 = -1;
    std::vector<std::pair<std::string, std::string>> patches;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--scene")
            scene_path = v;
        else if (a == "--seeds")
            seeds = std::atoi(v.c_str());
        else if (a == "--spp")
            spp = std::atoi(v.c_str());
        else if (a == "--resolution")
            res = std::atoi(v.c_str());
        else if (a == "--region")
            std::sscanf(v.c_str(), "%d,%d,%d,%d", &x0, &y0, &x1, &y1);
        else if (a == "--variant") {
            const size_t eq = v.find('=');
            if (eq == std::string::npos) {
                std::fprintf(stderr, "--variant NAME=JSON\n");
                return 2;
            }
            patches.push_back({v.substr(0, eq), v.substr(eq + 1)});
        } else {
            std::fprintf(stderr, "unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    if (scene_path.empty() || seeds < 2 || spp < 1) {
        std::fprintf(stderr, "usage: umbra_bench_noise --scene S [--seeds K>=2] [--spp N] ...\n");
        return 2;
    }
    if (patches.empty()) patches.push_back({"as written", "{}"});
    const std::string base_dir = std::filesystem::path(scene_path).parent_path().string();
    const nlohmann::json original = parse_scene_text(read_text_file(scene_path), scene_path);
    std::vector<Variant> variants;
    for (const auto& [name, patch] : patches) {
        nlohmann::json doc = original;
        doc.merge_patch(nlohmann::json::parse(patch));
        doc["render"]["spp"] = spp;
        if (res > 0) {
            const auto r = original["render"].value("resolution", std::vector<int>{res, res});
            doc["render"]["resolution"] = {res, res * r[1] / std::max(1, r[0])};
        }
        Variant v{name, "", {}, {}, 0};
        if (doc.contains("bench")) {
            const nlohmann::json b = doc["bench"];
            v.skip_empty_space = b.value("skip_empty_space", true);
            v.dense_density = b.value("dense_density", true);
            doc.erase("bench");
        }
        v.text = doc.dump();
        variants.push_back(std::move(v));
    }
    int width = 0, height = 0;
    for (int s = 0; s < seeds; ++s)
        for (Variant& v : variants) {
            VdbMedium::skip_empty_space(v.skip_empty_space);
            VdbMedium::dense_density(v.dense_density);
            auto scene = load_scene_from_string(v.text, scene_path, base_dir);
            VdbMedium::skip_empty_space(true);
            VdbMedium::dense_density(true);
            scene->settings.seed = uint64_t(1000 + s);
            width = scene->camera.width, height = scene->camera.height;
            if (x1 < 0) x0 = 0, y0 = 0, x1 = width, y1 = height;
            FrameOptions fo;
            fo.threads = 0;
            const auto t0 = Clock::now();
            const FrameBuffer fb = render_frame(*scene, fo);
            v.seconds += std::chrono::duration<double>(Clock::now() - t0).count();
            const Image img = fb.resolve(frame_channel_names(*scene));
            std::vector<float> rgb;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                    for (int c = 0; c < 3; ++c) rgb.push_back(img.at(x, y, c));
            v.images.push_back(std::move(rgb));
            const int num_layers = scene->layer_layout.num_layers();
            std::vector<float> layer_rgb;
            for (int y = y0; y < y1; ++y)
                for (int x = x0; x < x1; ++x)
                    for (int c = 4; c < 4 + 3 * num_layers; ++c)
                        layer_rgb.push_back(img.at(x, y, c));
            v.layers.push_back(std::move(layer_rgb));
        }
    std::printf("scene %s: %dx%d, region [%d,%d)x[%d,%d), %d spp, %d seeds\n", scene_path.c_str(),
                width, height, x0, x1, y0, y1, spp, seeds);
    // The last two columns are the layers' (every layer's RGB over the region) variance and
    // variance at equal time, against the first variant that has layers.
    std::printf("%-24s %10s %12s %12s %10s %10s %10s %12s %10s\n", "variant", "time s", "variance",
                "mean", "var ratio", "var@time", "efficiency", "layers var", "l.var@time");
    // Mean over the values of the per-value variance across seeds, and the mean value.
    auto variance = [&](const std::vector<std::vector<float>>& images, double* mean) {
        const size_t n = images[0].size();
        double var = 0, sum = 0;
        for (size_t i = 0; i < n; ++i) {
            double m = 0;
            for (const auto& im : images) m += im[i];
            m /= seeds;
            double q = 0;
            for (const auto& im : images) q += (im[i] - m) * (im[i] - m);
            var += q / (seeds - 1);
            sum += m;
        }
        if (mean) *mean = n ? sum / double(n) : 0;
        return n ? var / double(n) : 0.0;
    };
    double var0 = 0, time0 = 0, layer_var0 = -1, layer_time0 = 0;
    for (size_t vi = 0; vi < variants.size(); ++vi) {
        Variant& v = variants[vi];
        double mean = 0;
        const double var = variance(v.images, &mean);
        const double t = v.seconds / seeds;
        if (vi == 0) var0 = var, time0 = t;
        std::printf("%-24s %10.3f %12.5g %12.5g %10.3f %10.3f %10.3f", v.name.c_str(), t, var, mean,
                    var / var0, var * t / (var0 * time0), (var0 * time0) / (var * t));
        if (v.layers[0].empty()) {
            std::printf(" %12s %10s\n", "-", "-");
            continue;
        }
        const double lv = variance(v.layers, nullptr);
        if (layer_var0 < 0) layer_var0 = lv, layer_time0 = t;
        std::printf(" %12.5g %10.3f\n", lv, lv * t / (layer_var0 * layer_time0));
    }
    return 0;
}
