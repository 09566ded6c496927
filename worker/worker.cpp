#include "worker/worker.h"

#include <chrono>
#include <condition_variable>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <map>
#include <memory>
#include <mutex>
#include <thread>
#include <unistd.h>

#include "core/film/tile_codec.h"
#include "core/job/job_spec.h"
#include "core/render/render_tile.h"
#include "core/scene/scene_assets.h"
#include "core/util/bounded_text.h"
#include "core/util/log.h"
#include "proto/wire/channel.h"
#include "proto/wire/spec_convert.h"
#include "umbra/v1/assets.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"
#include "worker/asset_cache.h"
#include "worker/upload_queue.h"

namespace umbra::worker {
namespace {

using Clock = std::chrono::steady_clock;
// A lease shorter than this (or none given) still gets this long to upload its tile.
constexpr double kMinUploadRetrySeconds = 8;

uint64_t memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), size = ::sysconf(_SC_PAGE_SIZE);
    return pages > 0 && size > 0 ? uint64_t(pages) * uint64_t(size) : 0;
}

wire::ClientSecurity client_security(const WorkerOptions& o) {
    return wire::client_security_from_flags(o.token_file, o.tls_ca, o.tls_cert, o.tls_key,
                                            o.tls_server_name);
}

// The scene of one (job, frame), kept between that frame's tasks: reloading a 1 GB VDB per tile
// would dwarf the render.
struct LoadedFrame {
    std::string job_id;
    int frame = 0;
    std::unique_ptr<Scene> scene;
};

class Worker {
public:
    Worker(const WorkerOptions& o, const std::atomic<bool>& stop)
        : o_(o), stop_(stop), channel_(wire::make_channel(o.coordinator, client_security(o))),
          workers_(v1::WorkerService::NewStub(channel_)),
          assets_(v1::AssetService::NewStub(channel_)), cache_(o.cache_dir, o.cache_bytes),
          uploads_([this](PendingResult& r) { send_result(r); }) {
        threads_ =
            o.threads > 0 ? o.threads : int(std::max(1u, std::thread::hardware_concurrency()));
        // Fault injection for the farm's reliability tests (docs/reliability.md): "fail" makes
        // every task fail with an error, as a worker with a broken disk or driver would;
        // "crash" kills the process as soon as it holds a lease.
        if (const char* f = std::getenv("UMBRA_WORKER_FAULT")) fault_ = f;
    }

    int run() {
        start_health();
        if (!register_self()) return stop_ && !refused_ ? 0 : 1;
        set_serving(true);
        // SIGTERM must not wait out a long-polling lease call: cancel it.
        std::thread stop_watch([this] {
            while (!stop_ && !finished_) std::this_thread::sleep_for(std::chrono::milliseconds(20));
            std::lock_guard<std::mutex> l(lease_ctx_mu_);
            if (lease_ctx_) lease_ctx_->TryCancel();
        });
        const int status = lease_loop();
        set_serving(false);
        finished_ = true;
        stop_watch.join();
        uploads_.drain(); // the last tile goes home before the worker leaves
        return status;
    }

private:
    // Answers WorkerStatus.GetStatus on the --health port (and gives that server the service
    // gRPC's default health service needs beside it).
    class StatusService final : public v1::WorkerStatus::Service {
    public:
        explicit StatusService(Worker& w) : w_(w) {}
        grpc::Status GetStatus(grpc::ServerContext*, const v1::WorkerStatusRequest*,
                               v1::WorkerStatusResponse* r) override {
            std::lock_guard<std::mutex> l(w_.status_mu_);
            r->set_name(w_.name_);
            r->set_worker_id(w_.id_);
            r->set_coordinator(w_.o_.coordinator);
            r->set_tasks_done(w_.tasks_done_);
            r->set_task_id(w_.task_in_hand_);
            r->set_job_id(w_.job_in_hand_);
            return grpc::Status::OK;
        }

    private:
        Worker& w_;
    };

