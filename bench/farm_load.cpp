// Farm load: a real umbra-coordinator process and N concurrent workers played by threads with a
// fast stand-in renderer (synthetic tiles of the right shape, so the coordinator's work —
// leases, streamed results, spool, validation, merges — is what is measured). Verifies that no
// task is lost and none is completed twice, reports the coordinator's peak memory and the lease
// latency distribution. Exit status 1 if an invariant fails (ctest runs it as FarmLoad).
//
// Usage: farm_load COORDINATOR_BINARY [--tasks N] [--workers N] [--max-rss-mb M]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grpcpp/grpcpp.h>
#include <map>
#include <mutex>
#include <set>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

#include "core/film/tile_codec.h"
#include "proto/wire/channel.h"
#include "proto/wire/sha256.h"
#include "proto/wire/spec_convert.h"
#include "umbra/v1/assets.grpc.pb.h"
#include "umbra/v1/jobs.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace {

using namespace umbra;
using Clock = std::chrono::steady_clock;

const char* kScene = R"({"render": {"resolution": [320, 320], "spp": 1, "frames": [1, 1000]},
  "camera": {"eye": [0, 2, 3], "target": [0, 0, 0]},
  "objects": [{"name": "floor", "shape": {"type": "quad"}, "material": {"type": "diffuse"},
               "transform": {"rotate": {"axis": [1, 0, 0], "angle": -90}}}],
  "lights": [{"type": "point", "position": [0, 2, 0], "intensity": 3}]})";

long rss_peak_kb(pid_t pid) {
    std::ifstream in("/proc/" + std::to_string(pid) + "/status");
    std::string key;
    long v = 0;
    while (in >> key) {
        if (key == "VmHWM:") {
            in >> v;
            return v;
        }
        in.ignore(1 << 12, '\n');
    }
    return -1;
}

std::vector<uint8_t> stand_in_tile(const v1::LeaseTaskResponse& lease) {
    TileResult t;
    t.task = wire::from_proto(lease.task());
    t.channels = t.base_channels = kMainChannels;
    const size_t px = size_t(t.task.width()) * t.task.height();
    t.sums.assign(px * kMainChannels, 0.5);
    t.layer_begin.assign(px + 1, 0);
    t.stats.samples = px;
    return encode_tile(t);
}

struct Shared {
    std::mutex mu;
    std::vector<double> lease_ms;
    std::map<int64_t, int> accepted; // task -> accepted completions
    int refused = 0, errors = 0;
    std::atomic<bool> done{false};
};

void play_worker(const std::string& target, int index, Shared& sh) {
    auto ch = wire::make_channel(target);
    auto stub = v1::WorkerService::NewStub(ch);
    std::string id;
    {
        grpc::ClientContext ctx;
        v1::RegisterRequest r;
        r.set_name("load-" + std::to_string(index));
        v1::RegisterResponse resp;
        if (!stub->Register(&ctx, r, &resp).ok()) {
            std::lock_guard<std::mutex> l(sh.mu);
            sh.errors++;
            return;
        }
        id = resp.worker_id();
    }
    std::vector<double> mine;
    while (!sh.done) {
        v1::LeaseTaskResponse lease;
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 10);
        v1::LeaseTaskRequest r;
        r.set_worker_id(id);
        r.set_wait_ms(200);
        const auto t0 = Clock::now();
        const grpc::Status s = stub->LeaseTask(&ctx, r, &lease);
        if (!s.ok()) {
            std::lock_guard<std::mutex> l(sh.mu);
            sh.errors++;
            continue;
        }
        if (!lease.granted()) continue; // the long poll ended: the queue is empty for now
        mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        const std::vector<uint8_t> bytes = stand_in_tile(lease);
        grpc::ClientContext cctx;
        wire::set_deadline(cctx, 30);
        v1::CompleteTaskResponse resp;
        auto w = stub->CompleteTask(&cctx, &resp);
        v1::CompleteTaskChunk m;
        m.mutable_header()->set_worker_id(id);
        m.mutable_header()->set_task_id(lease.task_id());
        m.mutable_header()->set_lease_id(lease.lease_id());
        m.mutable_header()->set_size(bytes.size());
        w->Write(m);
        v1::CompleteTaskChunk d;
        d.set_data(bytes.data(), bytes.size());
        w->Write(d);
        w->WritesDone();
        const grpc::Status cs = w->Finish();
        std::lock_guard<std::mutex> l(sh.mu);
        if (!cs.ok())
            sh.errors++;
        else if (resp.accepted())
            sh.accepted[lease.task_id()]++;
        else
            sh.refused++;
    }
    std::lock_guard<std::mutex> l(sh.mu);
    sh.lease_ms.insert(sh.lease_ms.end(), mine.begin(), mine.end());
}

std::string upload_scene(const std::shared_ptr<grpc::Channel>& ch) {
    wire::Sha256 h;
    h.update(kScene, std::strlen(kScene));
    auto assets = v1::AssetService::NewStub(ch);
    grpc::ClientContext ctx;
    v1::UploadBlobResponse resp;
    auto w = assets->UploadBlob(&ctx, &resp);
    v1::UploadBlobChunk m;
    m.mutable_header()->set_sha256(h.hex());
    m.mutable_header()->set_size(std::strlen(kScene));
    w->Write(m);
    v1::UploadBlobChunk d;
    d.set_data(kScene);
    w->Write(d);
    w->WritesDone();
    const grpc::Status s = w->Finish();
    if (!s.ok()) throw std::runtime_error("upload: " + s.error_message());
    return h.hex();
}

