// The coordinator's services in-process over a real loopback socket: submission validation,
// asset dedup across jobs, and a 1023-layer tile (tens of MB) crossing the wire in chunks and
// merged into its frame.
#include <filesystem>
#include <grpcpp/grpcpp.h>
#include <gtest/gtest.h>

#include "coordinator/coordinator.h"
#include "core/film/tile_codec.h"
#include "core/io/exr_io.h"
#include "core/job/job_spec.h"
#include "proto/wire/channel.h"
#include "proto/wire/sha256.h"
#include "proto/wire/spec_convert.h"
#include "tests/test_support.h"
#include "umbra/v1/assets.grpc.pb.h"
#include "umbra/v1/jobs.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace umbra::test {
namespace {

struct FarmFixture : ::testing::Test {
    std::string dir;
    std::unique_ptr<coord::Coordinator> coordinator;
    std::shared_ptr<grpc::Channel> channel;
    void SetUp() override {
        dir = make_temp_dir("farm_service");
        coord::CoordinatorOptions o;
        o.listen = "127.0.0.1:0";
        o.data_dir = dir + "/data";
        o.output_root = dir + "/out";
        coordinator = std::make_unique<coord::Coordinator>(o);
        const int port = coordinator->start();
        channel = wire::make_channel("127.0.0.1:" + std::to_string(port));
    }
    void TearDown() override { coordinator->shutdown(); }

    v1::Asset upload(const std::string& bytes, bool* stored) {
        auto stub = v1::AssetService::NewStub(channel);
        wire::Sha256 h;
        h.update(bytes.data(), bytes.size());
        v1::Asset a;
        a.set_sha256(h.hex());
        a.set_size(bytes.size());
        grpc::ClientContext ctx;
        v1::UploadBlobResponse resp;
        auto w = stub->UploadBlob(&ctx, &resp);
        v1::UploadBlobChunk m;
        m.mutable_header()->set_sha256(a.sha256());
        m.mutable_header()->set_size(bytes.size());
        EXPECT_TRUE(w->Write(m));
        v1::UploadBlobChunk d;
        d.set_data(bytes);
        EXPECT_TRUE(w->Write(d));
        w->WritesDone();
        const grpc::Status s = w->Finish();
        EXPECT_TRUE(s.ok()) << s.error_message();
        *stored = resp.stored();
        return a;
    }
    std::vector<std::string> missing(const std::vector<std::string>& hashes) {
        auto stub = v1::AssetService::NewStub(channel);
        grpc::ClientContext ctx;
        v1::HasBlobsRequest req;
        for (auto& h : hashes) req.add_sha256(h);
        v1::HasBlobsResponse resp;
        EXPECT_TRUE(stub->HasBlobs(&ctx, req, &resp).ok());
        return {resp.missing().begin(), resp.missing().end()};
    }
    grpc::Status submit(const std::string& scene_text, const std::string& output,
                        std::string* job_id, int res = 32) {
        bool stored = false;
        v1::Asset a = upload(scene_text, &stored);
        a.set_name("scene.json");
        v1::SubmitJobRequest req;
        JobSpec spec;
        spec.output = output;
        spec.width = spec.height = res;
        spec.tile = 32;
        *req.mutable_spec() = wire::to_proto(spec);
        req.set_scene("scene.json");
        *req.add_assets() = a;
        auto stub = v1::JobService::NewStub(channel);
        grpc::ClientContext ctx;
        v1::SubmitJobResponse resp;
        const grpc::Status s = stub->SubmitJob(&ctx, req, &resp);
        *job_id = resp.job_id();
        return s;
    }
};

const char* kSimple = R"({
  "render": {"resolution": [32, 32], "spp": 2},
  "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
  "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
               "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}],
  "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3}]})";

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
    auto workers = v1::WorkerService::NewStub(channel);
    v1::RegisterResponse reg;
    {
        grpc::ClientContext ctx;
        v1::RegisterRequest r;
        r.set_name("test");
        ASSERT_TRUE(workers->Register(&ctx, r, &reg).ok());
    }
    v1::LeaseTaskResponse lease;
    {
        grpc::ClientContext ctx;
        v1::LeaseTaskRequest r;
        r.set_worker_id(reg.worker_id());
        ASSERT_TRUE(workers->LeaseTask(&ctx, r, &lease).ok());
        ASSERT_TRUE(lease.granted());
    }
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
    {
        grpc::ClientContext ctx;
        v1::CompleteTaskResponse resp;
        auto w = workers->CompleteTask(&ctx, &resp);
        v1::CompleteTaskChunk m;
        m.mutable_header()->set_worker_id(reg.worker_id());
        m.mutable_header()->set_task_id(lease.task_id());
        m.mutable_header()->set_lease_id(lease.lease_id());
        m.mutable_header()->set_size(bytes.size());
        ASSERT_TRUE(w->Write(m));
        for (size_t off = 0; off < bytes.size(); off += wire::kChunkBytes) {
            v1::CompleteTaskChunk d;
            d.set_data(bytes.data() + off, std::min(wire::kChunkBytes, bytes.size() - off));
            ASSERT_TRUE(w->Write(d));
        }
        w->WritesDone();
        const grpc::Status st = w->Finish();
        ASSERT_TRUE(st.ok()) << st.error_message();
        EXPECT_TRUE(resp.accepted());
    }
    // Completing it twice is harmless.
    {
        grpc::ClientContext ctx;
        v1::CompleteTaskResponse resp;
        auto w = workers->CompleteTask(&ctx, &resp);
        v1::CompleteTaskChunk m;
        *m.mutable_header() = {};
        m.mutable_header()->set_task_id(lease.task_id());
        m.mutable_header()->set_lease_id("another");
        m.mutable_header()->set_size(bytes.size());
        w->Write(m);
        for (size_t off = 0; off < bytes.size(); off += wire::kChunkBytes) {
            v1::CompleteTaskChunk d;
            d.set_data(bytes.data() + off, std::min(wire::kChunkBytes, bytes.size() - off));
            w->Write(d);
        }
        w->WritesDone();
        ASSERT_TRUE(w->Finish().ok());
        EXPECT_FALSE(resp.accepted());
    }
    // Wait for the merge.
    auto jobs = v1::JobService::NewStub(channel);
    v1::JobStatus st;
    for (int i = 0; i < 600; ++i) {
        grpc::ClientContext ctx;
        v1::GetJobRequest r;
        r.set_job_id(job);
        ASSERT_TRUE(jobs->GetJob(&ctx, r, &st).ok());
        if (st.state() == v1::JOB_DONE || st.state() == v1::JOB_FAILED) break;
        std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ASSERT_EQ(st.state(), v1::JOB_DONE) << st.error();
    const auto parts = read_exr(dir + "/out/big.exr");
    ASSERT_EQ(parts.size(), 1024u); // rgba + 1023 layers
    // Layer 1023's red is its index; green is the pixel index (sums of one sample).
    const Image& last = parts[1023].image;
    EXPECT_FLOAT_EQ(last.at(5, 0, 2), 1023.0f) << parts[1023].name; // channels sorted: B, G, R
}

} // namespace
} // namespace umbra::test
