// The Blender round trip, with Debian's Blender (deploy/install-deps.sh installs it):
//  - a scripted scene (tests/blender/cycles_match_scene.py: Principled and Diffuse materials, an
//    image texture, one light of each type, a world, a 35 mm camera) is exported by the add-on's
//    headless script and rendered by Umbra, and rendered by Cycles (CPU, no denoising, Standard
//    view): the mean luminance of the frame agrees within 3% and of each quadrant within 5%. This
//    proves the light units, the axes and transforms, the camera and the texture's colour space
//    (each measured separately while building it: a diffuse-only scene agrees within 0.2%);
//  - what it cannot export (a Toon BSDF, a hair system, a missing cache frame, a missing volume
//    file) is one warning line per object naming what was skipped, and the rest still renders;
//  - the artist's round trip: a mantaflow smoke sim baked headless, its domain in "Umbra
//    Casters", rendered through the installed add-on's operators on this computer and on a
//    loopback farm of a coordinator and two workers, fetched, imported into the compositor, and
//    composited with the smoke's shadow removed, faded and tinted: the compositor's output is the
//    layers' arithmetic, the shadow on the floor comes back, the plume itself does not change.
#include <gtest/gtest.h>

#include <cmath>

#include "core/io/exr_io.h"
#include "tests/blender/blender_images.h"
#include "tests/farm_processes.h" // protobuf before OpenImageIO, whose byte-swap macros it trips on
#include "tests/test_support.h"

#include <OpenImageIO/imageio.h>

namespace umbra::test {
namespace {

const std::string kRoot = UMBRA_SOURCE_DIR;

// Luminance means of the frame and its four quadrants (top-left, top-right, bottom-left,
// bottom-right), from the EXR part `part` ("" = the first).
std::vector<double> region_means(const std::string& path) {
    const std::vector<ExrPartData> parts = read_exr(path);
    const Image& img = parts.at(0).image;
    int ch[3] = {-1, -1, -1};
    for (size_t c = 0; c < img.channel_names.size(); ++c) {
        const std::string& n = img.channel_names[c];
        const char last = n.empty() ? ' ' : n.back();
        if (last == 'R') ch[0] = int(c);
        if (last == 'G') ch[1] = int(c);
        if (last == 'B') ch[2] = int(c);
    }
    for (int c : ch)
        if (c < 0) throw std::runtime_error(path + ": no R, G, B channels");
    std::vector<double> sum(5, 0.0), n(5, 0.0);
    const int nc = int(img.channel_names.size());
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            const float* p = &img.data[(size_t(y) * img.width + x) * size_t(nc)];
            const double l = 0.2126 * p[ch[0]] + 0.7152 * p[ch[1]] + 0.0722 * p[ch[2]];
            const int q = 1 + (y < img.height / 2 ? 0 : 2) + (x < img.width / 2 ? 0 : 1);
            sum[0] += l, n[0] += 1, sum[size_t(q)] += l, n[size_t(q)] += 1;
        }
    for (size_t i = 0; i < 5; ++i) sum[i] /= n[i];
    return sum;
}

TEST(BlenderRoundTrip, AnExportedSceneRendersAsBrightAsCycles) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_cycles");
    std::string out;
    ASSERT_EQ(run_command("timeout 300 blender -b --python " + kRoot +
                              "/tests/blender/cycles_match_scene.py -- " + dir + " 256 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command("timeout 300 blender -b " + dir + "/scene.blend --python " + kRoot +
                              "/blender/umbra_export.py -- " + dir + "/umbra/scene.json 2>&1",
                          &out),
              0)
        << out;
    EXPECT_NE(out.find("umbra_export: wrote"), std::string::npos) << out;
    EXPECT_EQ(out.find("warning"), std::string::npos) << "nothing in this scene is unsupported\n"
                                                      << out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + dir +
                              "/umbra/scene.json --frames 1 --spp 256 -q --no-preview -o " + dir +
                              "/umbra.exr 2>&1",
                          &out),
              0)
        << out;
    const std::vector<double> u = region_means(dir + "/umbra.exr");
    const std::vector<double> c = region_means(dir + "/cycles.exr");
    const char* names[5] = {"frame", "top left", "top right", "bottom left", "bottom right"};
    for (size_t i = 0; i < 5; ++i) {
        ASSERT_GT(c[i], 0.01) << names[i] << ": the Cycles render is dark";
        std::printf("Umbra / Cycles, %s: %.4f\n", names[i], u[i] / c[i]);
        EXPECT_NEAR(u[i] / c[i], 1.0, i == 0 ? 0.03 : 0.05)
            << names[i] << ": Umbra " << u[i] << ", Cycles " << c[i];
    }
}