    void start_health() {
        if (o_.health.empty()) return;
        grpc::EnableDefaultHealthCheckService(true);
        grpc::ServerBuilder builder;
        int port = 0;
        status_service_ = std::make_unique<StatusService>(*this);
        builder.RegisterService(status_service_.get());
        builder.AddListeningPort(o_.health, grpc::InsecureServerCredentials(), &port);
        health_ = builder.BuildAndStart();
        if (!health_ || port == 0)
            throw std::runtime_error("--health: cannot listen on " + o_.health);
        set_serving(false);
        log_info("health service on " + o_.health);
    }
    void set_serving(bool serving) {
        if (health_ && health_->GetHealthCheckService())
            health_->GetHealthCheckService()->SetServingStatus(serving);
    }

    int lease_loop() {
        double wait = o_.idle_poll_seconds;
        int done = 0;
        auto last_work = Clock::now();
        while (!stop_ && (o_.max_tasks == 0 || done < o_.max_tasks)) {
            if (o_.idle_exit_seconds > 0 &&
                std::chrono::duration<double>(Clock::now() - last_work).count() >
                    o_.idle_exit_seconds) {
                log_info(
                    strprintf("idle for %d s: leaving (--idle-exit)", int(o_.idle_exit_seconds)));
                break;
            }
            v1::LeaseTaskResponse lease;
            grpc::ClientContext ctx;
            wire::set_deadline(ctx, o_.lease_wait_seconds + 10);
            v1::LeaseTaskRequest req;
            req.set_worker_id(id_);
            const double poll = o_.idle_exit_seconds > 0
                                    ? std::min(o_.lease_wait_seconds, o_.idle_exit_seconds)
                                    : o_.lease_wait_seconds;
            req.set_wait_ms(uint32_t(poll * 1000));
            {
                std::lock_guard<std::mutex> l(lease_ctx_mu_);
                if (stop_) break;
                lease_ctx_ = &ctx;
            }
            const grpc::Status s = workers_->LeaseTask(&ctx, req, &lease);
            {
                std::lock_guard<std::mutex> l(lease_ctx_mu_);
                lease_ctx_ = nullptr;
            }
            if (stop_) {
                // Granted just as we were told to stop: hand it straight back.
                if (s.ok() && lease.granted())
                    report_failure(id_, lease.task_id(), lease.lease_id(), "worker shutting down",
                                   true);
                break;
            }
            if (s.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
                log_error("the coordinator refused us: " + s.error_message());
                return 1;
            }
            if (s.error_code() == grpc::StatusCode::NOT_FOUND) {
                // The coordinator lost us (a fresh store): register again.
                if (!register_self()) return stop_ && !refused_ ? 0 : 1;
                continue;
            }
            if (!s.ok()) {
                log_warning("lease failed: " + s.error_message());
                sleep_for(wait);
                wait = std::min(2.0, wait * 1.5);
                continue;
            }
            wait = o_.idle_poll_seconds;
            if (!lease.granted()) continue; // the long poll ended with nothing to do: ask again
            // One line per lease, before any work: what was started (and so rendered at least
            // in part) can be told from what was uploaded, which the coordinator de-duplicates.
            log_info(strprintf("task %lld started (lease %s, job %s, frame %d)",
                               (long long)lease.task_id(), lease.lease_id().c_str(),
                               lease.job_id().c_str(), lease.task().frame()));
            {
                std::lock_guard<std::mutex> l(status_mu_);
                task_in_hand_ = lease.task_id();
                job_in_hand_ = lease.job_id();
            }
            run_task(lease);
            ++done;
            last_work = Clock::now();
            std::lock_guard<std::mutex> l(status_mu_);
            task_in_hand_ = 0;
            job_in_hand_.clear();
            tasks_done_ = done;
        }
        return 0;
    }

    void sleep_for(double seconds) {
        const auto until = Clock::now() + std::chrono::milliseconds(int64_t(seconds * 1000));
        while (!stop_ && Clock::now() < until)
            std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }

