// An animated Blender shot against Cycles, with Debian's Blender (docs/blender.md, "Animation"):
//  - every frame where Blender evaluates it: a script-made 12-frame shot
//    (tests/blender/animated_shot.py: a dolly with a focal-length change, a caster that slides
//    and turns with a child and a bright marker on it, a light with keyed power, an armature-bent
//    mesh, an object hidden on frames 5-8, 50 particle instances) is exported once for the
//    range and rendered by Umbra and by Cycles: per frame the mean luminance within 3%, every
//    8 x 8 block within 8%, the marker's image centroid within 1 pixel, and the caster's shadow
//    layer moving with it;
//  - motion blur as Cycles blurs it: the shot with a 0.5 shutter, centred and starting on the
//    frame: the blurred region's mean and its profile along the motion within 5% of Cycles';
//  - velocity blur of a mantaflow plume blown sideways (tests/blender/velocity_blur_scene.py)
//    within 5% of Cycles' motion-blurred frame, which the unblurred frame is not;
//  - what the format cannot hold is one warning line naming the object.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tests/blender/blender_images.h"
#include "tests/farm_processes.h" // protobuf before anything that includes OpenImageIO
#include "tests/test_support.h"

namespace umbra::test {
namespace {

const std::string kRoot = UMBRA_SOURCE_DIR;

std::string frame_file(const std::string& pattern, int f) {
    char buf[16];
    std::snprintf(buf, sizeof buf, "%04d", f);
    std::string s = pattern;
    s.replace(s.find("####"), 4, buf);
    return s;
}

// Builds the shot (and renders `frames` with Cycles) and exports it for Umbra; returns the
// exporter's output.
std::string make_shot(const std::string& dir, const std::string& blur, const std::string& frames,
                      int cycles_spp) {
    std::string out;
    EXPECT_EQ(run_command("timeout 600 blender -b --python " + kRoot +
                              "/tests/blender/animated_shot.py -- " + dir + " " +
                              std::to_string(cycles_spp) + " " + blur + " " + frames + " 2>&1",
                          &out),
              0)
        << out;
    std::string exported;
    EXPECT_EQ(run_command("timeout 300 blender -b " + dir + "/shot.blend --python " + kRoot +
                              "/blender/umbra_export.py -- " + dir + "/umbra/scene.json 2>&1",
                          &exported),
              0)
        << exported;
    EXPECT_NE(exported.find("umbra_export: wrote"), std::string::npos) << exported;
    return exported;
}

void render_umbra(const std::string& scene, const std::string& frames, int spp,
                  const std::string& pattern, const std::string& extra = "") {
    std::string out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + scene + " --frames " + frames +
                              " --spp " + std::to_string(spp) + " -q --no-preview " + extra +
                              " -o " + pattern + " 2>&1",
                          &out),
              0)
        << out;
}

