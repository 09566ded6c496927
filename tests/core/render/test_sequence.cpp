// Sequences (frame range, per-frame assets, keyframes) and the job path shared by local mode and
// the farm: canonical tasks, sample splits, multi-threaded tiles.
#include <gtest/gtest.h>

#include "core/io/exr_io.h"
#include "core/job/job_spec.h"
#include "core/job/local_job.h"
#include "core/render/render_tile.h"
#include <filesystem>

#include "core/scene/scene_assets.h"
#include "core/scene/sequence.h"
#include "proto/wire/spec_convert.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

using nlohmann::json;

TEST(Sequence, FramePatternsArePadded) {
    EXPECT_EQ(expand_frame_pattern("smoke.####.vdb", 7), "smoke.0007.vdb");
    EXPECT_EQ(expand_frame_pattern("a#b##", 12), "a12b12");
    EXPECT_EQ(expand_frame_pattern("f.##.exr", 123), "f.123.exr");
    EXPECT_EQ(expand_frame_pattern("plain.vdb", 3), "plain.vdb");
    EXPECT_EQ(expand_frame_pattern("n.###", -4), "n.-004");
}

TEST(Sequence, KeyframesInterpolateAndHold) {
    const json doc = json::parse(R"({"camera": {"fov": {"keyframes": [
        {"frame": 1, "value": 20}, {"frame": 11, "value": 40}]},
        "eye": {"keyframes": [{"frame": 1, "value": [0, 0, 0]}, {"frame": 5, "value": [4, 8, 0]}]}}})");
    EXPECT_DOUBLE_EQ(resolve_keyframes(doc, 6, "s.json")["camera"]["fov"].get<double>(), 30);
    EXPECT_DOUBLE_EQ(resolve_keyframes(doc, 0, "s.json")["camera"]["fov"].get<double>(), 20);
    EXPECT_DOUBLE_EQ(resolve_keyframes(doc, 99, "s.json")["camera"]["fov"].get<double>(), 40);
    EXPECT_EQ(resolve_keyframes(doc, 2, "s.json")["camera"]["eye"], json::parse("[1.0, 2.0, 0.0]"));
}

void expect_refused(const std::string& text, const std::string& needle) {
    try {
        resolve_keyframes(json::parse(text), 1, "s.json");
        ADD_FAILURE() << "accepted: " << text;
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("s.json"), std::string::npos) << e.what();
    }
}

TEST(Sequence, BadKeyframesAreRefusedWithTheirPath) {
    expect_refused(
        R"({"a": {"keyframes": [{"frame": 1, "value": [1, 2]}, {"frame": 2, "value": [1]}]}})",
        "keyframes[1].value: keyframe values differ in length");
    expect_refused(R"({"a": {"keyframes": [{"frame": 3, "value": 1}, {"frame": 2, "value": 2}]}})",
                   "a.keyframes[1].frame: keyframes must be in increasing frame order");
    expect_refused(R"({"a": {"keyframes": []}})", "a.keyframes: expected a non-empty array");
    expect_refused(R"({"render": {"spp": {"keyframes": [{"frame": 1, "value": 4}]}}})",
                   "render.spp: render settings cannot be keyframed");
    expect_refused(R"({"a": {"keyframes": [{"frame": 1, "value": {"type": "x"}},
                                             {"frame": 2, "value": {"type": "y"}}]}})",
                   "keyframe values differ");
}

const char* kAnimated = R"({
  "render": {"resolution": [24, 16], "spp": 6, "frames": [1, 3]},
  "camera": {"keyframes": [{"frame": 1, "value": {"eye": [0, 2, 4], "target": [0, 0, 0]}},
                           {"frame": 3, "value": {"eye": [1, 2, 4], "target": [0, 0, 0]}}]},
  "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
               "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}},
              {"name": "ball", "shape": {"type": "sphere", "radius": 0.4, "center": [0, 0.5, 0]},
               "material": {"type": "diffuse"},
               "transform": {"keyframes": [{"frame": 1, "value": {"translate": [-0.5, 0, 0]}},
                                           {"frame": 3, "value": {"translate": [0.5, 0, 0]}}]}}],
  "lights": [{"type": "point", "position": [{"keyframes": [{"frame": 1, "value": 1}]}, 3, 1],
              "intensity": 5}],
  "shadow_layers": {"casters": ["ball"]}
})";