    bool register_self() {
        char host[256] = {0};
        ::gethostname(host, sizeof host - 1);
        // The name is the worker's identity for the coordinator's fault counting: a restarted
        // (or crash-looping) process on the same machine keeps it.
        const std::string name = o_.name.empty() ? std::string(host) : o_.name;
        {
            std::lock_guard<std::mutex> l(status_mu_);
            name_ = name;
        }
        double wait = 0.2;
        while (!stop_) {
            v1::RegisterRequest req;
            req.set_name(name);
            req.set_cores(threads_);
            req.set_memory_bytes(memory_bytes());
            req.set_version(UMBRA_VERSION);
            req.set_host(host);
            v1::RegisterResponse resp;
            grpc::ClientContext ctx;
            wire::set_deadline(ctx, 5);
            const grpc::Status s = workers_->Register(&ctx, req, &resp);
            if (s.ok()) {
                {
                    std::lock_guard<std::mutex> l(status_mu_);
                    id_ = resp.worker_id();
                    if (!resp.name().empty()) name_ = resp.name();
                }
                heartbeat_seconds_ = std::max(1, resp.heartbeat_seconds());
                if (!resp.name().empty() && resp.name() != name)
                    log_warning("another live worker on another host is named " + name +
                                "; the coordinator registered this one as " + resp.name());
                log_info("registered as " + id_ + " with " + o_.coordinator);
                return true;
            }
            if (s.error_code() == grpc::StatusCode::UNAUTHENTICATED) {
                log_error(o_.coordinator + " refused us: " + s.error_message());
                refused_ = true;
                return false;
            }
            log_info("cannot register with " + o_.coordinator + ": " + s.error_message() +
                     "; retrying");
            sleep_for(wait);
            wait = std::min(5.0, wait * 2);
        }
        return false;
    }

    std::string fetch_blob(const std::string& sha,
                           const std::function<bool(const void*, size_t)>& sink) {
        grpc::ClientContext ctx;
        v1::FetchBlobRequest req;
        req.set_sha256(sha);
        auto reader = assets_->FetchBlob(&ctx, req);
        v1::Chunk chunk;
        while (reader->Read(&chunk))
            if (!sink(chunk.data().data(), chunk.data().size())) {
                ctx.TryCancel();
                reader->Finish();
                return "cannot write to the cache";
            }
        const grpc::Status s = reader->Finish();
        return s.ok() ? "" : s.error_message();
    }

    // Builds or reuses the frame's scene; fetches the job's assets into the cache first.
    Scene& frame_scene(const v1::LeaseTaskResponse& lease) {
        const int frame = lease.task().frame();
        if (loaded_.scene && loaded_.job_id == lease.job_id() && loaded_.frame == frame)
            return *loaded_.scene;
        loaded_ = LoadedFrame();
        const JobSpec spec = wire::from_proto(lease.spec());
        std::unique_ptr<Scene> scene;
        if (!lease.shared_root().empty()) {
            const std::string path =
                (std::filesystem::path(lease.shared_root()) / lease.scene()).string();
            scene = load_job_frame(path, spec, frame, nullptr, threads_, true, lease.scene());
        } else {
            // Only this frame's files: a frame pattern's other frames wait for their own tasks.
            std::set<std::string> pinned;
            std::map<std::string, std::string> local;
            const auto need = [&](const v1::Asset& a) {
                local[a.name()] =
                    cache_.ensure(a.sha256(), a.size(),
                                  [this](auto& sha, auto& sink) { return fetch_blob(sha, sink); });
                pinned.insert(a.sha256());
            };
            const std::set<std::string> wanted = frame_asset_names(lease, frame);
            for (const v1::Asset& a : lease.assets())
                if (wanted.count(a.name())) need(a);
            cache_.trim(pinned);
            const std::string scene_path = local.at(lease.scene());
            scene = load_job_frame(scene_path, spec, frame, &local, threads_, true, lease.scene());
        }
        loaded_.job_id = lease.job_id();
        loaded_.frame = frame;
        loaded_.scene = std::move(scene);
        return *loaded_.scene;
    }

