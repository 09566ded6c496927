// Single-pass shadow layers against image subtraction (docs/estimator.md §8), as efficiency = 1 / (time x
// MSE) at equal spp. Subtraction needs the 3^N standard renders of inclusion-exclusion (each
// caster present, removed or black); the single pass renders the main image and every layer at
// once. The reference for both is a high-spp single-pass render (an unbiased estimator; the
// identity tests establish that it agrees with subtraction).
//   umbra_bench_efficiency [--scene S] [--casters a,b] [--spp N] [--ref-spp N] [--resolution N]
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/render/frame_output.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"

using namespace umbra;
using Clock = std::chrono::steady_clock;

namespace {

struct Render {
    Image image;
    double seconds;
};

Render render(const std::string& path, const SceneEdits& edits, int spp, int res, uint64_t seed) {
    auto scene = load_scene(path, edits);
    scene->settings.spp = spp;
    scene->settings.seed = seed;
    scene->camera.set_resolution(res, res);
    FrameOptions fo;
    fo.threads = 0;
    const auto t0 = Clock::now();
    const FrameBuffer fb = render_frame(*scene, fo);
    Render r{fb.resolve(frame_channel_names(*scene)), 0};
    r.seconds = std::chrono::duration<double>(Clock::now() - t0).count();
    return r;
}

} // namespace

int main(int argc, char** argv) {
    std::string scene = std::string(UMBRA_SOURCE_DIR) + "/scenes/cornell-smoke/scene.json";
    std::string casters_arg = "smoke";
    int spp = 32, ref_spp = 1024, res = 64;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string a = argv[i], v = argv[i + 1];
        if (a == "--scene")
            scene = v;
        else if (a == "--casters")
            casters_arg = v;
        else if (a == "--spp")
            spp = std::atoi(v.c_str());
        else if (a == "--ref-spp")
            ref_spp = std::atoi(v.c_str());
        else if (a == "--resolution")
            res = std::atoi(v.c_str());
        else {
            std::fprintf(stderr, "unknown argument %s\n", a.c_str());
            return 2;
        }
    }
    const std::vector<std::string> casters = split_names(casters_arg);
    const int n = int(casters.size());
    if (n < 1 || n > 3) {
        std::fprintf(stderr, "1 to 3 casters (3^N renders for subtraction)\n");
        return 2;
    }
    SceneEdits layered;
    layered.override_casters = true;
    layered.casters = casters;
    auto probe = load_scene(scene, layered);
    const LayerLayout layout = probe->layer_layout;

    const Render ref = render(scene, layered, ref_spp, res, 1);
    const Render single = render(scene, layered, spp, res, 2);

    // Every assignment of {present, removed, black} to the casters: one standard render each.
    int renders = 1;
    for (int i = 0; i < n; ++i) renders *= 3;
    std::vector<Render> standard;
    double subtraction_seconds = 0;
    for (int code = 0; code < renders; ++code) {
        SceneEdits e;
        e.override_casters = true;
        for (int i = 0, c = code; i < n; ++i, c /= 3) {
            if (c % 3 == 1) e.remove.push_back(casters[i]);
            if (c % 3 == 2) e.black.push_back(casters[i]);
        }
        standard.push_back(render(scene, e, spp, res, 10 + code));
        subtraction_seconds += standard.back().seconds;
    }
    // S_C = sum over D subset of C of (-1)^|D| R(C \\ D removed, D black), others present.
    double mse_single = 0, mse_sub = 0;
    size_t count = 0;
    for (int li = 1; li <= layout.num_layers(); ++li) {
        const uint32_t mask = layout.mask(li);
        const int ch = LayerLayout::channel(li);
        for (int p = 0; p < res * res; ++p)
            for (int c = 0; c < 3; ++c) {
                double sub = 0;
                for (uint32_t d = mask;; d = (d - 1) & mask) {
                    int code = 0, pow3 = 1, sign = 1;
                    for (int i = 0; i < n; ++i, pow3 *= 3) {
                        if (!(mask >> i & 1)) continue;
                        if (d >> i & 1) {
                            code += 2 * pow3; // black
                            sign = -sign;
                        } else
                            code += 1 * pow3; // removed
                    }
                    sub += sign * standard[code].image.data[size_t(p) * 4 + c];
                    if (d == 0) break;
                }
                const double r = ref.image.data[size_t(p) * ref.image.channels() + ch + c];
                const double s = single.image.data[size_t(p) * single.image.channels() + ch + c];
                mse_single += (s - r) * (s - r);
                mse_sub += (sub - r) * (sub - r);
                ++count;
            }
    }
    mse_single /= double(count);
    mse_sub /= double(count);
    const double eff_single = 1 / (single.seconds * mse_single);
    const double eff_sub = 1 / (subtraction_seconds * mse_sub);
    std::printf("scene            %s\n", scene.c_str());
    std::printf("casters          %s (%d layers), %d spp, %dx%d, reference %d spp\n",
                casters_arg.c_str(), layout.num_layers(), spp, res, res, ref_spp);
    std::printf("single pass      %.3f s, layer MSE %.4g\n", single.seconds, mse_single);
    std::printf("subtraction      %.3f s (%d renders), layer MSE %.4g\n", subtraction_seconds,
                renders, mse_sub);
    std::printf("efficiency ratio %.2f (single pass / subtraction, 1 / (time x MSE))\n",
                eff_single / eff_sub);
    return 0;
}
