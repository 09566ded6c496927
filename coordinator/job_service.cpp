// JobService: submission (with full validation before anything is queued), status, the progress
// stream, cancellation and output download.
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include "coordinator/coordinator.h"
#include "coordinator/job_paths.h"
#include "coordinator/rpc_guard.h"
#include "coordinator/submission_check.h"
#include "core/scene/scene_assets.h"
#include "core/util/bounded_text.h"
#include "core/util/log.h"
#include "proto/wire/channel.h"
#include "proto/wire/sha256.h"
#include "proto/wire/spec_convert.h"
#include "umbra/v1/jobs.grpc.pb.h"

namespace umbra::coord {
namespace {

namespace fs = std::filesystem;
using grpc::ServerContext;
using grpc::Status;
using grpc::StatusCode;

bool terminal(v1::JobState s) {
    return s == v1::JOB_DONE || s == v1::JOB_FAILED || s == v1::JOB_CANCELLED;
}

// Bounds on one submission: far beyond real jobs, small enough that a typo or a hostile client
// cannot make the store or the scheduler do unbounded work.
constexpr int64_t kMaxFrames = 100000;
constexpr int64_t kMaxTasks = 2000000;

class JobServiceImpl final : public v1::JobService::Service {
public:
    explicit JobServiceImpl(Coordinator& c) : c_(c) {}

    Status SubmitJob(ServerContext* ctx, const v1::SubmitJobRequest* req,
                     v1::SubmitJobResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kClient, "SubmitJob", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kSubmit);
            try {
                return submit(*req, resp);
            } catch (const DbError&) {
                throw; // the store's trouble, not the submission's: INTERNAL
            } catch (const std::exception& e) {
                return Status(StatusCode::INVALID_ARGUMENT, e.what());
            }
        });
    }

    Status GetJob(ServerContext* ctx, const v1::GetJobRequest* req, v1::JobStatus* resp) override {
        return guarded(c_, ctx, wire::Role::kClient, "GetJob", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kGetJob);
            auto s = c_.store().views.job_status(req->job_id(), true);
            if (!s) return Status(StatusCode::NOT_FOUND, "no job '" + req->job_id() + "'");
            *resp = *s;
            return Status::OK;
        });
    }

    Status ListJobs(ServerContext* ctx, const v1::ListJobsRequest* req,
                    v1::ListJobsResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kClient, "ListJobs", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kListJobs);
            for (auto& j : c_.store().views.list_jobs(req->limit())) *resp->add_jobs() = j;
            return Status::OK;
        });
    }

    Status WatchJob(ServerContext* ctx, const v1::WatchJobRequest* req,
                    grpc::ServerWriter<v1::JobStatus>* writer) override {
        return guarded(c_, ctx, wire::Role::kClient, "WatchJob", [&]() -> Status {
            uint64_t seen = c_.store().changes();
            std::string last;
            for (;;) {
                auto s = c_.store().views.job_status(req->job_id(), false);
                if (!s) return Status(StatusCode::NOT_FOUND, "no job '" + req->job_id() + "'");
                const std::string now = s->SerializeAsString();
                if (now != last) {
                    if (!writer->Write(*s)) return Status::OK; // the client went away
                    last = now;
                }
                if (terminal(s->state())) return Status::OK;
                if (ctx->IsCancelled()) return Status::CANCELLED;
                seen = c_.store().wait_for_change(seen, 1000);
            }
        });
    }

    Status CancelJob(ServerContext* ctx, const v1::CancelJobRequest* req,
                     v1::CancelJobResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kClient, "CancelJob", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kCancelJob);
            // Cancelling a finished job is refused but answered: its state is what it is.
            const JobOutcome o = c_.store().transitions.cancel(req->job_id());
            if (!o.known) return Status(StatusCode::NOT_FOUND, bound_text(o.refused));
            if (o.state == v1::JOB_CANCELLED) c_.remove_cancelled_spool();
            resp->set_state(o.state);
            return Status::OK;
        });
    }

    Status RetryJob(ServerContext* ctx, const v1::RetryJobRequest* req,
                    v1::RetryJobResponse* resp) override {
        return guarded(c_, ctx, wire::Role::kClient, "RetryJob", [&]() -> Status {
            RpcTimer timer(c_.rpc_counters(), Rpc::kCancelJob);
            const JobOutcome o = c_.store().transitions.retry(req->job_id());
            if (!o.known) return Status(StatusCode::NOT_FOUND, bound_text(o.refused));
            if (!o.ok()) return Status(StatusCode::FAILED_PRECONDITION, bound_text(o.refused));
            c_.merge_ready_frames();
            resp->set_state(o.state);
            resp->set_tasks_queued(o.tasks_queued);
            return Status::OK;
        });
    }

    Status FetchOutput(ServerContext* ctx, const v1::FetchOutputRequest* req,
                       grpc::ServerWriter<v1::Chunk>* writer) override {
        return guarded(c_, ctx, wire::Role::kClient, "FetchOutput", [&]() -> Status {
            auto s = c_.store().views.job_status(req->job_id(), true);
            if (!s) return Status(StatusCode::NOT_FOUND, "no job '" + req->job_id() + "'");
            for (const v1::FrameStatus& f : s->frames()) {
                if (f.frame() != req->frame()) continue;
                if (!f.written())
                    return Status(StatusCode::FAILED_PRECONDITION,
                                  "frame " + std::to_string(f.frame()) + " is not finished");
                const fs::path path = fs::path(c_.options().output_root) / f.output();
                if (!fs::exists(path))
                    return Status(StatusCode::NOT_FOUND, path.string() + ": missing");
                v1::Chunk chunk;
                if (!wire::stream_file(path.string(), [&](const char* d, size_t n) {
                        chunk.set_data(d, n);
                        return writer->Write(chunk);
                    }))
                    return Status(StatusCode::UNAVAILABLE, path.string() + ": streaming failed");
                return Status::OK;
            }
            return Status(StatusCode::NOT_FOUND, "job '" + req->job_id() + "' has no frame " +
                                                     std::to_string(req->frame()));
        });
    }