    // The job's asset names this frame uses: the scene, names without a frame number, and names
    // whose frame-pattern expansion is this frame (the coordinator sends all of them).
    std::set<std::string> frame_asset_names(const v1::LeaseTaskResponse& lease, int frame) {
        std::set<std::string> names{lease.scene()};
        // Fetching the scene first lets the frame's own names be computed from its patterns.
        const v1::Asset* scene_asset = nullptr;
        for (const v1::Asset& a : lease.assets())
            if (a.name() == lease.scene()) scene_asset = &a;
        if (!scene_asset) throw std::runtime_error("the job's scene is not among its assets");
        std::map<std::string, std::string> all;
        for (const v1::Asset& a : lease.assets()) all[a.name()] = "";
        const std::string scene_path =
            cache_.ensure(scene_asset->sha256(), scene_asset->size(),
                          [this](auto& sha, auto& sink) { return fetch_blob(sha, sink); });
        for (const SceneAsset& a :
             list_scene_assets(scene_path, {frame}, true, &all, lease.scene()))
            names.insert(a.name);
        return names;
    }

    void run_task(const v1::LeaseTaskResponse& lease) {
        std::atomic<bool> cancel{false};
        std::mutex mu;
        std::condition_variable cv;
        bool finished = false;
        // Heartbeats keep the lease while the tile renders; a refused one cancels the render.
        std::thread heartbeat([&] {
            std::unique_lock<std::mutex> l(mu);
            while (!cv.wait_for(l, std::chrono::seconds(heartbeat_seconds_),
                                [&] { return finished; })) {
                l.unlock();
                v1::HeartbeatRequest req;
                req.set_worker_id(id_);
                req.set_task_id(lease.task_id());
                req.set_lease_id(lease.lease_id());
                v1::HeartbeatResponse resp;
                grpc::ClientContext ctx;
                wire::set_deadline(ctx, 5);
                if (workers_->Heartbeat(&ctx, req, &resp).ok() && !resp.keep_going()) cancel = true;
                l.lock();
            }
        });
        std::string error;
        bool released = false;
        try {
            if (fault_ == "fail")
                throw std::runtime_error("injected fault (UMBRA_WORKER_FAULT=fail)");
            if (fault_ == "crash") ::raise(SIGKILL); // dies holding the lease
            Scene& scene = frame_scene(lease);
            const TileTask task = wire::from_proto(lease.task());
            // A revoked lease (heartbeat) or SIGTERM stops the render between rows.
            PendingResult result;
            result.tile = render_tile_parallel(scene, task, threads_,
                                               [&] { return cancel.load() || stop_.load(); });
            result.worker_id = id_;
            result.lease_id = lease.lease_id();
            result.task_id = lease.task_id();
            result.disabled_layers = scene.shadow_layers.disabled_layers;
            result.retry_until =
                Clock::now() + std::chrono::milliseconds(int64_t(
                                   1000 * std::max(lease.lease_seconds(), kMinUploadRetrySeconds)));
            // Sent in the background: the next lease and render start now.
            uploads_.push(std::move(result));
        } catch (const RenderCancelled&) {
            released = stop_;
            error = stop_ ? "worker shutting down" : "lease revoked";
        } catch (const std::bad_alloc&) {
            error = "out of memory rendering task " + std::to_string(lease.task_id()) +
                    " of frame " + std::to_string(lease.task().frame()) +
                    " (the worker's --max-memory or the machine's memory was reached)";
        } catch (const std::exception& e) {
            error = e.what();
        }
        {
            std::lock_guard<std::mutex> l(mu);
            finished = true;
        }
        cv.notify_all();
        heartbeat.join();
        if (!error.empty()) {
            if (error == "lease revoked")
                log_info(strprintf("task %lld stopped: %s (job cancelled or lease expired)",
                                   (long long)lease.task_id(), error.c_str()));
            else {
                log_warning("task failed: " + error);
                report_failure(id_, lease.task_id(), lease.lease_id(), error, released);
            }
            // A scene that failed to build is not kept.
            loaded_ = LoadedFrame();
        }
    }