TEST(BlenderAnimation, EveryFrameIsWhereCyclesPutsIt) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_animation");
    const std::string exported = make_shot(dir, "none", "1-12", 256);
    EXPECT_EQ(exported.find("warning"), std::string::npos)
        << "nothing in this shot is unsupported\n"
        << exported;
    render_umbra(dir + "/umbra/scene.json", "1-12", 512, dir + "/umbra.####.exr");

    double worst_frame = 0, worst_block = 0, worst_centroid = 0;
    double layer_x[2] = {0, 0}, marker_x[2] = {0, 0};
    for (int f = 1; f <= 12; ++f) {
        const RgbImage u = rgb_of(frame_file(dir + "/umbra.####.exr", f), "rgba");
        const RgbImage c = rgb_of(frame_file(dir + "/cycles.####.exr", f));
        ASSERT_EQ(u.w, c.w);
        ASSERT_EQ(u.h, c.h);
        const double ratio = mean_lum(u) / mean_lum(c);
        const std::vector<double> bu = block_means(u), bc = block_means(c);
        double block = 0;
        for (size_t b = 0; b < bu.size(); ++b)
            block = std::max(block, std::fabs(bu[b] / bc[b] - 1));
        // The marker: an emissive cube of strength 40, the only pixels above 5.
        const Centroid mu = bright_centroid(u, 5), mc = bright_centroid(c, 5);
        ASSERT_GT(mc.weight, 0) << "frame " << f << ": Cycles shows no marker";
        ASSERT_GT(mu.weight, 0) << "frame " << f << ": Umbra shows no marker";
        const double off = std::hypot(mu.x - mc.x, mu.y - mc.y);
        // The caster's shadow layer: where its light goes.
        const RgbImage layer = rgb_of(frame_file(dir + "/umbra.####.exr", f), "shadow_slider");
        const Centroid lc = bright_centroid(layer, 0);
        ASSERT_GT(lc.weight, 0) << "frame " << f << ": the slider casts no shadow layer";
        if (f == 1 || f == 12) layer_x[f == 12] = lc.x, marker_x[f == 12] = mu.x;
        std::printf("frame %2d: Umbra / Cycles %.4f, worst 8x8 block %.1f%%, marker offset %.2f px "
                    "(Umbra %.1f, %.1f), layer centroid x %.1f\n",
                    f, ratio, 100 * block, off, mu.x, mu.y, lc.x);
        EXPECT_NEAR(ratio, 1.0, 0.03) << "frame " << f;
        EXPECT_LT(block, 0.08) << "frame " << f;
        EXPECT_LT(off, 1.0) << "frame " << f;
        worst_frame = std::max(worst_frame, std::fabs(ratio - 1));
        worst_block = std::max(worst_block, block);
        worst_centroid = std::max(worst_centroid, off);
    }
    std::printf("worst: frame %.2f%%, block %.1f%%, marker %.2f px\n", 100 * worst_frame,
                100 * worst_block, worst_centroid);
    // The slider crosses the frame to the right; its shadow goes with it.
    ASSERT_GT(marker_x[1] - marker_x[0], 20);
    EXPECT_GT(layer_x[1] - layer_x[0], 0.5 * (marker_x[1] - marker_x[0]));
}

// Timeline markers cut to a second camera on frame 7: frames 6 and 7 are each seen from their own
// camera, as Cycles sees them.
TEST(BlenderAnimation, ACameraCutByTimelineMarkersIsWhereCyclesPutsIt) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_animation_cut");
    const std::string exported = make_shot(dir, "cut", "6-7", 256);
    EXPECT_EQ(exported.find("warning"), std::string::npos) << exported;
    render_umbra(dir + "/umbra/scene.json", "6-7", 512, dir + "/umbra.####.exr");
    std::vector<double> blocks[2];
    for (int f = 6; f <= 7; ++f) {
        const RgbImage u = rgb_of(frame_file(dir + "/umbra.####.exr", f), "rgba");
        const RgbImage c = rgb_of(frame_file(dir + "/cycles.####.exr", f));
        const std::vector<double> bu = block_means(u), bc = block_means(c);
        double block = 0;
        for (size_t b = 0; b < bu.size(); ++b)
            block = std::max(block, std::fabs(bu[b] / bc[b] - 1));
        const Centroid mu = bright_centroid(u, 5), mc = bright_centroid(c, 5);
        const double off = std::hypot(mu.x - mc.x, mu.y - mc.y);
        std::printf(
            "cut, frame %d: Umbra / Cycles %.4f, worst block %.1f%%, marker offset %.2f px\n", f,
            mean_lum(u) / mean_lum(c), 100 * block, off);
        EXPECT_NEAR(mean_lum(u) / mean_lum(c), 1.0, 0.03) << "frame " << f;
        EXPECT_LT(block, 0.08) << "frame " << f;
        EXPECT_LT(off, 1.0) << "frame " << f;
        blocks[f - 6] = bu;
    }
    // The cut: most of the picture changes from one frame to the next (a dolly frame to frame
    // changes few blocks by a fifth).
    int changed = 0;
    for (size_t b = 0; b < blocks[0].size(); ++b)
        changed += std::fabs(blocks[1][b] / blocks[0][b] - 1) > 0.2;
    std::printf("cut: %d of %zu blocks change by more than 20%%\n", changed, blocks[0].size());
    EXPECT_GT(changed, int(blocks[0].size()) / 3);
}