private:
    Status submit(const v1::SubmitJobRequest& req, v1::SubmitJobResponse* resp) {
        const auto bad = [](const std::string& m) {
            return Status(StatusCode::INVALID_ARGUMENT, m);
        };
        JobSpec spec = wire::from_proto(req.spec());
        // Output paths live under the output root, whatever the client wrote.
        if (const std::string p = asset_name_problem(spec.output); !p.empty())
            return bad("output: " + p + " (it is relative to the coordinator's --output-root)");
        Lease job;
        job.scene = req.scene();
        job.shared_root = req.shared_root();
        job.spec = req.spec();
        // Counted before anything is looked up: a request of a million assets costs nothing.
        if (req.assets_size() > c_.options().max_job_assets)
            return bad("a job may ship at most " + std::to_string(c_.options().max_job_assets) +
                       " files (--max-job-assets); this one lists " +
                       std::to_string(req.assets_size()));
        if (job.shared_root.empty()) {
            bool has_scene = false;
            std::set<std::string> names;
            for (const v1::Asset& a : req.assets()) {
                if (const std::string p = asset_name_problem(a.name()); !p.empty())
                    return bad("asset " + a.name() + ": " + p);
                if (fs::path(a.name()).lexically_normal().string() != a.name())
                    return bad("asset " + a.name() + ": name is not in normal form");
                if (!names.insert(a.name()).second)
                    return bad("asset " + a.name() + " is listed twice");
                if (!wire::is_sha256_hex(a.sha256()))
                    return bad("asset " + a.name() + ": '" + a.sha256() +
                               "' is not a SHA-256 in lowercase hex");
                if (!c_.store().views.has_blob(a.sha256()) || !fs::exists(c_.blob_path(a.sha256())))
                    return Status(StatusCode::FAILED_PRECONDITION, "asset " + a.name() + " (" +
                                                                       a.sha256() +
                                                                       ") has not been uploaded");
                has_scene |= a.name() == req.scene();
                job.assets.push_back(a);
            }
            if (!has_scene) return bad("scene '" + req.scene() + "' is not among the assets");
        } else if (!fs::path(job.shared_root).is_absolute()) {
            return bad("shared_root must be an absolute path, got '" + job.shared_root + "'");
        } else if (const std::string allowed = allowed_shared_root(job.shared_root);
                   allowed.empty()) {
            return Status(StatusCode::PERMISSION_DENIED,
                          c_.options().shared_roots.empty()
                              ? "this coordinator reads no shared folders (start it with "
                                "--shared-root DIR to allow submissions with --shared)"
                              : "shared folder " + job.shared_root +
                                    " is not inside any of the coordinator's --shared-root "
                                    "folders");
        }
        const CoordinatorOptions& o = c_.options();
        uint64_t asset_bytes = 0;
        for (const v1::Asset& a : job.assets) {
            std::error_code ec;
            asset_bytes += fs::file_size(c_.blob_path(a.sha256()), ec);
        }
        if (asset_bytes > o.max_job_asset_bytes)
            return bad("the job's files add up to " + std::to_string(asset_bytes) +
                       " bytes; a job may ship at most " + std::to_string(o.max_job_asset_bytes) +
                       " (--max-job-asset-bytes)");
        const JobAssets assets = job_assets(c_.blobs(), job);
        // Full validation (the first frame loads with every asset, every frame's assets are
        // there, shared files stay inside their folder) in a child process: the coordinator
        // never parses what clients upload.
        SubmissionCheck check;
        check.scene_path = assets.scene_path;
        check.display_name = job.scene;
        check.spec = spec;
        if (!assets.shared)
            check.assets = assets.map;
        else
            check.shared_root = allowed_shared_root(job.shared_root);
        const SubmissionVerdict verdict = check_submission_in_child(
            c_.validator(), check,
            {o.validate_max_memory_mb, o.validate_max_cpu_seconds, o.validate_timeout_seconds});
        if (!verdict.ok) return bad(verdict.error);
        spec = verdict.spec;
        const int64_t frame_count = spec.frame_count();
        if (frame_count > kMaxFrames)
            return bad("frames " + std::to_string(spec.first_frame) + "-" +
                       std::to_string(spec.last_frame) + ": a job renders at most " +
                       std::to_string(kMaxFrames) + " frames");
        const std::vector<TileTask> tasks = job_frame_tasks(spec.first_frame, verdict.window, spec);
        const int64_t total_tasks = int64_t(tasks.size()) * frame_count;
        if (total_tasks > kMaxTasks)
            return bad(std::to_string(total_tasks) +
                       " tile tasks (frames x tiles x sample "
                       "splits): a job may have at most " +
                       std::to_string(kMaxTasks) + "; use larger tiles or fewer frames");
        if (std::string why = output_root_problem(); !why.empty())
            return Status(StatusCode::FAILED_PRECONDITION, why);
        std::vector<NewFrame> frames;
        for (const int f : spec.frames()) {
            NewFrame nf;
            nf.frame = f;
            nf.output = fs::path(frame_output_path(spec.output, f)).lexically_normal().string();
            path_inside(c_.options().output_root, nf.output, "output");
            nf.tasks = tasks;
            for (TileTask& t : nf.tasks) t.frame = f;
            frames.push_back(std::move(nf));
        }
        v1::JobSpec stored = wire::to_proto(spec); // frames resolved
        resp->set_job_id(
            c_.store().transitions.submit(stored, job.scene, job.shared_root, job.assets, frames));
        log_info(strprintf("job %s: %s, frames %d-%d, %zu tasks per frame", resp->job_id().c_str(),
                           job.scene.c_str(), spec.first_frame, spec.last_frame, tasks.size()));
        return Status::OK;
    }

    // The --shared-root folder `dir` is in, or "" if none.
    std::string allowed_shared_root(const std::string& dir) const {
        for (const std::string& root : c_.options().shared_roots)
            if (is_inside(root, dir)) return root;
        return "";
    }

    // Why frames could not be written under the output root right now, or "".
    std::string output_root_problem() const {
        const std::string& root = c_.options().output_root;
        std::error_code ec;
        fs::create_directories(root, ec);
        if (ec) return "output root " + root + ": " + ec.message();
        if (!fs::is_directory(root)) return "output root " + root + " is not a folder";
        if (::access(root.c_str(), W_OK) != 0)
            return "output root " + root + " is not writable: " + std::strerror(errno);
        return "";
    }

    Coordinator& c_;
};

} // namespace

std::unique_ptr<grpc::Service> make_job_service(Coordinator& c) {
    return std::make_unique<JobServiceImpl>(c);
}

} // namespace umbra::coord
