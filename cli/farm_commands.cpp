#include "cli/farm_commands.h"

#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <grpcpp/grpcpp.h>
#include <memory>

#include "cli/job_options.h"
#include "cli/progress.h"
#include "core/io/exr_io.h"
#include "core/io/png_io.h"
#include "core/scene/scene_assets.h"
#include "proto/wire/channel.h"
#include "proto/wire/sha256.h"
#include "proto/wire/spec_convert.h"
#include "proto/wire/verified_file.h"
#include "umbra/v1/assets.grpc.pb.h"
#include "umbra/v1/jobs.grpc.pb.h"

namespace umbra::cli {
namespace {

namespace fs = std::filesystem;

struct FarmArgs {
    std::string coordinator = "127.0.0.1:7878";
    std::string scene, output, job, dir;
    JobOptions job_options; // submit: shared with umbra render
    bool wait = false, quiet = false, shared = false, no_preview = false;
    int priority = 0;
    // Security (docs/farm.md): the coordinator's token and TLS files.
    std::string token_file, tls_ca, tls_cert, tls_key, tls_server_name;
};

// A channel to the coordinator with the token and TLS the flags ask for. Throws naming the file
// if a token or certificate cannot be read.
std::shared_ptr<grpc::Channel> connect(const FarmArgs& a) {
    return wire::make_channel(a.coordinator,
                              wire::client_security_from_flags(a.token_file, a.tls_ca, a.tls_cert,
                                                               a.tls_key, a.tls_server_name));
}

int fail(const std::string& msg) {
    std::fprintf(stderr, "umbra: error: %s\n", msg.c_str());
    return 2;
}

int rpc_fail(const char* what, const grpc::Status& s, const std::string& target) {
    if (s.error_code() == grpc::StatusCode::UNAVAILABLE)
        std::fprintf(stderr, "umbra: error: %s: coordinator %s is unreachable (%s)\n", what,
                     target.c_str(), s.error_message().c_str());
    else
        std::fprintf(stderr, "umbra: error: %s: %s\n", what, s.error_message().c_str());
    return 1;
}

// Follows a job to its end with a progress bar; returns the final status.
int watch_job(const FarmArgs& a, const std::string& job_id, bool quiet) {
    const std::string& target = a.coordinator;
    auto stub = v1::JobService::NewStub(connect(a));
    grpc::ClientContext ctx;
    v1::WatchJobRequest req;
    req.set_job_id(job_id);
    auto reader = stub->WatchJob(&ctx, req);
    Progress progress(job_id, quiet, "tasks");
    v1::JobStatus st;
    bool any = false;
    while (reader->Read(&st)) {
        any = true;
        progress.update(size_t(st.tasks_done()), size_t(st.tasks_total()));
    }
    progress.finish();
    const grpc::Status s = reader->Finish();
    if (!s.ok()) return rpc_fail("watch", s, target);
    if (!any) return fail("watch: no status received");
    std::fprintf(stderr, "umbra: job %s %s: %d/%d frames written%s%s\n", job_id.c_str(),
                 wire::job_state_name(st.state()), st.frames_done(), st.frames_total(),
                 st.error().empty() ? "" : ": ", st.error().c_str());
    return st.state() == v1::JOB_DONE ? 0 : 1;
}

// Where a job's files live relative to each other: the deepest common folder of the scene and
// its assets, lexically (as the scene's relative names resolve).
struct JobRoot {
    std::string root;       // absolute
    std::string scene_name; // the scene's path below root
    std::string name_of(const std::string& path) const {
        return fs::absolute(path).lexically_normal().lexically_relative(root).string();
    }
};

JobRoot job_root(const std::string& scene, const std::vector<SceneAsset>& files) {
    const fs::path scene_abs = fs::absolute(scene).lexically_normal();
    fs::path root = scene_abs.parent_path();
    for (const SceneAsset& f : files) {
        const fs::path p = fs::absolute(f.path).lexically_normal();
        fs::path common;
        for (auto ri = root.begin(), pi = p.begin();
             ri != root.end() && pi != p.end() && *ri == *pi; ++ri, ++pi)
            common /= *ri;
        root = common;
    }
    JobRoot r;
    r.root = root.string();
    r.scene_name = scene_abs.lexically_relative(root).string();
    return r;
}

int run_submit(const FarmArgs& a) {
    JobSpec spec;
    std::string err;
    if (!job_spec_from_options(a.job_options, &spec, &err)) return fail(err);
    spec.priority = a.priority;
    spec.output = a.output;
    // Validate here first, so a bad scene is refused before a byte is uploaded (the coordinator
    // validates again: it trusts no client).
    std::vector<SceneAsset> files;
    try {
        LoadOptions lo;
        lo.frame = spec.first_frame;
        const std::unique_ptr<Scene> scene = load_scene(a.scene, {}, lo);
        JobSpec resolved = spec;
        resolve_job_spec(resolved, scene->frames);
        files = list_scene_assets(a.scene, resolved.frames(), !a.shared);
    } catch (const std::exception& e) {
        return fail(e.what());
    }
    // The job's root: the deepest folder holding the scene and every file it names (which may
    // sit beside the scene's folder, as "../cache/smoke.vdb"). Names are relative to it; the
    // scene's own name keeps its folder, so its relative names resolve as on this machine.
    const JobRoot root = job_root(a.scene, files);
    v1::SubmitJobRequest req;
    *req.mutable_spec() = wire::to_proto(spec);
    req.set_scene(root.scene_name);
    auto channel = connect(a);
    if (a.shared) {
        req.set_shared_root(root.root);
    } else {
        for (SceneAsset& f : files) f.name = root.name_of(f.path);
        files.push_back({root.scene_name, a.scene, "(the scene)"});
        auto assets = v1::AssetService::NewStub(channel);
        v1::HasBlobsRequest has;
        for (const SceneAsset& f : files) {
            uint64_t size = 0;
            v1::Asset* asset = req.add_assets();
            try {
                asset->set_sha256(wire::sha256_file(f.path, &size));
            } catch (const std::exception& e) {
                return fail(e.what());
            }
            asset->set_name(f.name);
            asset->set_size(size);
            has.add_sha256(asset->sha256());
        }
        v1::HasBlobsResponse missing;
        {
            grpc::ClientContext ctx;
            wire::set_deadline(ctx, 30);
            const grpc::Status s = assets->HasBlobs(&ctx, has, &missing);
            if (!s.ok()) return rpc_fail("submit", s, a.coordinator);
        }
        // Only what the coordinator lacks travels; the rest is deduplicated by content.
        const std::set<std::string> need(missing.missing().begin(), missing.missing().end());
        std::set<std::string> sent;
        uint64_t sent_bytes = 0;
        for (int i = 0; i < req.assets_size(); ++i) {
            const v1::Asset& asset = req.assets(i);
            if (!need.count(asset.sha256()) || !sent.insert(asset.sha256()).second) continue;
            grpc::ClientContext ctx;
            v1::UploadBlobResponse resp;
            auto writer = assets->UploadBlob(&ctx, &resp);
            v1::UploadBlobChunk msg;
            msg.mutable_header()->set_sha256(asset.sha256());
            msg.mutable_header()->set_size(asset.size());
            bool ok = writer->Write(msg);
            std::ifstream in(files[size_t(i)].path, std::ios::binary);
            std::vector<char> buf(wire::kChunkBytes);
            while (ok && in) {
                in.read(buf.data(), std::streamsize(buf.size()));
                if (in.gcount() <= 0) break;
                v1::UploadBlobChunk data;
                data.set_data(buf.data(), size_t(in.gcount()));
                ok = writer->Write(data);
            }
            writer->WritesDone();
            const grpc::Status s = writer->Finish();
            if (!s.ok()) return rpc_fail(("uploading " + asset.name()).c_str(), s, a.coordinator);
            sent_bytes += asset.size();
        }
        if (!a.quiet)
            std::fprintf(stderr, "umbra: %d assets, %zu uploaded (%.1f MB), %zu already there\n",
                         req.assets_size(), sent.size(), double(sent_bytes) / 1e6,
                         size_t(req.assets_size()) - sent.size());
    }
    auto jobs = v1::JobService::NewStub(channel);
    v1::SubmitJobResponse resp;
    grpc::ClientContext ctx;
    wire::set_deadline(ctx, 120);
    const grpc::Status s = jobs->SubmitJob(&ctx, req, &resp);
    if (!s.ok()) return rpc_fail("submit", s, a.coordinator);
    // The job id is the first line of standard output: scripts read it.
    std::printf("%s\n", resp.job_id().c_str());
    std::fflush(stdout);
    if (!a.wait) return 0;
    return watch_job(a, resp.job_id(), a.quiet);
}

void print_job(const v1::JobStatus& j, bool frames) {
    std::printf("%-18s %-9s frames %d/%d  tasks %d/%d (%d running)  %s%s%s\n", j.job_id().c_str(),
                wire::job_state_name(j.state()), j.frames_done(), j.frames_total(), j.tasks_done(),
                j.tasks_total(), j.tasks_running(), j.scene().c_str(),
                j.error().empty() ? "" : "  error: ", j.error().c_str());
    if (frames)
        for (const v1::FrameStatus& f : j.frames())
            std::printf("  frame %-6d %3d/%-3d tasks  %s%s\n", f.frame(), f.tasks_done(),
                        f.tasks_total(), f.output().c_str(), f.written() ? "" : " (pending)");
    if (frames)
        for (const std::string& note : j.notes()) std::printf("  note: %s\n", note.c_str());
}

int run_status(const FarmArgs& a) {
    auto stub = v1::JobService::NewStub(connect(a));
    grpc::ClientContext ctx;
    wire::set_deadline(ctx, 30);
    if (!a.job.empty()) {
        v1::GetJobRequest req;
        req.set_job_id(a.job);
        v1::JobStatus st;
        const grpc::Status s = stub->GetJob(&ctx, req, &st);
        if (!s.ok()) return rpc_fail("status", s, a.coordinator);
        print_job(st, true);
        return 0;
    }
    v1::ListJobsRequest req;
    req.set_limit(50);
    v1::ListJobsResponse resp;
    const grpc::Status s = stub->ListJobs(&ctx, req, &resp);
    if (!s.ok()) return rpc_fail("status", s, a.coordinator);
    for (const auto& j : resp.jobs()) print_job(j, false);
    return 0;
}

int run_cancel(const FarmArgs& a) {
    auto stub = v1::JobService::NewStub(connect(a));
    grpc::ClientContext ctx;
    wire::set_deadline(ctx, 30);
    v1::CancelJobRequest req;
    req.set_job_id(a.job);
    v1::CancelJobResponse resp;
    const grpc::Status s = stub->CancelJob(&ctx, req, &resp);
    if (!s.ok()) return rpc_fail("cancel", s, a.coordinator);
    std::printf("%s %s\n", a.job.c_str(), wire::job_state_name(resp.state()));
    return 0;
}

int run_retry(const FarmArgs& a) {
    auto stub = v1::JobService::NewStub(connect(a));
    grpc::ClientContext ctx;
    wire::set_deadline(ctx, 30);
    v1::RetryJobRequest req;
    req.set_job_id(a.job);
    v1::RetryJobResponse resp;
    const grpc::Status s = stub->RetryJob(&ctx, req, &resp);
    if (!s.ok()) return rpc_fail("retry", s, a.coordinator);
    std::printf("%s running again: %d tasks queued, finished tiles kept\n", a.job.c_str(),
                resp.tasks_queued());
    if (!a.wait) return 0;
    return watch_job(a, a.job, a.quiet);
}

// PNG previews of a fetched frame, named as `umbra render` names them: OUT.png for the main
// image and OUT.<part>.png for each shadow layer while there are at most 7.
std::string write_fetched_previews(const fs::path& exr) {
    // Part by part: a frame of a thousand layers is never read whole.
    const ExrFile file(exr.string());
    std::vector<int> layers;
    for (int i = 1; i < file.parts(); ++i)
        if (file.header(i).name.rfind("shadow_", 0) == 0 && file.header(i).name != "shadow_ratio")
            layers.push_back(i);
    std::string written;
    auto preview = [&](int index, const fs::path& png) {
        const ExrPartData part = file.read(index);
        int ch[3] = {-1, -1, -1};
        const auto& names = part.image.channel_names;
        for (size_t c = 0; c < names.size(); ++c) {
            const char last = names[c].empty() ? ' ' : names[c].back();
            if (last == 'R') ch[0] = int(c);
            if (last == 'G') ch[1] = int(c);
            if (last == 'B') ch[2] = int(c);
        }
        if (ch[0] < 0 || ch[1] < 0 || ch[2] < 0) return;
        write_png_preview(png.string(), part.image, ch[0], ch[1], ch[2]);
        written += (written.empty() ? "" : ", ") + png.string();
    };
    fs::path stem = exr;
    stem.replace_extension("");
    if (file.parts() > 0) preview(0, stem.string() + ".png");
    if (layers.size() <= 7)
        for (int i : layers) preview(i, stem.string() + "." + file.header(i).name + ".png");
    return written;
}

int run_fetch(const FarmArgs& a) {
    auto stub = v1::JobService::NewStub(connect(a));
    v1::JobStatus st;
    {
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 30);
        v1::GetJobRequest req;
        req.set_job_id(a.job);
        const grpc::Status s = stub->GetJob(&ctx, req, &st);
        if (!s.ok()) return rpc_fail("fetch", s, a.coordinator);
    }
    std::error_code ec;
    fs::create_directories(a.dir, ec);
    int fetched = 0, pending = 0;
    for (const v1::FrameStatus& f : st.frames()) {
        if (!f.written()) {
            ++pending;
            continue;
        }
        // The file keeps its name under DIR; the coordinator's folders are its own business.
        const fs::path out = fs::path(a.dir) / fs::path(f.output()).filename();
        grpc::ClientContext ctx;
        v1::FetchOutputRequest req;
        req.set_job_id(a.job);
        req.set_frame(f.frame());
        auto reader = stub->FetchOutput(&ctx, req);
        wire::VerifiedFileWriter w(out.string());
        v1::Chunk chunk;
        while (reader->Read(&chunk)) w.write(chunk.data().data(), chunk.data().size());
        const grpc::Status s = reader->Finish();
        if (!s.ok()) return rpc_fail("fetch", s, a.coordinator);
        if (!w.commit()) return fail(w.error());
        if (!a.quiet) std::fprintf(stderr, "umbra: fetched %s\n", out.c_str());
        if (!a.no_preview) {
            try {
                const std::string png = write_fetched_previews(out);
                if (!a.quiet && !png.empty())
                    std::fprintf(stderr, "umbra: wrote %s\n", png.c_str());
            } catch (const std::exception& e) {
                // The frame is fetched; a preview that cannot be made is only reported.
                std::fprintf(stderr, "umbra: warning: no preview of %s: %s\n", out.c_str(),
                             e.what());
            }
        }
        ++fetched;
    }
    if (!a.quiet)
        std::fprintf(stderr, "umbra: %d frames fetched into %s%s\n", fetched, a.dir.c_str(),
                     pending ? (", " + std::to_string(pending) + " not finished yet").c_str() : "");
    return 0;
}

void add_coordinator_option(CLI::App* cmd, FarmArgs& a) {
    cmd->add_option("--coordinator", a.coordinator, "Coordinator address HOST:PORT")
        ->envname("UMBRA_COORDINATOR");
    cmd->add_option("--token-file", a.token_file, "File holding the coordinator's client token")
        ->envname("UMBRA_TOKEN_FILE");
    cmd->add_option("--tls-ca", a.tls_ca, "Speak TLS; verify the coordinator against this CA")
        ->envname("UMBRA_TLS_CA");
    cmd->add_option("--tls-cert", a.tls_cert, "Client certificate (PEM), for mutual TLS");
    cmd->add_option("--tls-key", a.tls_key, "The client certificate's key (PEM)");
    cmd->add_option("--tls-server-name", a.tls_server_name,
                    "Verify the coordinator's certificate for this name instead of the host's");
}

// Runs a command; an error reading a token or certificate file is a clear message, not a crash.
template <class F> int guarded_command(F&& f) {
    try {
        return f();
    } catch (const std::exception& e) {
        return fail(e.what());
    }
}

} // namespace