double percentile(std::vector<double> v, double q) {
    if (v.empty()) return 0;
    std::sort(v.begin(), v.end());
    return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

} // namespace

int main(int argc, char** argv) {
    if (argc < 2) {
        std::fprintf(stderr, "usage: farm_load COORDINATOR [--tasks N] [--workers N] "
                             "[--max-rss-mb M]\n");
        return 2;
    }
    int tasks = 2000, workers = 16;
    long max_rss_mb = 400;
    for (int i = 2; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        if (k == "--tasks") tasks = std::atoi(argv[i + 1]);
        if (k == "--workers") workers = std::atoi(argv[i + 1]);
        if (k == "--max-rss-mb") max_rss_mb = std::atol(argv[i + 1]);
    }
    // 100 tiles of 32 px per 320x320 frame.
    const int frames = std::max(1, tasks / 100);
    tasks = frames * 100;
    char tmpl[] = "/tmp/umbra-farm-load.XXXXXX";
    const std::string dir = ::mkdtemp(tmpl);
    const pid_t pid = ::fork();
    if (pid == 0) {
        std::FILE* f = std::fopen((dir + "/coordinator.log").c_str(), "w");
        if (f) ::dup2(fileno(f), 2);
        ::execl(argv[1], argv[1], "--listen", "127.0.0.1:0", "--port-file", (dir + "/port").c_str(),
                "--data", (dir + "/data").c_str(), "--output-root", (dir + "/out").c_str(),
                "--lease-seconds", "30", (char*)nullptr);
        ::_exit(127);
    }
    std::string port;
    for (int i = 0; i < 400 && port.empty(); ++i) {
        std::ifstream in(dir + "/port");
        in >> port;
        if (port.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(25));
    }
    int status = 0;
    try {
        if (port.empty()) throw std::runtime_error("the coordinator did not start; see " + dir);
        const std::string target = "127.0.0.1:" + port;
        auto ch = wire::make_channel(target);
        const std::string sha = upload_scene(ch);
        v1::SubmitJobRequest req;
        JobSpec spec;
        spec.first_frame = 1;
        spec.last_frame = frames;
        spec.tile = 32;
        spec.output = "load.####.exr";
        *req.mutable_spec() = wire::to_proto(spec);
        req.set_scene("scene.json");
        v1::Asset* a = req.add_assets();
        a->set_name("scene.json");
        a->set_sha256(sha);
        a->set_size(std::strlen(kScene));
        auto jobs = v1::JobService::NewStub(ch);
        v1::SubmitJobResponse sub;
        {
            grpc::ClientContext ctx;
            const grpc::Status s = jobs->SubmitJob(&ctx, req, &sub);
            if (!s.ok()) throw std::runtime_error("submit: " + s.error_message());
        }
        Shared sh;
        const auto t0 = Clock::now();
        std::vector<std::thread> pool;
        for (int i = 0; i < workers; ++i) pool.emplace_back(play_worker, target, i, std::ref(sh));
        v1::JobStatus st;
        for (;;) {
            grpc::ClientContext ctx;
            v1::GetJobRequest g;
            g.set_job_id(sub.job_id());
            jobs->GetJob(&ctx, g, &st);
            if (st.state() == v1::JOB_DONE || st.state() == v1::JOB_FAILED) break;
            std::this_thread::sleep_for(std::chrono::milliseconds(50));
        }
        const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
        sh.done = true;
        for (auto& t : pool) t.join();
        const long rss_mb = rss_peak_kb(pid) / 1024;
        int duplicates = 0;
        for (const auto& [task, n] : sh.accepted) duplicates += n > 1;
        std::printf("farm load: %d tasks (%d frames of 320x320, 32 px tiles), %d workers, %.2f s "
                    "(%.0f tasks/s)\n",
                    tasks, frames, workers, seconds, tasks / seconds);
        std::printf("  job %s: %d/%d frames written, %d/%d tasks done\n",
                    st.state() == v1::JOB_DONE ? "done" : "NOT done", st.frames_done(),
                    st.frames_total(), st.tasks_done(), st.tasks_total());
        std::printf("  accepted completions: %zu distinct tasks, %d completed twice; %d refused, "
                    "%d RPC errors\n",
                    sh.accepted.size(), duplicates, sh.refused, sh.errors);
        std::printf("  lease latency (granted calls): p50 %.2f ms, p90 %.2f ms, p99 %.2f ms, "
                    "max %.2f ms over %zu leases\n",
                    percentile(sh.lease_ms, 0.5), percentile(sh.lease_ms, 0.9),
                    percentile(sh.lease_ms, 0.99), percentile(sh.lease_ms, 1.0),
                    sh.lease_ms.size());
        std::printf("  coordinator peak RSS %ld MB (bound %ld MB)\n", rss_mb, max_rss_mb);
        const bool ok = st.state() == v1::JOB_DONE && int(sh.accepted.size()) == tasks &&
                        duplicates == 0 && sh.errors == 0 && rss_mb > 0 && rss_mb <= max_rss_mb;
        std::printf("  %s\n",
                    ok ? "OK: no task lost, none completed twice, memory bounded" : "FAILED");
        status = ok ? 0 : 1;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "farm_load: %s\n", e.what());
        status = 1;
    }
    ::kill(pid, SIGTERM);
    int st = 0;
    ::waitpid(pid, &st, 0);
    if (status == 0) std::filesystem::remove_all(dir);
    return status;
}