    void report_failure(const std::string& worker_id, int64_t task_id, const std::string& lease_id,
                        const std::string& error, bool released) {
        v1::FailTaskRequest req;
        req.set_worker_id(worker_id);
        req.set_task_id(task_id);
        req.set_lease_id(lease_id);
        req.set_error(error);
        req.set_released(released);
        v1::FailTaskResponse resp;
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 5);
        workers_->FailTask(&ctx, req, &resp);
    }

    // Runs on the upload queue's thread. An unreachable coordinator (restarting on its data, or
    // across a network blip) is retried while the lease lasts, every 0.5 to 2 s (the channel
    // reconnects at least every 2 s); a refused result is reported as the task's failure.
    // Retrying no longer than the lease is enough: after it the task is queued again and the
    // coordinator would refuse this result (a lease it no longer knows).
    void send_result(PendingResult& r) {
        const std::vector<uint8_t> bytes = encode_tile(r.tile);
        grpc::Status s;
        bool accepted = false;
        double wait = 0.5;
        for (bool said = false;; wait = std::min(2.0, 2 * wait)) {
            s = stream_result(r, bytes, &accepted);
            if (s.error_code() != grpc::StatusCode::UNAVAILABLE) break;
            const auto next = Clock::now() + std::chrono::milliseconds(int64_t(1000 * wait));
            if (next > r.retry_until) break;
            if (!said)
                log_info(strprintf("cannot upload task %lld (%s); retrying while its lease lasts",
                                   (long long)r.task_id,
                                   bound_text(s.error_message(), 256).c_str()));
            said = true;
            std::this_thread::sleep_until(next);
        }
        if (s.ok()) {
            // A retried upload whose first try had landed is "already done": not rendered twice.
            log_info(strprintf(accepted ? "task %lld done (lease %s)"
                                        : "task %lld was already done (lease %s)",
                               (long long)r.task_id, r.lease_id.c_str()));
            return;
        }
        const std::string error = "uploading the result failed: " + s.error_message();
        log_warning(error);
        if (s.error_code() != grpc::StatusCode::UNAVAILABLE &&
            s.error_code() != grpc::StatusCode::FAILED_PRECONDITION)
            report_failure(r.worker_id, r.task_id, r.lease_id, error, false);
    }

    grpc::Status stream_result(const PendingResult& r, const std::vector<uint8_t>& bytes,
                               bool* accepted) {
        v1::CompleteTaskResponse resp;
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 600);
        auto writer = workers_->CompleteTask(&ctx, &resp);
        v1::CompleteTaskChunk msg;
        v1::CompleteTaskHeader* h = msg.mutable_header();
        h->set_worker_id(r.worker_id);
        h->set_task_id(r.task_id);
        h->set_lease_id(r.lease_id);
        h->set_size(bytes.size());
        h->set_render_seconds(r.tile.stats.seconds);
        for (uint32_t m : r.disabled_layers) h->add_disabled_layers(m);
        bool ok = writer->Write(msg);
        for (size_t off = 0; ok && off < bytes.size(); off += wire::kChunkBytes) {
            v1::CompleteTaskChunk data;
            data.set_data(bytes.data() + off, std::min(wire::kChunkBytes, bytes.size() - off));
            ok = writer->Write(data);
        }
        writer->WritesDone();
        const grpc::Status s = writer->Finish();
        *accepted = resp.accepted();
        return s;
    }

    const WorkerOptions& o_;
    const std::atomic<bool>& stop_;
    std::shared_ptr<grpc::Channel> channel_;
    std::unique_ptr<v1::WorkerService::Stub> workers_;
    std::unique_ptr<v1::AssetService::Stub> assets_;
    AssetCache cache_;
    std::string id_;
    int threads_ = 1;
    int heartbeat_seconds_ = 5;
    LoadedFrame loaded_;
    std::mutex lease_ctx_mu_;
    grpc::ClientContext* lease_ctx_ = nullptr; // the lease call in flight, if any
    std::atomic<bool> finished_{false};
    std::string fault_;
    bool refused_ = false; // the coordinator refused our token or certificate
    std::unique_ptr<StatusService> status_service_;
    std::unique_ptr<grpc::Server> health_;
    std::mutex status_mu_; // guards the fields below, read by the status service
    std::string name_, job_in_hand_;
    int64_t tasks_done_ = 0, task_in_hand_ = 0;
    UploadQueue uploads_; // last member: destroyed first, sending what it holds
};

} // namespace

int run_worker(const WorkerOptions& options, const std::atomic<bool>& stop) {
    Worker w(options, stop);
    return w.run();
}

} // namespace umbra::worker
