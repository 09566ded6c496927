// Checks docs/estimator.md §8.2 identity 1 for one caster on any scene, from the outside: the single-pass
// layer against R(caster removed) - R(caster black), over K independent seeds, per 2x2 region
// and channel, reported as a z-score of the mean difference. For scenes the tests never saw.
//   umbra_check_identity SCENE CASTER [--spp N] [--resolution N] [--seeds K]
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "core/render/frame_output.h"
#include "core/render/render_frame.h"
#include "core/scene/scene_loader.h"

using namespace umbra;

namespace {

std::vector<double> regions(const std::string& path, const SceneEdits& e, int spp, int res,
                            uint64_t seed, int channel_of_layer) {
    auto s = load_scene(path, e);
    s->settings.spp = spp;
    s->settings.seed = seed;
    s->camera.set_resolution(res, res);
    FrameOptions fo;
    const Image img = render_frame(*s, fo).resolve(frame_channel_names(*s));
    std::vector<double> out(12, 0);
    const int h = res / 2;
    for (int y = 0; y < 2 * h; ++y)
        for (int x = 0; x < 2 * h; ++x)
            for (int c = 0; c < 3; ++c)
                out[((y / h) * 2 + x / h) * 3 + c] +=
                    img.at(x, y, channel_of_layer + c) / double(h * h);
    return out;
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 3) {
        std::fprintf(
            stderr,
            "usage: umbra_check_identity SCENE CASTER [--spp N] [--resolution N] [--seeds K]\n");
        return 2;
    }
    const std::string scene = argv[1], caster = argv[2];
    int spp = 32, res = 32, seeds = 8;
    for (int i = 3; i + 1 < argc; i += 2) {
        const std::string a = argv[i];
        const int v = std::atoi(argv[i + 1]);
        if (a == "--spp")
            spp = v;
        else if (a == "--resolution")
            res = v;
        else if (a == "--seeds")
            seeds = v;
    }
    SceneEdits layered, removed, black;
    layered.override_casters = removed.override_casters = black.override_casters = true;
    layered.casters = {caster};
    removed.remove = {caster};
    black.black = {caster};
    std::vector<std::vector<double>> diff(12), layer(12);
    for (int k = 0; k < seeds; ++k) {
        const auto s = regions(scene, layered, spp, res, 100 + k, 4);
        const auto r = regions(scene, removed, spp, res, 200 + k, 0);
        const auto b = regions(scene, black, spp, res, 300 + k, 0);
        for (int i = 0; i < 12; ++i) {
            diff[i].push_back(s[i] - (r[i] - b[i]));
            layer[i].push_back(s[i]);
        }
    }
    std::printf("%s, caster %s: %d seeds x %d spp at %dx%d\n", scene.c_str(), caster.c_str(), seeds,
                spp, res, res);
    std::printf("region ch   layer S      R(rm)-R(black)   diff +- stderr        z\n");
    double worst = 0;
    for (int i = 0; i < 12; ++i) {
        double m = 0, ml = 0;
        for (int k = 0; k < seeds; ++k) m += diff[i][k] / seeds, ml += layer[i][k] / seeds;
        double v = 0;
        for (int k = 0; k < seeds; ++k) v += (diff[i][k] - m) * (diff[i][k] - m) / (seeds - 1);
        const double se = std::sqrt(v / seeds);
        const double z = se > 0 ? m / se : 0;
        worst = std::max(worst, std::fabs(z));
        std::printf("  %d    %c   %10.5f   %10.5f      %+9.5f +- %8.5f  %+6.2f\n", i / 3,
                    "RGB"[i % 3], ml, ml - m, m, se, z);
    }
    std::printf("largest |z| = %.2f (12 comparisons; |z| < 4 expected)\n", worst);
    return worst < 4.5 ? 0 : 1;
}
