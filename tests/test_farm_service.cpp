// The coordinator's services in-process over a real loopback socket: submission validation,
// asset dedup across jobs, and a 1023-layer tile (tens of MB) crossing the wire in chunks and
// merged into its frame.
#include <chrono>
#include <filesystem>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>
#include <thread>

#include "coordinator/coordinator.h"
#include "core/film/tile_codec.h"
#include "core/io/exr_io.h"
#include "core/job/job_spec.h"
#include "proto/wire/channel.h"
#include "proto/wire/sha256.h"
#include "proto/wire/spec_convert.h"
#include "tests/farm_fixture.h"
#include "tests/test_support.h"
#include "umbra/v1/assets.grpc.pb.h"
#include "umbra/v1/jobs.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace umbra::test {
namespace {

TEST_F(FarmFixture, AnAssetIsUploadedOnceForTwoJobs) {
    bool stored = false;
    const v1::Asset a = upload("some asset bytes", &stored);
    EXPECT_TRUE(stored);
    EXPECT_TRUE(missing({a.sha256()}).empty());
    upload("some asset bytes", &stored);
    EXPECT_FALSE(stored) << "the second upload of the same content must not store it again";
    std::string j1, j2;
    ASSERT_TRUE(submit(kSimple, "a.exr", &j1).ok());
    const std::string scene_hash = [] {
        wire::Sha256 h;
        h.update(kSimple, strlen(kSimple));
        return h.hex();
    }();
    EXPECT_TRUE(missing({scene_hash}).empty()) << "a second job finds the scene already there";
    ASSERT_TRUE(submit(kSimple, "b.exr", &j2).ok());
    EXPECT_NE(j1, j2);
    EXPECT_EQ(std::distance(std::filesystem::recursive_directory_iterator(dir + "/data/blobs"),
                            std::filesystem::recursive_directory_iterator()) -
                  2 /* two shard folders */,
              2)
        << "two blobs: the asset and the scene";
}

TEST_F(FarmFixture, AWrongHashIsRefused) {
    auto stub = v1::AssetService::NewStub(channel);
    grpc::ClientContext ctx;
    v1::UploadBlobResponse resp;
    auto w = stub->UploadBlob(&ctx, &resp);
    v1::UploadBlobChunk m;
    m.mutable_header()->set_sha256(std::string(64, 'a'));
    m.mutable_header()->set_size(3);
    w->Write(m);
    v1::UploadBlobChunk d;
    d.set_data("abc");
    w->Write(d);
    w->WritesDone();
    const grpc::Status s = w->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("does not match"), std::string::npos) << s.error_message();
    EXPECT_EQ(missing({std::string(64, 'a')}).size(), 1u);
}

TEST_F(FarmFixture, BadSubmissionsAreRefusedBeforeQueuing) {
    std::string id;
    grpc::Status s = submit(R"({"camera": {"eye": [0, 0, 1], "target": [0, 0, 0]},
        "objects": [{"name": "x", "shape": {"type": "quad"}, "material": {"type": "diffuse",
                     "albedo": 7}}], "lights": [{"type": "point", "position": [0,0,1]}]})",
                            "a.exr", &id);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("scene.json: objects[0].material.albedo"), std::string::npos)
        << s.error_message();
    s = submit(kSimple, "../escape.exr", &id);
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT);
    EXPECT_NE(s.error_message().find("leaves"), std::string::npos) << s.error_message();
    auto jobs = v1::JobService::NewStub(channel);
    grpc::ClientContext ctx;
    v1::ListJobsResponse list;
    ASSERT_TRUE(jobs->ListJobs(&ctx, {}, &list).ok());
    EXPECT_EQ(list.jobs_size(), 0) << "nothing may be queued by a refused submission";
}

// Ten casters: 1023 layers. The tile below touches every layer at every pixel.
std::string ten_casters() {
    std::string objs =
        R"({"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
               "transform": [{"scale": 3}, {"rotate": {"axis": [1, 0, 0], "angle": -90}}]})";
    std::string names;
    for (int i = 0; i < 10; ++i) {
        objs += ", {\"name\": \"b" + std::to_string(i) +
                "\", \"shape\": {\"type\": \"sphere\", \"radius\": 0.08, \"center\": [" +
                std::to_string(-0.9 + 0.2 * i) +
                ", 0.3, 0]}, \"material\": {\"type\": \"diffuse\"}}";
        names += std::string(i ? "," : "") + "\"b" + std::to_string(i) + "\"";
    }
    return R"({"render": {"resolution": [32, 32], "spp": 1},
      "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]}, "objects": [)" +
           objs + R"(], "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3}],
      "shadow_layers": {"casters": [)" +
           names + "]}}";
}

