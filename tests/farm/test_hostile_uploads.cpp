// Hostile uploads through the public API, to a real coordinator process: truncated, garbled and
// size-bomb files of every kind the scene format reads (OpenVDB, PLY, OBJ, EXR). Each submission
// must be answered within the validation timeout with a short error naming the file; the
// coordinator's memory must not move (its validation runs in a child process with limits), and
// a good job submitted afterwards must render.
#include <gtest/gtest.h>

#include <fstream>
#include <openvdb/openvdb.h>
#include <sstream>

#include "core/io/exr_io.h"
#include "tests/farm_fixture.h"
#include "tests/farm_processes.h"

namespace umbra::test {
namespace {

std::string file_bytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

std::string vdb_bytes(const std::string& dir, const std::vector<openvdb::Coord>& voxels) {
    openvdb::initialize();
    auto grid = openvdb::FloatGrid::create(0.0f);
    grid->setName("density");
    auto acc = grid->getAccessor();
    for (const auto& c : voxels) acc.setValue(c, 1.0f);
    const std::string path = dir + "/tmp.vdb";
    openvdb::io::File f(path);
    f.write({grid});
    f.close();
    return file_bytes(path);
}

std::string ball_vdb(const std::string& dir) {
    std::vector<openvdb::Coord> v;
    for (int i = -10; i <= 10; ++i)
        for (int j = -10; j <= 10; ++j)
            for (int k = -10; k <= 10; ++k)
                if (i * i + j * j + k * k <= 100) v.emplace_back(i, j, k);
    return vdb_bytes(dir, v);
}

std::string exr_bytes(const std::string& dir) {
    Image img;
    img.width = 64, img.height = 32;
    img.channel_names = {"R", "G", "B", "A"};
    img.data.assign(size_t(64) * 32 * 4, 0.5f);
    write_exr(dir + "/tmp.exr", {{"rgba", &img, {{"R", 0}, {"G", 1}, {"B", 2}, {"A", 3}}, {}}},
              ExrCompression::None);
    return file_bytes(dir + "/tmp.exr");
}

struct HostileUploads : FarmFixture {
    std::unique_ptr<Process> process;
    void SetUp() override {
        dir = make_temp_dir("hostile");
        process = std::make_unique<Process>(
            std::vector<std::string>{UMBRA_COORDINATOR, "--listen", "127.0.0.1:0", "--port-file",
                                     dir + "/port", "--data", dir + "/data", "--output-root",
                                     dir + "/out", "--validate-timeout-seconds", "10",
                                     "--validate-max-cpu-seconds", "8", "--validate-max-memory-mb",
                                     "1024", "--max-attempts", "2"},
            dir + "/coordinator.log");
        target = "127.0.0.1:" + wait_for_file(dir + "/port", 20);
        channel = wire::make_channel(target);
    }
    void TearDown() override { process->stop(); }

    // The coordinator's resident memory, from the kernel.
    uint64_t rss_mb(const char* field = "VmRSS:") const {
        std::ifstream in("/proc/" + std::to_string(process->pid()) + "/status");
        std::string line;
        while (std::getline(in, line))
            if (line.rfind(field, 0) == 0)
                return std::stoull(line.substr(std::strlen(field))) / 1024;
        return 0;
    }

