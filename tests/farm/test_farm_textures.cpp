// Textures travel as assets: a textured scene submitted to a coordinator and a worker process
// on loopback (the PNG uploaded, content-addressed, fetched into the worker's cache) renders
// bit-identical to `umbra render`, and a scene whose texture is missing is refused at
// submission with the JSON path and the file.
#include <filesystem>
#include <gtest/gtest.h>
#include <memory>

#include "tests/farm_processes.h"
#include "tests/test_support.h"

namespace umbra::test {
namespace {

void write_checker(const std::string& path) {
    const int n = 32;
    std::vector<float> px(size_t(n) * n * 3);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const bool on = ((x / 8) + (y / 8)) % 2;
            float* p = &px[(size_t(y) * n + x) * 3];
            p[0] = on ? 0.86f : 0.16f, p[1] = on ? 0.7f : 0.24f, p[2] = on ? 0.35f : 0.55f;
        }
    write_image(path, n, n, 3, px, PixelFormat::U8);
}

// A coordinator (output root DIR/out) and one worker (cache DIR/cache) on loopback.
struct LoopbackFarm {
    Process coordinator;
    std::string target;
    std::unique_ptr<Process> worker;
    explicit LoopbackFarm(const std::string& dir)
        : coordinator({UMBRA_COORDINATOR, "--listen", "127.0.0.1:0", "--port-file", dir + "/port",
                       "--data", dir + "/data", "--output-root", dir + "/out", "--validator",
                       UMBRA_VALIDATE},
                      dir + "/coordinator.log") {
        const std::string port = wait_for_file(dir + "/port", 20);
        if (port.empty()) return;
        target = "127.0.0.1:" + port;
        worker = std::make_unique<Process>(
            std::vector<std::string>{UMBRA_WORKER, "--coordinator", target, "--threads", "2",
                                     "--cache", dir + "/cache", "--name", "w"},
            dir + "/w.log");
    }
};

const char* kScene = R"({
  "render": {"resolution": [64, 48], "spp": 4},
  "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
  "materials": {"checker": {"type": "diffuse", "albedo": {"texture": "textures/checker.png"}},
                "rough": {"type": "conductor",
                          "roughness": {"texture": "textures/checker.png", "channel": "g"}}},
  "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": "checker",
               "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]},
              {"name": "ball", "shape": {"type": "sphere"}, "material": "rough",
               "transform": [{"scale": 0.5}, {"translate": [0, 0.5, 0]}]}],
  "lights": [{"type": "point", "position": [1, 3, 1], "intensity": 12}],
  "shadow_layers": {"casters": ["ball"]}})";

TEST(FarmTextures, ATexturedSceneRendersOnTheFarmBitIdenticalToLocal) {
    const std::string dir = make_temp_dir("farm_textures");
    std::filesystem::create_directories(dir + "/shot/textures");
    write_checker(dir + "/shot/textures/checker.png");
    write_file(dir + "/shot", "scene.json", kScene);
    LoopbackFarm farm(dir);
    ASSERT_FALSE(farm.target.empty()) << "the coordinator did not start; see " << dir;
    const std::string& target = farm.target;
    std::string out;
    ASSERT_EQ(run_command("timeout 120 " + std::string(UMBRA_CLI) + " submit " + dir +
                              "/shot/scene.json --coordinator " + target +
                              " --tile 16 -o tex.exr --wait 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + dir + "/shot/scene.json -o " + dir +
                              "/local.exr -q --no-preview 2>&1",
                          &out),
              0)
        << out;
    expect_identical_exr(dir + "/out/tex.exr", dir + "/local.exr");
    // The worker read the texture from its cache, as a blob.
    size_t blobs = 0;
    for (const auto& e : std::filesystem::recursive_directory_iterator(dir + "/cache"))
        blobs += e.is_regular_file();
    EXPECT_GE(blobs, 2u) << "the scene and the texture";

    // A texture missing from the folder: refused before anything is queued.
    std::filesystem::remove(dir + "/shot/textures/checker.png");
    EXPECT_NE(run_command("timeout 60 " + std::string(UMBRA_CLI) + " submit " + dir +
                              "/shot/scene.json --coordinator " + target + " -o tex2.exr 2>&1",
                          &out),
              0);
    EXPECT_NE(out.find("materials.checker.albedo.texture"), std::string::npos) << out;
    EXPECT_NE(out.find("checker.png"), std::string::npos) << out;
}