TEST(BlenderRoundTrip, EverythingSkippedIsOneWarningLineNamingIt) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_warnings");
    std::string out;
    ASSERT_EQ(run_command("timeout 300 blender -b --python " + kRoot +
                              "/tests/blender/warnings_scene.py -- " + dir + " 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command("timeout 300 blender -b " + dir + "/warnings.blend --python " + kRoot +
                              "/blender/umbra_export.py -- " + dir +
                              "/umbra/scene.json --frames 1-2 2>&1",
                          &out),
              0)
        << out;
    for (const std::string& w : std::vector<std::string>{
             "warning: toon_cube: material 'toon': surface node ShaderNodeBsdfToon is not "
             "supported",
             "warning: furry_plane: hair system 'hair' is not supported; skipped",
             "warning: smoke_domain: cache frame 2 is missing",
             "warning: cloud: volume file " + dir + "/missing_cloud.vdb is missing; skipped"})
        EXPECT_NE(out.find(w), std::string::npos) << w << "\n" << out;
    // The rest is a scene Umbra renders.
    EXPECT_EQ(run_command(std::string(UMBRA_CLI) + " render " + dir +
                              "/umbra/scene.json --frames 1 --resolution 32x24 --spp 1 -q "
                              "--no-preview -o " +
                              dir + "/w.exr 2>&1",
                          &out),
              0)
        << out;
}

// Mean luminance of an 8-bit PNG over the pixels of `mask`.
double png_mean(const std::string& path, const std::vector<bool>& mask) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw std::runtime_error(path + ": cannot open");
    const OIIO::ImageSpec& spec = in->spec();
    std::vector<unsigned char> px(size_t(spec.width) * spec.height * spec.nchannels);
    in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeDesc::UINT8, px.data());
    double sum = 0, n = 0;
    for (size_t i = 0; i < mask.size() && i < size_t(spec.width) * spec.height; ++i)
        if (mask[i]) {
            const unsigned char* p = &px[i * size_t(spec.nchannels)];
            sum += 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2], n += 1;
        }
    return n > 0 ? sum / n : 0;
}