    grpc::Status submit_with(const std::string& scene,
                             const std::vector<std::pair<std::string, std::string>>& files,
                             std::string* job) {
        bool stored = false;
        v1::Asset s = upload(scene, &stored);
        s.set_name("scene.json");
        v1::SubmitJobRequest req;
        JobSpec spec;
        spec.output = "hostile.####.exr";
        spec.width = spec.height = 16;
        *req.mutable_spec() = wire::to_proto(spec);
        req.set_scene("scene.json");
        *req.add_assets() = s;
        for (const auto& [name, bytes] : files) {
            v1::Asset a = upload(bytes, &stored);
            a.set_name(name);
            *req.add_assets() = a;
        }
        auto stub = v1::JobService::NewStub(channel);
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 60);
        v1::SubmitJobResponse resp;
        const grpc::Status st = stub->SubmitJob(&ctx, req, &resp);
        *job = resp.job_id();
        return st;
    }
};

std::string scene_with(const std::string& object) {
    return R"({"render": {"resolution": [16, 16], "spp": 1},
      "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
      "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
                   "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}})" +
           object + R"(],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3})" +
           (object.find("sky") != std::string::npos ? "" : "") + "]}";
}

TEST_F(HostileUploads, EveryHostileFileIsRefusedQuicklyAndTheCoordinatorStaysSmall) {
    const std::string ball = ball_vdb(dir);
    std::string garbled = ball;
    for (size_t i = 300; i < garbled.size(); i += 3) garbled[i] = char(garbled[i] ^ 0x5a);
    const std::string exr = exr_bytes(dir);
    std::string window_bomb = exr;
    const std::string key = std::string("dataWindow\0box2i\0", 17);
    const size_t at = window_bomb.find(key);
    ASSERT_NE(at, std::string::npos);
    const int32_t big = 1 << 30;
    std::memcpy(&window_bomb[at + key.size() + 4 + 8], &big, 4);  // xMax
    std::memcpy(&window_bomb[at + key.size() + 4 + 12], &big, 4); // yMax
    const std::string medium = R"(, {"name": "smoke", "medium": {"type": "vdb", "file": "FILE"}})";
    const std::string mesh =
        R"(, {"name": "thing", "shape": {"type": "mesh", "file": "FILE"}, "material": {"type": "diffuse"}})";
    const std::string ply_header =
        "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
        "property float y\nproperty float z\nelement face 1\nproperty list uchar int "
        "vertex_indices\nend_header\n";
    struct Case {
        std::string name, object, bytes;
    };
    const std::vector<Case> cases = {
        {"truncated.vdb", medium, ball.substr(0, 2048)},
        {"garbled.vdb", medium, garbled},
        {"empty.vdb", medium, ""},
        {"count_bomb.ply", mesh, ply_header + std::string(24, '\1')},
        {"truncated.ply", mesh, ply_header.substr(0, 60)},
        {"garbage.obj", mesh,
         "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3000000000\n" + garbled.substr(0, 500)},
        {"truncated.exr", "", exr.substr(0, exr.size() / 2)},
        {"window_bomb.exr", "", window_bomb},
    };
    const uint64_t rss_before = rss_mb();
    for (const Case& c : cases) {
        std::string scene;
        if (c.object.empty()) {
            scene = scene_with("");
            scene.insert(scene.rfind(']'),
                         R"(, {"type": "environment", "file": ")" + c.name + "\"}");
        } else {
            std::string o = c.object;
            o.replace(o.find("FILE"), 4, c.name);
            scene = scene_with(o);
        }
        std::string job;
        const auto t0 = std::chrono::steady_clock::now();
        const grpc::Status st = submit_with(scene, {{c.name, c.bytes}}, &job);
        const double seconds =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        EXPECT_FALSE(st.ok()) << c.name << " was accepted";
        EXPECT_EQ(st.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << c.name;
        EXPECT_LE(st.error_message().size(), 1024u) << c.name;
        EXPECT_NE(st.error_message().find(c.name), std::string::npos)
            << c.name << ": " << st.error_message();
        EXPECT_LT(seconds, 15.0) << c.name;
        std::printf("[hostile] %-16s %5.2f s  %s\n", c.name.c_str(), seconds,
                    st.error_message().substr(0, 200).c_str());
        EXPECT_LT(rss_mb(), 500u) << "after " << c.name;
    }
    // Memory did not move: no asset was parsed in the coordinator.
    EXPECT_LT(rss_mb(), rss_before + 50) << "before " << rss_before << " MB";
    EXPECT_LT(rss_mb("VmHWM:"), 500u);

    Process worker(
        {UMBRA_WORKER, "--coordinator", target, "--cache", dir + "/cache", "--name", "w"},
        dir + "/worker.log");
    std::string job;
    // A good job afterwards renders (with a mesh: its format comes from the asset's name; and an
    // image environment), merged without the coordinator reading those files, bit-identical to
    // `umbra render` of the same scene.
    std::string good = scene_with(
        R"(, {"name": "smoke", "medium": {"type": "vdb", "file": "ball.vdb"}, "transform": {"scale": 0.05}},
           {"name": "thing", "shape": {"type": "mesh", "file": "tri.obj"}, "material": {"type": "diffuse"}})");
    good.insert(good.rfind(']'), R"(, {"type": "environment", "file": "sky.exr"})");
    const std::string tri = "v 0 0.5 0\nv 1 0.5 0\nv 0 0.5 1\nf 1 2 3\n";
    const grpc::Status st =
        submit_with(good, {{"ball.vdb", ball}, {"tri.obj", tri}, {"sky.exr", exr}}, &job);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(wait_job(job).state(), v1::JOB_DONE);
    const std::string local = dir + "/local";
    std::filesystem::create_directories(local);
    write_file(local, "scene.json", good);
    write_file(local, "ball.vdb", ball);
    write_file(local, "tri.obj", tri);
    write_file(local, "sky.exr", exr);
    std::string out;
    ASSERT_EQ(run_command(std::string(UMBRA_CLI) + " render " + local +
                              "/scene.json --resolution 16x16 --tile 64 -q --no-preview -o " +
                              local + "/local.exr 2>&1",
                          &out),
              0)
        << out;
    expect_identical_exr(dir + "/out/hostile.0001.exr", local + "/local.exr");
}

// Validation reads the first frame; a later frame's damaged file reaches a worker. Under
// --max-memory the worker fails the task with the file named (instead of growing without bound),
// the fault policy fails the job after its attempts, and the worker lives on for the next job.
TEST_F(HostileUploads, AWorkerUnderItsMemoryLimitFailsTheJobWithTheFileNamedAndLivesOn) {
    const std::string ball = ball_vdb(dir);
    std::string garbled = ball;
    for (size_t i = 300; i < garbled.size(); i += 3) garbled[i] = char(garbled[i] ^ 0x5a);
    Process worker({UMBRA_WORKER, "--coordinator", target, "--cache", dir + "/cache", "--name", "w",
                    "--threads", "1", "--max-memory", "1536"},
                   dir + "/worker.log");
    const std::string scene = R"({"render": {"resolution": [16, 16], "spp": 1, "frames": [1, 2]},
      "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
      "objects": [{"name": "smoke", "medium": {"type": "vdb", "file": "smoke.####.vdb"}, "transform": {"scale": 0.05}}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3}]})";
    std::string job;
    grpc::Status st =
        submit_with(scene, {{"smoke.0001.vdb", ball}, {"smoke.0002.vdb", garbled}}, &job);
    ASSERT_TRUE(st.ok()) << "the first frame is fine: " << st.error_message();
    const v1::JobStatus failed = wait_job(job);
    ASSERT_EQ(failed.state(), v1::JOB_FAILED) << failed.error();
    EXPECT_NE(failed.error().find("smoke.0002.vdb"), std::string::npos) << failed.error();
    EXPECT_NE(failed.error().find("out of memory"), std::string::npos) << failed.error();
    EXPECT_LE(failed.error().size(), 1024u);
    EXPECT_FALSE(worker.wait_exit(0.1).has_value()) << "the worker died";
    st = submit_with(R"({"render": {"resolution": [16, 16], "spp": 1},
      "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
      "objects": [{"name": "smoke", "medium": {"type": "vdb", "file": "ball.vdb"}, "transform": {"scale": 0.05}}],
      "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3}]})",
                     {{"ball.vdb", ball}}, &job);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_EQ(wait_job(job).state(), v1::JOB_DONE);
}

} // namespace
} // namespace umbra::test