// The columns of `img` summed over the rows where `mask` holds, from x0 to x1.
std::vector<double> column_profile(const RgbImage& img, const std::vector<bool>& mask, int x0,
                                   int x1) {
    std::vector<double> p;
    for (int x = x0; x < x1; ++x) {
        double s = 0;
        for (int y = 0; y < img.h; ++y)
            if (mask[size_t(y) * size_t(img.w) + size_t(x)]) s += img.lum(x, y);
        p.push_back(s);
    }
    return p;
}

// A motion-blurred frame against Cycles' in the region the blur changes (where Cycles' blurred
// frame differs from Umbra's instant of the same frame): its mean, and its column profile (the
// slider moves sideways in the picture) to within 5% of the profile's peak, summed over three
// columns. Returns the instant's error in the same region, which must be larger.
struct BlurMatch {
    double mean_ratio = 0, profile_error = 0, instant_mean_ratio = 0, instant_profile_error = 0;
};
BlurMatch compare_blur(const RgbImage& blurred, const RgbImage& cycles, const RgbImage& instant) {
    const size_t n = cycles.size();
    const double frame = mean_lum(cycles);
    std::vector<bool> region(n);
    int x0 = cycles.w, x1 = 0;
    for (size_t i = 0; i < n; ++i)
        if (std::fabs(cycles.lum(i) - instant.lum(i)) > 0.15 * frame) {
            region[i] = true;
            x0 = std::min(x0, int(i % size_t(cycles.w)));
            x1 = std::max(x1, int(i % size_t(cycles.w)) + 1);
        }
    BlurMatch m;
    EXPECT_GT(std::count(region.begin(), region.end(), true), 30) << "the blur changes a region";
    m.mean_ratio = mean_lum(blurred, region) / mean_lum(cycles, region);
    m.instant_mean_ratio = mean_lum(instant, region) / mean_lum(cycles, region);
    const std::vector<double> pc = column_profile(cycles, region, x0, x1),
                              pu = column_profile(blurred, region, x0, x1),
                              pi = column_profile(instant, region, x0, x1);
    const double peak = 3 * *std::max_element(pc.begin(), pc.end());
    for (size_t x = 0; x + 3 <= pc.size(); ++x) {
        double c = 0, u = 0, i = 0;
        for (size_t k = x; k < x + 3; ++k) c += pc[k], u += pu[k], i += pi[k];
        m.profile_error = std::max(m.profile_error, std::fabs(u - c) / peak);
        m.instant_profile_error = std::max(m.instant_profile_error, std::fabs(i - c) / peak);
    }
    return m;
}

void expect_blur_matches(const std::string& blur) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_blur_" + blur);
    const std::string exported = make_shot(dir, blur, "11-11", 1024);
    EXPECT_EQ(exported.find("warning"), std::string::npos) << exported;
    const std::string scene = dir + "/umbra/scene.json";
    render_umbra(scene, "11", 1024, dir + "/blurred.####.exr");
    // The same frame as an instant: the scene without its shutter.
    nlohmann::json doc = nlohmann::json::parse(std::ifstream(scene));
    ASSERT_TRUE(doc["render"].contains("shutter"));
    const nlohmann::json shutter = doc["render"]["shutter"];
    EXPECT_NEAR(shutter[1].get<double>() - shutter[0].get<double>(), 0.5, 1e-9);
    EXPECT_NEAR(shutter[0].get<double>(), blur == "center" ? -0.25 : 0.0, 1e-9);
    EXPECT_EQ(doc["render"]["motion_steps"], 3) << "Cycles' default object motion steps";
    doc["render"].erase("shutter");
    std::ofstream(dir + "/umbra/instant.json") << doc.dump();
    render_umbra(dir + "/umbra/instant.json", "11", 1024, dir + "/instant.####.exr");
    const BlurMatch m =
        compare_blur(rgb_of(dir + "/blurred.0011.exr", "rgba"), rgb_of(dir + "/cycles.0011.exr"),
                     rgb_of(dir + "/instant.0011.exr", "rgba"));
    std::printf("%s shutter: blurred region Umbra / Cycles %.4f, profile %.1f%% of its peak; the "
                "instant %.4f, %.1f%%\n",
                blur.c_str(), m.mean_ratio, 100 * m.profile_error, m.instant_mean_ratio,
                100 * m.instant_profile_error);
    EXPECT_NEAR(m.mean_ratio, 1.0, 0.05);
    EXPECT_LT(m.profile_error, 0.05);
    EXPECT_GT(m.instant_profile_error, 0.05) << "the comparison must see the blur";
}