TEST(Sequence, FramesOutsideTheRangeAreRefused) {
    const std::string dir = make_temp_dir("seq");
    const std::string path = write_file(dir, "anim.json", kAnimated);
    LoadOptions lo;
    lo.frame = 4;
    try {
        load_scene(path, {}, lo);
        FAIL() << "frame 4 accepted";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("outside the scene's range 1-3"), std::string::npos)
            << e.what();
    }
    EXPECT_EQ(load_scene(path)->frame, 1);
    JobSpec spec;
    spec.output = "x.exr";
    EXPECT_THROW(resolve_job_spec(spec, load_scene(path)->frames), std::invalid_argument)
        << "three frames into one file must be refused";
}

TEST(Sequence, PerFrameAssetsAreListedAndMissingOnesNamed) {
    const std::string dir = make_temp_dir("seq_assets");
    write_file(dir, "m.0001.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    write_file(dir, "m.0002.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string path = write_file(dir, "s.json", R"({
      "render": {"frames": [1, 3]}, "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "objects": [{"name": "m", "shape": {"type": "mesh", "file": "m.####.obj"},
                   "material": {"type": "diffuse"}}],
      "lights": [{"type": "point", "position": [0, 0, 2], "intensity": 1}]})");
    EXPECT_EQ(list_scene_assets(path, {1, 2}, true).size(), 2u);
    try {
        list_scene_assets(path, {1, 2, 3}, true);
        FAIL() << "missing frame 3 not noticed";
    } catch (const SceneError& e) {
        EXPECT_NE(std::string(e.what()).find("objects[0].shape.file: file not found"),
                  std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("(frame 3)"), std::string::npos) << e.what();
    }
    EXPECT_EQ(asset_name_problem("../etc/passwd"), "'../etc/passwd' leaves the scene's folder");
    EXPECT_FALSE(asset_name_problem("/etc/passwd").empty());
    EXPECT_TRUE(asset_name_problem("a/../b.vdb").empty());
}

// render.frame_step (Blender's Frame Step): every Nth frame of the range, and only those
// frames' files are needed; --frame-step (JobSpec::frame_step) overrides it.
TEST(Sequence, AFrameStepRendersEveryNthFrameAndNeedsOnlyTheirFiles) {
    const std::string dir = make_temp_dir("seq_step");
    for (const char* f : {"m.0001.obj", "m.0003.obj", "m.0005.obj"})
        write_file(dir, f, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
    const std::string path = write_file(dir, "s.json", R"({
      "render": {"frames": [1, 5], "frame_step": 2, "resolution": [8, 8], "spp": 1},
      "camera": {"eye": [0, 0, 3], "target": [0, 0, 0]},
      "objects": [{"name": "m", "shape": {"type": "mesh", "file": "m.####.obj"},
                   "material": {"type": "diffuse"}}],
      "lights": [{"type": "point", "position": [0, 0, 2], "intensity": 1}]})");
    JobSpec spec;
    spec.output = dir + "/f.####.exr";
    resolve_job_spec(spec, load_scene(path)->frames);
    EXPECT_EQ(spec.frame_step, 2);
    EXPECT_EQ(spec.frames(), (std::vector<int>{1, 3, 5}));
    EXPECT_EQ(spec.frame_count(), 3);
    EXPECT_EQ(list_scene_assets(path, spec.frames(), true).size(), 3u) << "frames 2 and 4 unused";
    run_local_job(path, spec, 1);
    for (int f : {1, 3, 5})
        EXPECT_TRUE(std::filesystem::exists(dir + "/f.000" + std::to_string(f) + ".exr")) << f;
    for (int f : {2, 4})
        EXPECT_FALSE(std::filesystem::exists(dir + "/f.000" + std::to_string(f) + ".exr")) << f;
    JobSpec every;
    every.frame_step = 1;
    every.output = dir + "/g.####.exr";
    resolve_job_spec(every, load_scene(path)->frames);
    EXPECT_EQ(every.frame_count(), 5);
    EXPECT_THROW(list_scene_assets(path, every.frames(), true), SceneError) << "m.0002.obj";
    const JobSpec back = wire::from_proto(wire::to_proto(spec));
    EXPECT_EQ(back.frame_step, 2) << "the step goes to the farm";
    JobSpec bad;
    bad.frame_step = -1;
    bad.output = "x.####.exr";
    EXPECT_THROW(resolve_job_spec(bad, load_scene(path)->frames), std::invalid_argument);
}

