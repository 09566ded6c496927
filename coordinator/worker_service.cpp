// WorkerService: registration, leases with deadlines, heartbeats, streamed results into the
// spool, failures.
#include <algorithm>
#include <cctype>
#include <filesystem>
#include <grpcpp/grpcpp.h>
#include <random>

#include "coordinator/coordinator.h"
#include "coordinator/rpc_guard.h"
#include "core/film/tile_codec.h"
#include "core/io/mapped_file.h"
#include "core/util/log.h"
#include "proto/wire/channel.h"
#include "proto/wire/receive_stream.h"
#include "proto/wire/spec_convert.h"
#include "proto/wire/verified_file.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace umbra::coord {
namespace {

using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

std::string upload_suffix() {
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(rng()));
    return buf;
}

bool same_tile(const TileTask& a, const TileTask& b) {
    return a.frame == b.frame && a.x0 == b.x0 && a.y0 == b.y0 && a.x1 == b.x1 && a.y1 == b.y1 &&
           a.sample_begin == b.sample_begin && a.sample_end == b.sample_end;
}

// A 1023-layer 64x64 tile is ~50 MB; anything far beyond is not a tile.
constexpr uint64_t kMaxTileBytes = uint64_t(2) << 30;

class WorkerServiceImpl final : public v1::WorkerService::Service {
public:
    explicit WorkerServiceImpl(Coordinator& c) : c_(c) {}