void add_farm_commands(CLI::App& app) {
    auto a = std::make_shared<FarmArgs>();
    CLI::App* submit = app.add_subcommand("submit", "Submit a scene to the farm as a job");
    submit->add_option("scene", a->scene, "Scene file (JSON)")->required();
    add_coordinator_option(submit, *a);
    submit
        ->add_option("-o,--output", a->output,
                     "Output EXR pattern relative to the coordinator's output root; #### is the "
                     "frame number")
        ->required();
    add_job_options(submit, a->job_options, 64);
    submit->add_option("--priority", a->priority, "Higher runs first");
    submit->add_flag("--shared", a->shared,
                     "Workers read the scene's folder in place (shared filesystem); no upload");
    submit->add_flag("--wait", a->wait,
                     "Follow the job with a progress bar; non-zero exit unless "
                     "it finishes");
    submit->add_flag("-q,--quiet", a->quiet, "No progress or summary");
    submit->final_callback(
        [a] { throw CLI::RuntimeError(guarded_command([&] { return run_submit(*a); })); });

    CLI::App* status = app.add_subcommand("status", "Show jobs, or one job's frames");
    status->add_option("job", a->job, "Job id");
    add_coordinator_option(status, *a);
    status->final_callback(
        [a] { throw CLI::RuntimeError(guarded_command([&] { return run_status(*a); })); });

    CLI::App* watch = app.add_subcommand("watch", "Follow a job until it ends");
    watch->add_option("job", a->job, "Job id")->required();
    add_coordinator_option(watch, *a);
    watch->add_flag("-q,--quiet", a->quiet, "No progress bar");
    watch->final_callback([a] {
        throw CLI::RuntimeError(guarded_command([&] { return watch_job(*a, a->job, a->quiet); }));
    });

    CLI::App* cancel = app.add_subcommand("cancel", "Cancel a job (running workers stop)");
    cancel->add_option("job", a->job, "Job id")->required();
    add_coordinator_option(cancel, *a);
    cancel->final_callback(
        [a] { throw CLI::RuntimeError(guarded_command([&] { return run_cancel(*a); })); });

    CLI::App* retry = app.add_subcommand(
        "retry", "Run a failed or cancelled job again, keeping the tiles it finished");
    retry->add_option("job", a->job, "Job id")->required();
    add_coordinator_option(retry, *a);
    retry->add_flag("--wait", a->wait, "Follow the job to its end; non-zero exit unless done");
    retry->add_flag("-q,--quiet", a->quiet, "No progress bar");
    retry->final_callback(
        [a] { throw CLI::RuntimeError(guarded_command([&] { return run_retry(*a); })); });

    CLI::App* fetch = app.add_subcommand("fetch", "Download a job's finished frames into DIR");
    fetch->add_option("job", a->job, "Job id")->required();
    fetch->add_option("dir", a->dir, "Destination folder")->required();
    add_coordinator_option(fetch, *a);
    fetch->add_flag("-q,--quiet", a->quiet, "No summary");
    fetch->add_flag("--no-preview", a->no_preview, "Do not write PNG previews of the frames");
    fetch->final_callback(
        [a] { throw CLI::RuntimeError(guarded_command([&] { return run_fetch(*a); })); });
}

} // namespace umbra::cli