TEST(JobPath, ParallelTileIsBitIdenticalToOneThread) {
    auto scene = scene_from_json(kAnimated);
    const TileTask t{1, 3, 2, 21, 15, 0, 6};
    const TileResult a = render_tile(*scene, t), b = render_tile_parallel(*scene, t, 3);
    EXPECT_EQ(a.sums, b.sums);
    EXPECT_EQ(a.layer_begin, b.layer_begin);
    ASSERT_EQ(a.layers.size(), b.layers.size());
    for (size_t i = 0; i < a.layers.size(); ++i) {
        EXPECT_EQ(a.layers[i].layer, b.layers[i].layer);
        for (int c = 0; c < 3; ++c) EXPECT_EQ(a.layers[i].rgb[c], b.layers[i].rgb[c]);
    }
    EXPECT_THROW(render_tile_parallel(*scene, t, 2, [] { return true; }), RenderCancelled);
}

TEST(JobPath, SampleSplitsCoverEverySampleOnce) {
    auto scene = scene_from_json(kAnimated);
    JobSpec spec;
    spec.tile = 10;
    spec.sample_splits = 4;
    const auto tasks = job_frame_tasks(*scene, spec);
    ASSERT_EQ(tasks.size(), size_t(3 * 2 * 4)); // 24x16 in 10px tiles, 4 splits of 6 spp
    std::vector<int> covered(24 * 16, 0);
    for (const TileTask& t : tasks)
        for (int y = t.y0; y < t.y1; ++y)
            for (int x = t.x0; x < t.x1; ++x) covered[y * 24 + x] += t.sample_end - t.sample_begin;
    for (int c : covered) EXPECT_EQ(c, 6);
}

TEST(JobPath, LocalSequenceAnimatesAndSplitsChangeNothingButRounding) {
    const std::string dir = make_temp_dir("seq_local");
    const std::string path = write_file(dir, "anim.json", kAnimated);
    JobSpec spec;
    spec.output = dir + "/f.####.exr";
    resolve_job_spec(spec, load_scene(path)->frames);
    EXPECT_EQ(spec.first_frame, 1);
    EXPECT_EQ(spec.last_frame, 3);
    run_local_job(path, spec, 2);
    const auto f1 = read_exr(dir + "/f.0001.exr"), f3 = read_exr(dir + "/f.0003.exr");
    ASSERT_EQ(f1.size(), 2u); // rgba + shadow_ball
    // Keyframes are evaluated per frame: frame 3 is bit for bit the scene written with frame 3's
    // values (the frame number seeds the sampler, so it alone would make frames differ), and
    // differs from the scene frozen at frame 1's values.
    auto fixed = [&](const char* eye_x, const char* ball_x, const std::string& out) {
        json doc = json::parse(kAnimated);
        doc["camera"] =
            json::parse(std::string(R"({"eye": [)") + eye_x + R"(, 2, 4], "target": [0, 0, 0]})");
        doc["objects"][1]["transform"] =
            json::parse(std::string(R"({"translate": [)") + ball_x + ", 0, 0]}");
        doc["lights"][0]["position"] = {1, 3, 1};
        const std::string p = write_file(dir, out + ".json", doc.dump());
        JobSpec one;
        one.output = dir + "/" + out + ".####.exr";
        one.first_frame = one.last_frame = 3;
        resolve_job_spec(one, load_scene(p)->frames);
        run_local_job(p, one, 2);
        return read_exr(dir + "/" + out + ".0003.exr");
    };
    EXPECT_EQ(fixed("1", "0.5", "at3")[0].image.data, f3[0].image.data);
    EXPECT_NE(fixed("0", "-0.5", "at1")[0].image.data, f3[0].image.data);
    // The same frames with tasks split by sample range: identical up to float rounding of sums.
    JobSpec split = spec;
    split.sample_splits = 3;
    split.output = dir + "/s.####.exr";
    run_local_job(path, split, 2);
    const auto s1 = read_exr(dir + "/s.0001.exr");
    ASSERT_EQ(s1[0].image.data.size(), f1[0].image.data.size());
    for (size_t i = 0; i < s1[0].image.data.size(); ++i)
        EXPECT_NEAR(s1[0].image.data[i], f1[0].image.data[i],
                    1e-5f * (1 + std::abs(f1[0].image.data[i])));
}

} // namespace
} // namespace umbra::test