TEST(BlenderAnimation, MotionBlurCentredOnTheFrameMatchesCycles) {
    expect_blur_matches("center");
}

TEST(BlenderAnimation, MotionBlurStartingOnTheFrameMatchesCycles) {
    expect_blur_matches("start");
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

// d(A, B): the mean over 4 x 4 blocks of the region of |A - B|, relative to B's mean there.
double block_distance(const RgbImage& a, const RgbImage& b, const std::vector<bool>& region) {
    double diff = 0, sum = 0;
    for (int by = 0; by + 4 <= a.h; by += 4)
        for (int bx = 0; bx + 4 <= a.w; bx += 4) {
            double sa = 0, sb = 0;
            bool in = false;
            for (int y = by; y < by + 4; ++y)
                for (int x = bx; x < bx + 4; ++x) {
                    sa += a.lum(x, y), sb += b.lum(x, y);
                    in = in || region[size_t(y) * size_t(a.w) + size_t(x)];
                }
            if (in) diff += std::fabs(sa - sb), sum += sb;
        }
    return sum > 0 ? diff / sum : 0;
}

TEST(BlenderAnimation, VelocityBlurOfAWindBlownPlumeMatchesCycles) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_velocity_blur");
    std::string out;
    ASSERT_EQ(run_command("timeout 900 blender -b --python " + kRoot +
                              "/tests/blender/velocity_blur_scene.py -- " + dir + " 10 256 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command("timeout 300 blender -b " + dir + "/wind.blend --python " + kRoot +
                              "/blender/umbra_export.py -- " + dir + "/umbra/scene.json 2>&1",
                          &out),
              0)
        << out;
    const nlohmann::json doc = nlohmann::json::parse(std::ifstream(dir + "/umbra/scene.json"));
    const nlohmann::json& smoke = doc["objects"][0]["medium"];
    ASSERT_EQ(smoke["velocity_grid"], "velocity") << smoke.dump();
    std::printf("velocity_scale %s\n", smoke["velocity_scale"].dump().c_str());
    const std::string scene = dir + "/umbra/scene.json";
    render_umbra(scene, "10", 256, dir + "/blurred.####.exr");
    render_umbra(scene, "10", 64, dir + "/bare.####.exr", "--remove smoke");
    const RgbImage u = rgb_of(dir + "/blurred.0010.exr", "rgba"),
                   bare = rgb_of(dir + "/bare.0010.exr", "rgba"),
                   blurred = rgb_of(dir + "/cycles_blur.exr"),
                   still = rgb_of(dir + "/cycles_still.exr");
    // The plume: where either Cycles frame differs from the scene without the smoke by 5%.
    std::vector<bool> plume(u.size());
    for (size_t i = 0; i < u.size(); ++i)
        plume[i] = std::fabs(blurred.lum(i) - bare.lum(i)) > 0.05 * bare.lum(i) ||
                   std::fabs(still.lum(i) - bare.lum(i)) > 0.05 * bare.lum(i);
    ASSERT_GT(std::count(plume.begin(), plume.end(), true), 200) << "the plume is in view";
    const double mean_ratio = mean_lum(u, plume) / mean_lum(blurred, plume);
    const double d_blur = block_distance(u, blurred, plume),
                 d_still_cycles = block_distance(still, blurred, plume),
                 d_still_umbra = block_distance(still, u, plume);
    std::printf("plume: Umbra / Cycles (both blurred) %.4f; 4x4 blocks: Umbra blurred to Cycles "
                "blurred %.1f%%, the instant to Cycles blurred %.1f%%, to Umbra blurred %.1f%%\n",
                mean_ratio, 100 * d_blur, 100 * d_still_cycles, 100 * d_still_umbra);
    EXPECT_NEAR(mean_ratio, 1.0, 0.05);
    EXPECT_LT(d_blur, 0.05);
    EXPECT_GT(d_still_cycles, 0.05) << "the comparison must see the blur";
    EXPECT_GT(d_still_umbra, 0.05) << "the comparison must see the blur";
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

// The animated shot through the installed add-on, rendered here and on a loopback farm of a
// coordinator and two workers: the farm's twelve frames are the local ones, bit for bit, and come
// back into the compositor as a sequence (tests/blender/animated_round_trip.py).
TEST(BlenderAnimation, TheShotOnTheFarmIsBitIdenticalToTheLocalRender) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_animation_farm");
    std::string out;
    ASSERT_EQ(run_command("timeout 300 blender -b --python " + kRoot +
                              "/tests/blender/animated_shot.py -- " + dir + "/shot 16 none 0 2>&1",
                          &out),
              0)
        << out;
    const LoopbackFarm farm(dir, 2);
    ASSERT_FALSE(farm.target.empty()) << "the coordinator did not start; see " << dir;
    const std::string& target = farm.target;
    const std::string work = dir + "/work";
    ASSERT_EQ(run_command("BLENDER_USER_SCRIPTS=" + dir + "/bl/scripts BLENDER_USER_CONFIG=" + dir +
                              "/bl/config timeout 600 blender -b " + dir +
                              "/shot/shot.blend --python " + kRoot +
                              "/tests/blender/animated_round_trip.py -- " + UMBRA_ADDON_ZIP + " " +
                              UMBRA_CLI + " " + target + " " + work + " 4 2>&1",
                          &out),
              0)
        << out;
    ASSERT_NE(out.find("animated_round_trip: ok"), std::string::npos) << out;
    for (int f = 1; f <= 12; ++f) {
        const std::string name = frame_file("/Scene/render/Scene.####.exr", f);
        expect_identical_exr(work + "/farm" + name, work + "/local" + name);
    }
    // The frames move: the first and the last differ.
    EXPECT_NE(read_exr(work + "/farm/Scene/render/Scene.0001.exr")[0].image.data,
              read_exr(work + "/farm/Scene/render/Scene.0012.exr")[0].image.data);
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

// What the format cannot hold is one warning line each, naming the object or setting and what
// Umbra does instead; the rest still renders.
TEST(BlenderAnimation, WhatCannotBeAnimatedIsOneWarningLineEach) {
    ASSERT_TRUE(have_blender()) << "Debian's blender is missing (deploy/install-deps.sh)";
    const std::string dir = make_temp_dir("blender_animation_warnings");
    std::string out;
    ASSERT_EQ(run_command("timeout 300 blender -b --python " + kRoot +
                              "/tests/blender/animation_warnings_scene.py -- " + dir + " 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command("timeout 300 blender -b " + dir + "/warnings.blend --python " + kRoot +
                              "/blender/umbra_export.py -- " + dir + "/umbra/scene.json 2>&1",
                          &out),
              0)
        << out;
    for (const std::string& w : std::vector<std::string>{
             "warning: render: the motion blur shutter curve is not flat; Umbra's shutter is open "
             "evenly over its interval",
             "warning: render: rolling shutter is not supported; every row sees the whole shutter",
             "warning: grower: its topology changes within the shutter on frames 1-6: no "
             "deformation blur there",
             "warning: pad: instances move per frame but are not motion-blurred"}) {
        const size_t at = out.find(w);
        EXPECT_NE(at, std::string::npos) << w << "\n" << out;
        if (at != std::string::npos)
            EXPECT_EQ(out.find(w, at + 1), std::string::npos) << "said twice: " << w;
    }
    render_umbra(dir + "/umbra/scene.json", "3", 2, dir + "/w.####.exr");
}

} // namespace
} // namespace umbra::test