    Status Register(ServerContext* ctx, const v1::RegisterRequest* req,
                    v1::RegisterResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kWorker, "Register", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kRegister);
            if (req->name().empty() || req->name().size() > 256 ||
                std::any_of(req->name().begin(), req->name().end(),
                            [](char ch) { return ch < 0x20 || ch == 0x7f; }))
                return Status(StatusCode::INVALID_ARGUMENT,
                              "name: 1 to 256 printable characters expected");
            if (req->version().size() > 64 || req->cores() < 0 || req->cores() > 65536 ||
                req->host().size() > 256 ||
                std::any_of(req->host().begin(), req->host().end(),
                            [](char ch) { return ch < 0x20 || ch == 0x7f; }))
                return Status(StatusCode::INVALID_ARGUMENT, "version, host or cores out of range");
            const double live = std::max(15.0, 0.75 * c_.options().lease_seconds);
            const Registration r = c_.store().transitions.register_worker(
                req->name(), req->host(), req->cores(), req->memory_bytes(), req->version(), live);
            resp->set_worker_id(r.worker_id);
            resp->set_name(r.name);
            resp->set_heartbeat_seconds(std::max(1, int(c_.options().lease_seconds / 4)));
            if (r.renamed)
                log_warning(strprintf("worker name %s is already used by a live worker on another "
                                      "host; the one on %s is registered as %s",
                                      req->name().c_str(), req->host().c_str(), r.name.c_str()));
            log_info(strprintf("worker %s registered as %s (%d cores, %s)", r.name.c_str(),
                               r.worker_id.c_str(), req->cores(), req->version().c_str()));
            return Status::OK;
        });
    }

    Status LeaseTask(ServerContext* ctx, const v1::LeaseTaskRequest* req,
                     v1::LeaseTaskResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kWorker, "LeaseTask", [&]() -> Status {
            if (!c_.store().views.worker_known(req->worker_id()))
                return Status(StatusCode::NOT_FOUND,
                              "unknown worker " + req->worker_id() + "; register again");
            const auto until = std::chrono::steady_clock::now() +
                               std::chrono::milliseconds(std::min<uint32_t>(req->wait_ms(), 10000));
            std::optional<Lease> lease;
            for (;;) {
                // Waiting is not the farm's cost; only the attempts are timed.
                const uint64_t seen = c_.store().changes();
                {
                    RpcTimer timer(c_.rpc_counters(), Rpc::kLease);
                    lease =
                        c_.store().transitions.lease(req->worker_id(), c_.options().lease_seconds);
                }
                if (lease || ctx->IsCancelled() || c_.stopping() ||
                    std::chrono::steady_clock::now() >= until)
                    break;
                c_.store().wait_for_change(seen, 200);
            }
            if (!lease) return Status::OK; // granted = false
            if (ctx->IsCancelled()) {
                // The worker gave up on the call (it is shutting down): the task goes straight
                // back.
                c_.store().transitions.fail(lease->task_id, lease->lease_id, req->worker_id(),
                                            "lease unused", true);
                return Status(StatusCode::CANCELLED, "the call was cancelled");
            }
            resp->set_granted(true);
            resp->set_task_id(lease->task_id);
            resp->set_lease_id(lease->lease_id);
            resp->set_lease_seconds(c_.options().lease_seconds);
            resp->set_job_id(lease->job_id);
            *resp->mutable_spec() = lease->spec;
            resp->set_scene(lease->scene);
            for (const auto& a : lease->assets) *resp->add_assets() = a;
            resp->set_shared_root(lease->shared_root);
            wire::to_proto(lease->task, resp->mutable_task());
            return Status::OK;
        });
    }

    Status Heartbeat(ServerContext* ctx, const v1::HeartbeatRequest* req,
                     v1::HeartbeatResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kWorker, "Heartbeat", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kHeartbeat);
            resp->set_keep_going(c_.store()
                                     .transitions
                                     .heartbeat(req->worker_id(), req->task_id(), req->lease_id(),
                                                c_.options().lease_seconds)
                                     .ok());
            return Status::OK;
        });
    }

    Status CompleteTask(ServerContext* ctx, grpc::ServerReader<v1::CompleteTaskChunk>* reader,
                        v1::CompleteTaskResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kWorker, "CompleteTask", [&]() -> Status {
            // Receiving counts too: on loopback it is the copy through gRPC into the spool.
            RpcTimer timer(c_.rpc_counters(), Rpc::kComplete);
            v1::CompleteTaskChunk msg;
            if (!reader->Read(&msg) || !msg.has_header())
                return Status(StatusCode::INVALID_ARGUMENT,
                              "CompleteTask: the first message must be "
                              "the header");
            const v1::CompleteTaskHeader h = msg.header();
            if (h.disabled_layers_size() > 65535)
                return Status(StatusCode::INVALID_ARGUMENT, "too many disabled layers");
            if (h.size() > kMaxTileBytes)
                return Status(StatusCode::RESOURCE_EXHAUSTED, "tile result larger than 2 GiB");
            const auto info = c_.store().views.task_info(h.task_id());
            if (!info)
                return Status(StatusCode::NOT_FOUND, "no task " + std::to_string(h.task_id()));
            // One spool file per upload (lease and a random part): a duplicate or concurrent upload
            // of the same lease never touches the accepted copy, and its own file is dropped.
            std::string lease = h.lease_id().substr(0, 64);
            for (char& ch : lease)
                if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
            const std::string final_path = c_.spool_dir() + "/" + info->first + "/" +
                                           std::to_string(h.task_id()) + "." + lease + "." +
                                           upload_suffix() + ".tile";
            wire::VerifiedFileWriter out(final_path, false);
            if (Status s = wire::receive_chunks(*reader, msg, out, h.size()); !s.ok()) return s;
            // Before it counts, the spooled result must decode and be this task's tile. Not
            // fsynced: it survives a killed coordinator, and a restart re-checks spooled tiles
            // (power loss costs a re-render, never a corrupt frame).
            const TileTask& want = info->second;
            wire::VerifiedFileWriter::CommitOptions commit;
            commit.durable = false;
            uint64_t samples = 0;
            commit.check = [&](const std::string& path) -> std::string {
                try {
                    const MappedFile bytes(path);
                    TileResult tile;
                    std::string err;
                    if (!decode_tile(bytes.data(), bytes.size(), &tile, &err)) return err;
                    samples = tile.stats.samples;
                    if (!same_tile(tile.task, want)) return "the result is for another tile";
                    return "";
                } catch (const std::exception& e) {
                    return e.what();
                }
            };
            if (!out.commit("", int64_t(h.size()), commit))
                return Status(StatusCode::INVALID_ARGUMENT,
                              "task " + std::to_string(h.task_id()) +
                                  ": bad tile result: " + out.error());
            const std::vector<uint32_t> disabled(h.disabled_layers().begin(),
                                                 h.disabled_layers().end());
            const CompleteOutcome o =
                c_.store().transitions.complete(h.task_id(), h.lease_id(), final_path, disabled);
            if (!o.accepted) std::remove(final_path.c_str()); // a duplicate: harmless, dropped
            if (o.stale) return Status(StatusCode::FAILED_PRECONDITION, o.refused);
            resp->set_accepted(o.accepted);
            if (o.accepted) {
                c_.counters.tile_seconds.observe(h.render_seconds());
                c_.counters.samples_total += samples;
                c_.counters.tiles_completed++;
            }
            if (o.frame_ready) c_.frame_ready(info->first, want.frame);
            return Status::OK;
        });
    }

    Status FailTask(ServerContext* ctx, const v1::FailTaskRequest* req,
                    v1::FailTaskResponse*) override {
        return guarded(c_, ctx, wire::Role::kWorker, "FailTask", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kFail);
            // A worker's error is shown to people and stored: bounded.
            const std::string error = req->error().substr(0, 4096);
            c_.store().transitions.fail(req->task_id(), req->lease_id(), req->worker_id(), error,
                                        req->released());
            if (!req->released())
                log_warning(strprintf("task %lld failed on %s: %s", (long long)req->task_id(),
                                      req->worker_id().c_str(), error.c_str()));
            return Status::OK;
        });
    }

private:
    Coordinator& c_;
};

} // namespace

std::unique_ptr<grpc::Service> make_worker_service(Coordinator& c) {
    return std::make_unique<WorkerServiceImpl>(c);
}

} // namespace umbra::coord