TEST_F(FarmFixture, A1023LayerTileCrossesTheWireAndIsMerged) {
    std::string job;
    const grpc::Status s = submit(ten_casters(), "big.exr", &job);
    ASSERT_TRUE(s.ok()) << s.error_message();
    const std::string worker = register_worker("test");
    v1::LeaseTaskResponse lease;
    ASSERT_TRUE(this->lease(worker, &lease).ok());
    ASSERT_TRUE(lease.granted());
    const TileTask task = wire::from_proto(lease.task());
    ASSERT_EQ(task.width() * task.height(), 32 * 32);
    // Every layer at every pixel: 1024 px x 1023 layers, ~29 MB encoded, 7x gRPC's default cap.
    TileResult tile;
    tile.task = task;
    tile.num_layers = 1023;
    tile.channels = 4 + 3 * 1023;
    tile.base_channels = 4;
    const size_t px = size_t(task.width()) * task.height();
    tile.sums.assign(px * 4, 0.25);
    for (size_t p = 0; p < px; ++p) {
        tile.layer_begin.push_back(uint32_t(tile.layers.size()));
        for (uint32_t l = 1; l <= 1023; ++l)
            tile.layers.push_back({l, {double(l), double(p), 1.0}});
    }
    tile.layer_begin.push_back(uint32_t(tile.layers.size()));
    for (size_t i = 0; i < px; ++i) tile.sums[i * 4 + 3] = 1.0;
    const std::vector<uint8_t> bytes = encode_tile(tile);
    ASSERT_GT(bytes.size(), size_t(20) << 20);
    bool accepted = false;
    grpc::Status st = complete(worker, lease, bytes, &accepted);
    ASSERT_TRUE(st.ok()) << st.error_message();
    EXPECT_TRUE(accepted);
    // Completing it twice is harmless: refused, and the accepted copy stays.
    v1::LeaseTaskResponse stale = lease;
    stale.set_lease_id("another");
    st = complete(worker, stale, bytes, &accepted);
    EXPECT_FALSE(accepted);
    const v1::JobStatus job_status = wait_job(job);
    ASSERT_EQ(job_status.state(), v1::JOB_DONE) << job_status.error();
    const auto parts = read_exr(dir + "/out/big.exr");
    ASSERT_EQ(parts.size(), 1024u); // rgba + 1023 layers
    // Layer 1023's red is its index; green is the pixel index (sums of one sample).
    const Image& last = parts[1023].image;
    EXPECT_FLOAT_EQ(last.at(5, 0, 2), 1023.0f) << parts[1023].name; // channels sorted: B, G, R
}

// An idle worker's lease call is held (long poll) and answered the moment work arrives.
TEST_F(FarmFixture, ALongPolledLeaseIsGrantedAsSoonAsAJobArrives) {
    const std::string worker = register_worker("poller");
    const auto lease_call = [&](uint32_t wait_ms, v1::LeaseTaskResponse* out) {
        return lease(worker, out, wait_ms);
    };
    using Clock = std::chrono::steady_clock;
    auto t0 = Clock::now();
    v1::LeaseTaskResponse none;
    ASSERT_TRUE(lease_call(300, &none).ok());
    EXPECT_FALSE(none.granted());
    EXPECT_GE(Clock::now() - t0, std::chrono::milliseconds(280)) << "the call waits for work";

    v1::LeaseTaskResponse lease;
    grpc::Status status;
    Clock::time_point answered;
    std::thread poller([&] {
        status = lease_call(8000, &lease);
        answered = Clock::now();
    });
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::string job;
    const auto submitted = Clock::now();
    ASSERT_TRUE(submit(kSimple, "poll.exr", &job).ok());
    poller.join();
    ASSERT_TRUE(status.ok()) << status.error_message();
    EXPECT_TRUE(lease.granted());
    EXPECT_EQ(lease.job_id(), job);
    EXPECT_LT(answered - submitted, std::chrono::milliseconds(1500))
        << "granted as soon as the job was queued, not at the end of the poll";
}

// Spooled tiles are not fsynced (they survive a killed coordinator); one the disk lost anyway is
// found at merge time and rendered again instead of failing the job or writing a bad frame.
TEST_F(FarmFixture, ASpooledTileTheDiskLostIsRenderedAgain) {
    std::string job;
    ASSERT_TRUE(submit(kSimple, "lost.exr", &job, 64).ok()); // 4 tiles of 32
    const std::string worker = register_worker("w");
    std::vector<v1::LeaseTaskResponse> leases(4);
    for (auto& l : leases) {
        ASSERT_TRUE(lease(worker, &l).ok());
        ASSERT_TRUE(l.granted());
    }
    bool accepted = false;
    ASSERT_TRUE(complete(worker, leases[0], plain_tile(leases[0], 0.5), &accepted).ok());
    ASSERT_TRUE(accepted);
    // The disk loses the first tile.
    int removed = 0;
    for (auto& e : std::filesystem::recursive_directory_iterator(dir + "/data/spool"))
        if (e.is_regular_file()) removed += std::filesystem::remove(e.path());
    ASSERT_EQ(removed, 1);
    for (int i = 1; i < 4; ++i)
        ASSERT_TRUE(complete(worker, leases[size_t(i)], plain_tile(leases[size_t(i)], 0.5)).ok());
    // The merger finds it unreadable and queues that task again.
    v1::LeaseTaskResponse again;
    ASSERT_TRUE(lease(worker, &again, 5000).ok());
    ASSERT_TRUE(again.granted());
    EXPECT_EQ(again.task_id(), leases[0].task_id());
    ASSERT_TRUE(complete(worker, again, plain_tile(again, 0.5), &accepted).ok());
    EXPECT_TRUE(accepted);
    const v1::JobStatus st = wait_job(job);
    ASSERT_EQ(st.state(), v1::JOB_DONE) << st.error();
    const auto parts = read_exr(dir + "/out/lost.exr");
    ASSERT_FALSE(parts.empty());
    for (int y = 0; y < 64; y += 31)
        for (int x = 0; x < 64; x += 31) // R (file order A, B, G, R) over kSimple's 2 samples
            EXPECT_FLOAT_EQ(parts[0].image.at(x, y, 3), 0.5f / 2);
}

} // namespace
} // namespace umbra::test