// A scene naming files beside its folder ("../../textures/checker.png", as a shot folder next
// to a shared library of textures and caches): `umbra submit` ships them under the common root,
// the names relative to it, and the frame is bit-identical to a local render. An absolute name
// is refused with the JSON path, before anything is uploaded.
TEST(FarmTextures, FilesOutsideTheScenesFolderTravelUnderTheirCommonRoot) {
    const std::string dir = make_temp_dir("farm_outside");
    std::filesystem::create_directories(dir + "/project/library/textures");
    std::filesystem::create_directories(dir + "/project/shots/sh010");
    write_checker(dir + "/project/library/textures/checker.png");
    std::string scene = kScene;
    const std::string from = "textures/checker.png", to = "../../library/textures/checker.png";
    for (size_t at; (at = scene.find("\"" + from)) != std::string::npos;)
        scene.replace(at + 1, from.size(), to);
    write_file(dir + "/project/shots/sh010", "scene.json", scene);
    LoopbackFarm farm(dir);
    ASSERT_FALSE(farm.target.empty()) << "the coordinator did not start; see " << dir;
    std::string out;
    ASSERT_EQ(run_command("timeout 120 " + std::string(UMBRA_CLI) + " submit " + dir +
                              "/project/shots/sh010/scene.json --coordinator " + farm.target +
                              " --tile 32 -o outside.exr --wait 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + dir +
                              "/project/shots/sh010/scene.json -o " + dir +
                              "/local.exr -q --no-preview 2>&1",
                          &out),
              0)
        << out;
    expect_identical_exr(dir + "/out/outside.exr", dir + "/local.exr");
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " status --coordinator " + farm.target + " 2>&1",
                          &out),
              0)
        << out;
    EXPECT_NE(out.find("shots/sh010/scene.json"), std::string::npos)
        << "the scene keeps its folder below the root\n"
        << out;

    std::string absolute = scene;
    for (size_t at; (at = absolute.find(to)) != std::string::npos;)
        absolute.replace(at, to.size(), dir + "/project/library/textures/checker.png");
    write_file(dir + "/project/shots/sh010", "absolute.json", absolute);
    EXPECT_NE(run_command("timeout 60 " + std::string(UMBRA_CLI) + " submit " + dir +
                              "/project/shots/sh010/absolute.json --coordinator " + farm.target +
                              " -o abs.exr 2>&1",
                          &out),
              0);
    EXPECT_NE(out.find("materials.checker.albedo.texture: '" + dir +
                       "/project/library/textures/checker.png' is an absolute path"),
              std::string::npos)
        << out;
}

// The fire scene: a Blender-style grid set per frame (density, flame, temperature, colour) and a
// textured principled floor travel as assets; two frames render on the farm bit-identical to
// local renders.
TEST(FarmTextures, TheFireSceneRendersOnTheFarmBitIdenticalToLocal) {
    const std::string dir = make_temp_dir("farm_fire");
    const std::string scene = std::string(UMBRA_SOURCE_DIR) + "/scenes/fire/scene.json";
    LoopbackFarm farm(dir);
    ASSERT_FALSE(farm.target.empty()) << "the coordinator did not start; see " << dir;
    const std::string& target = farm.target;
    const std::string opts = " --frames 3-4 --resolution 48x36 --spp 2";
    std::string out;
    ASSERT_EQ(run_command("timeout 180 " + std::string(UMBRA_CLI) + " submit " + scene +
                              " --coordinator " + target + opts +
                              " --tile 16 -o fire.####.exr --wait 2>&1",
                          &out),
              0)
        << out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + scene + opts + " -o " + dir +
                              "/local.####.exr -q --no-preview 2>&1",
                          &out),
              0)
        << out;
    for (const char* f : {"0003", "0004"})
        expect_identical_exr(dir + "/out/fire." + f + ".exr", dir + "/local." + f + ".exr");
}

} // namespace
} // namespace umbra::test