TEST(BlenderRoundTrip, ASmokeSimOnTheFarmComesBackAsCompositorLayers) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_farm");
    std::string out;
    ASSERT_EQ(run_command("timeout 300 blender -b --python " + kRoot +
                              "/tests/blender/smoke_scene.py -- " + dir + "/shot 2>&1",
                          &out),
              0)
        << out;
    const LoopbackFarm farm(dir, 2);
    ASSERT_FALSE(farm.target.empty()) << "the coordinator did not start; see " << dir;
    const std::string& target = farm.target;
    const std::string work = dir + "/work";
    ASSERT_EQ(run_command("BLENDER_USER_SCRIPTS=" + dir + "/bl/scripts BLENDER_USER_CONFIG=" + dir +
                              "/bl/config timeout 600 blender -b " + dir +
                              "/shot/smoke.blend --python " + kRoot +
                              "/tests/blender/farm_round_trip.py -- " + UMBRA_ADDON_ZIP + " " +
                              UMBRA_CLI + " " + target + " " + work + " smoke 2>&1",
                          &out),
              0)
        << out;
    ASSERT_NE(out.find("farm_round_trip: ok"), std::string::npos) << out;
    for (size_t p = out.find("farm_round_trip:"); p != std::string::npos;
         p = out.find("farm_round_trip:", p + 1))
        std::printf("%s\n", out.substr(p, out.find('\n', p) - p).c_str());
    // Esc on a farm render cancels the job on the coordinator, not only the watch.
    const std::string marker = "farm_round_trip: cancelled job ";
    const size_t at = out.find(marker);
    ASSERT_NE(at, std::string::npos) << out;
    const std::string job = out.substr(at + marker.size(), out.find('\n', at) - at - marker.size());
    std::string status;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " status " + job + " --coordinator " + target +
                              " 2>&1",
                          &status),
              0)
        << status;
    EXPECT_NE(status.find("cancelled"), std::string::npos) << status;

    // Eight frames came back from the farm; the local render of frame 8 is the same frame.
    const std::string frames = work + "/farm/Scene/render/Scene.";
    for (int f = 1; f <= 8; ++f) {
        const std::string name = frames + "000" + std::to_string(f);
        EXPECT_TRUE(std::filesystem::exists(name + ".exr")) << name;
        EXPECT_TRUE(std::filesystem::exists(name + ".png")) << name << ": fetch writes previews";
    }
    expect_identical_exr(frames + "0008.exr", work + "/local/Scene/render/Scene.0008.exr");

    // The compositor's output is the layers' arithmetic (docs/compositing.md; the node group's
    // formula in blender/umbra_blender/compositor.py).
    const RgbImage main = rgb_of(frames + "0008.exr", "rgba");
    const RgbImage layer = rgb_of(frames + "0008.exr", "shadow_smoke");
    const RgbImage comp_main = rgb_of(work + "/comp_main.exr"),
                   removed = rgb_of(work + "/comp_removed.exr"),
                   tinted = rgb_of(work + "/comp_tinted.exr");
    ASSERT_EQ(removed.w, main.w);
    ASSERT_EQ(removed.h, main.h);
    const float tint[3] = {0.25f, 0.45f, 1.0f};
    double worst[3] = {0, 0, 0};
    for (size_t i = 0; i < main.px.size(); ++i) {
        const float I = main.px[i], S = layer.px[i];
        const float want[3] = {I, I + S, I + S * (1 - 0.5f * tint[i % 3])};
        const float got[3] = {comp_main.px[i], removed.px[i], tinted.px[i]};
        for (int k = 0; k < 3; ++k)
            worst[k] = std::max(worst[k], double(std::abs(got[k] - want[k]) / (1e-3f + want[k])));
    }
    EXPECT_LT(worst[0], 1e-4) << "untouched controls give the main image";
    EXPECT_LT(worst[1], 1e-4) << "Remove = 1 gives I + S";
    EXPECT_LT(worst[2], 1e-4) << "Fade 0.5 and a blue tint give I + S (1 - 0.5 tint)";

    // The shadow on the floor comes back: where the layer holds a fifth of the light or more,
    // the composite is brighter (also in the PNG an artist looks at).
    const size_t n = size_t(main.w) * size_t(main.h);
    std::vector<bool> shadow(n), plume(n);
    double shadow_main = 0, shadow_removed = 0, count = 0;
    for (size_t i = 0; i < n; ++i)
        if (layer.lum(i) > 0.2f * main.lum(i)) {
            shadow[i] = true;
            shadow_main += comp_main.lum(i), shadow_removed += removed.lum(i), count += 1;
        }
    ASSERT_GT(count, 0.01 * double(n)) << "the plume casts a shadow on the floor";
    EXPECT_GT(shadow_removed, 1.3 * shadow_main);
    EXPECT_GT(png_mean(work + "/comp_removed.png", shadow),
              1.15 * png_mean(work + "/comp_main.png", shadow));

    // The plume is unchanged: where the camera sees it against the sky (a render of the frame
    // without the smoke shows the sky there), the composite is the main image but for the light
    // the smoke gets from the floor, which is brighter without the shadow (measured: +1.2%).
    // Without catchers the layer there would hold what the plume hides (the sky behind it).
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + work +
                              "/farm/Scene/scene.json --frames 8 --remove smoke -q "
                              "--no-preview -o " +
                              dir + "/no_smoke.exr 2>&1",
                          &out),
              0)
        << out;
    const RgbImage bare = rgb_of(dir + "/no_smoke.exr", "rgba");
    const float sky = bare.lum(0); // the top-left pixel sees the sky
    double plume_main = 0, plume_removed = 0, plume_count = 0;
    for (size_t i = 0; i < n; ++i)
        if (std::abs(bare.lum(i) - sky) < 1e-4f * sky && std::abs(main.lum(i) - sky) > 0.1f * sky) {
            plume[i] = true;
            plume_main += comp_main.lum(i), plume_removed += removed.lum(i), plume_count += 1;
        }
    ASSERT_GT(plume_count, 0.02 * double(n)) << "the plume is seen against the sky";
    EXPECT_NEAR(plume_removed / plume_main, 1.0, 0.03)
        << "removing the smoke's shadow leaves the smoke as it looks (default catchers)";

    // The smoke is where Cycles puts it, as dense (the domain's placement, the grid's stretch
    // over the domain box, Principled Volume units): frame 8 against Cycles at 256 samples.
    // Measured: frame +0.7%, plume -2.8%, shadow +3.0% (Umbra at 16 spp; Cycles ray-marches its
    // volumes). Before the grid was stretched over the domain box it sat half a cell off.
    const RgbImage cycles = rgb_of(dir + "/shot/cycles.0008.exr");
    ASSERT_EQ(cycles.w, main.w);
    double sums[3][2] = {{0, 0}, {0, 0}, {0, 0}};
    for (size_t i = 0; i < n; ++i) {
        sums[0][0] += main.lum(i), sums[0][1] += cycles.lum(i);
        if (plume[i]) sums[1][0] += main.lum(i), sums[1][1] += cycles.lum(i);
        if (shadow[i]) sums[2][0] += main.lum(i), sums[2][1] += cycles.lum(i);
    }
    const char* region[3] = {"frame", "plume against the sky", "the plume's shadow"};
    std::printf("plume against the sky: composite / main %.4f\n", plume_removed / plume_main);
    std::printf("the plume's shadow: composite / main %.4f\n", shadow_removed / shadow_main);
    for (int r = 0; r < 3; ++r)
        std::printf("Umbra / Cycles, %s: %.4f\n", region[r], sums[r][0] / sums[r][1]);
    for (int r = 0; r < 3; ++r)
        EXPECT_NEAR(sums[r][0] / sums[r][1], 1.0, r == 0 ? 0.03 : 0.05)
            << region[r] << ": Umbra " << sums[r][0] << ", Cycles " << sums[r][1];
}

} // namespace
} // namespace umbra::test
