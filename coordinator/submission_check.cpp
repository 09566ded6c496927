#include "coordinator/submission_check.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <iostream>
#include <iterator>
#include <new>
#include <poll.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "coordinator/job_paths.h"
#include "core/scene/scene_assets.h"
#include "core/util/bounded_text.h"
#include "proto/wire/spec_convert.h"
#include "umbra/v1/validation.pb.h"

extern char** environ;

namespace umbra::coord {

std::string submission_check_to_bytes(const SubmissionCheck& c) {
    v1::SubmissionCheck p;
    p.set_scene_path(c.scene_path);
    p.set_display_name(c.display_name);
    *p.mutable_spec() = wire::to_proto(c.spec);
    p.set_uploaded(c.assets.has_value());
    if (c.assets)
        for (const auto& [name, path] : *c.assets) (*p.mutable_assets())[name] = path;
    p.set_shared_root(c.shared_root);
    return p.SerializeAsString();
}

SubmissionCheck submission_check_from_bytes(const std::string& bytes) {
    v1::SubmissionCheck p;
    if (!p.ParseFromString(bytes)) throw std::invalid_argument("not a SubmissionCheck message");
    SubmissionCheck c;
    c.scene_path = p.scene_path();
    c.display_name = p.display_name();
    c.spec = wire::from_proto(p.spec());
    c.shared_root = p.shared_root();
    if (p.uploaded()) c.assets.emplace(p.assets().begin(), p.assets().end());
    return c;
}

std::string verdict_to_bytes(const SubmissionVerdict& v) {
    v1::SubmissionVerdict p;
    p.set_ok(v.ok);
    p.set_error(bound_text(v.error));
    if (v.ok) {
        *p.mutable_spec() = wire::to_proto(v.spec);
        p.set_x0(v.window.x0), p.set_y0(v.window.y0), p.set_x1(v.window.x1), p.set_y1(v.window.y1),
            p.set_spp(v.window.spp);
    }
    return p.SerializeAsString();
}

SubmissionVerdict verdict_from_bytes(const std::string& bytes) {
    v1::SubmissionVerdict p;
    if (!p.ParseFromString(bytes)) throw std::invalid_argument("not a SubmissionVerdict message");
    SubmissionVerdict v;
    v.ok = p.ok();
    v.error = bound_text(p.error());
    if (v.ok) {
        v.spec = wire::from_proto(p.spec());
        v.window = {p.x0(), p.y0(), p.x1(), p.y1(), p.spp()};
    }
    return v;
}

SubmissionVerdict check_submission(const SubmissionCheck& c,
                                   const std::function<void(const std::string&)>& on_asset) {
    SubmissionVerdict v;
    try {
        JobSpec spec = c.spec;
        const auto* map = c.assets ? &*c.assets : nullptr;
        // Full validation: the first frame loads, every frame's assets are there, the spec fits.
        const std::unique_ptr<Scene> first = load_job_frame(
            c.scene_path, spec, spec.first_frame, map, 1, false, c.display_name, on_asset);
        resolve_job_spec(spec, first->frames);
        const std::vector<SceneAsset> used =
            list_scene_assets(c.scene_path, spec.frames(), !!map, map, c.display_name);
        if (!map) {
            // Read in place: a symlink must not lead out of the allowed folder.
            if (!is_inside(c.shared_root, c.scene_path))
                throw std::invalid_argument("scene " + c.scene_path +
                                            " resolves outside the shared folder " + c.shared_root);
            for (const SceneAsset& a : used)
                if (!is_inside(c.shared_root, a.path))
                    throw std::invalid_argument("asset " + a.name + " (" + a.path +
                                                ") resolves outside the shared folder " +
                                                c.shared_root + " (a symlink points out of it)");
        }
        v.spec = spec;
        v.window = frame_window(*first);
        v.ok = true;
    } catch (const std::bad_alloc&) {
        v.error = "out of memory";
    } catch (const std::exception& e) {
        v.error = bound_text(e.what());
    }
    return v;
}

namespace {

struct Pipe {
    int fd[2] = {-1, -1};
    Pipe() {
        if (::pipe2(fd, O_CLOEXEC) != 0) throw std::runtime_error(std::strerror(errno));
    }
    ~Pipe() {
        for (int f : fd)
            if (f >= 0) ::close(f);
    }
    void close_end(int i) {
        if (fd[i] >= 0) ::close(fd[i]);
        fd[i] = -1;
    }
};

std::string limit_text(uint64_t mb) {
    return mb % 1024 == 0 ? std::to_string(mb / 1024) + " GB" : std::to_string(mb) + " MB";
}

} // namespace

SubmissionVerdict check_submission_in_child(const std::string& validator,
                                            const SubmissionCheck& check,
                                            const ValidationLimits& limits) {
    SubmissionVerdict v;
    const std::string request = submission_check_to_bytes(check);
    Pipe in, out, err;
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_adddup2(&fa, in.fd[0], 0);
    posix_spawn_file_actions_adddup2(&fa, out.fd[1], 1);
    posix_spawn_file_actions_adddup2(&fa, err.fd[1], 2);
    // Nothing of the coordinator's (sockets, the store, blobs) reaches the child.
    posix_spawn_file_actions_addclosefrom_np(&fa, 3);
    const std::string mem = std::to_string(limits.max_memory_mb);
    const std::string cpu = std::to_string(int(std::ceil(limits.max_cpu_seconds)));
    std::vector<std::string> args = {validator, "--max-memory-mb", mem, "--max-cpu-seconds", cpu};
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    pid_t pid = -1;
    const int rc = posix_spawn(&pid, validator.c_str(), &fa, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0) {
        v.error = "cannot start the asset validator " + validator + ": " + std::strerror(rc);
        return v;
    }
    in.close_end(0);
    out.close_end(1);
    err.close_end(1);
    for (int f : {in.fd[1], out.fd[0], err.fd[0]}) ::fcntl(f, F_SETFL, O_NONBLOCK);

    const auto deadline = std::chrono::steady_clock::now() +
                          std::chrono::milliseconds(int64_t(limits.timeout_seconds * 1000));
    size_t written = 0;
    std::string answer, diagnostics, asset = check.display_name;
    bool timed_out = false;
    constexpr size_t kMaxAnswer = 64 * 1024;
    while (out.fd[0] >= 0 || err.fd[0] >= 0) {
        const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                              deadline - std::chrono::steady_clock::now())
                              .count();
        if (left <= 0) {
            timed_out = true;
            break;
        }
        pollfd p[3];
        int n = 0;
        if (in.fd[1] >= 0) p[n++] = {in.fd[1], POLLOUT, 0};
        if (out.fd[0] >= 0) p[n++] = {out.fd[0], POLLIN, 0};
        if (err.fd[0] >= 0) p[n++] = {err.fd[0], POLLIN, 0};
        if (::poll(p, nfds_t(n), int(std::min<int64_t>(left, 1000))) < 0 && errno != EINTR) break;
        for (int i = 0; i < n; ++i) {
            if (!p[i].revents) continue;
            if (p[i].fd == in.fd[1]) {
                const ssize_t w =
                    ::write(in.fd[1], request.data() + written, request.size() - written);
                if (w > 0) written += size_t(w);
                if (w < 0 && errno != EAGAIN) in.close_end(1); // the child is gone
                if (written == request.size()) in.close_end(1);
                continue;
            }
            char buf[4096];
            const ssize_t r = ::read(p[i].fd, buf, sizeof buf);
            if (r <= 0) {
                if (r == 0 || errno != EAGAIN) (p[i].fd == out.fd[0] ? out : err).close_end(0);
                continue;
            }
            if (p[i].fd == out.fd[0]) {
                if (answer.size() < kMaxAnswer) answer.append(buf, size_t(r));
            } else {
                // Progress lines ("asset NAME") name what a dying child was reading.
                diagnostics.append(buf, size_t(r));
                size_t nl;
                while ((nl = diagnostics.find('\n')) != std::string::npos) {
                    const std::string line = diagnostics.substr(0, nl);
                    diagnostics.erase(0, nl + 1);
                    if (line.rfind("asset ", 0) == 0) asset = bound_text(line.substr(6), 256);
                }
                if (diagnostics.size() > 4096) diagnostics.erase(0, diagnostics.size() - 4096);
            }
        }
    }
    if (timed_out) ::kill(pid, SIGKILL);
    int status = 0;
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    const std::string what = "asset validation of " + asset;
    if (timed_out) {
        v.error = what + " took longer than " + std::to_string(int(limits.timeout_seconds)) + " s";
        return v;
    }
    if (WIFSIGNALED(status)) {
        const int sig = WTERMSIG(status);
        v.error = sig == SIGXCPU || sig == SIGKILL
                      ? what + " used more than " + cpu + " s of CPU"
                      : what + " crashed (signal " + std::to_string(sig) + ", " + strsignal(sig) +
                            ") within its " + limit_text(limits.max_memory_mb) + " memory limit";
        return v;
    }
    try {
        v = verdict_from_bytes(answer);
    } catch (const std::exception&) {
        v = {};
        v.error = what + " failed (exit status " + std::to_string(WEXITSTATUS(status)) +
                  ") without an answer" +
                  (diagnostics.empty() ? "" : ": " + bound_text(diagnostics, 512));
        return v;
    }
    if (!v.ok && v.error == "out of memory")
        v.error = what + " exceeded " + limit_text(limits.max_memory_mb);
    else if (!v.ok && v.error.find("out of memory") != std::string::npos)
        v.error = bound_text(v.error + " (validation is limited to " +
                             limit_text(limits.max_memory_mb) + ")");
    return v;
}

int validate_main(int argc, char** argv) {
    uint64_t memory_mb = 2048;
    int cpu_seconds = 60;
    for (int i = 1; i + 1 < argc; i += 2) {
        const std::string k = argv[i];
        if (k == "--max-memory-mb")
            memory_mb = std::stoull(argv[i + 1]);
        else if (k == "--max-cpu-seconds")
            cpu_seconds = std::stoi(argv[i + 1]);
        else {
            std::cerr << "umbra-validate: unknown option " << k << "\n";
            return 2;
        }
    }
    // Limits first, before any byte of the request is parsed.
    ::close_range(3, ~0u, 0);
    const rlimit as{rlim_t(memory_mb) << 20, rlim_t(memory_mb) << 20};
    const rlimit cpu{rlim_t(cpu_seconds), rlim_t(cpu_seconds) + 2};
    const rlimit core{0, 0};
    if (::setrlimit(RLIMIT_AS, &as) != 0 || ::setrlimit(RLIMIT_CPU, &cpu) != 0 ||
        ::setrlimit(RLIMIT_CORE, &core) != 0) {
        std::cerr << "umbra-validate: cannot set limits: " << std::strerror(errno) << "\n";
        return 2;
    }
    SubmissionVerdict v;
    try {
        const std::string request((std::istreambuf_iterator<char>(std::cin)),
                                  std::istreambuf_iterator<char>());
        const SubmissionCheck c = submission_check_from_bytes(request);
        v = check_submission(
            c, [](const std::string& name) { std::cerr << "asset " << name << std::endl; });
    } catch (const std::bad_alloc&) {
        v.error = "out of memory";
    } catch (const std::exception& e) {
        v.error = std::string("bad request: ") + e.what();
    }
    std::cout << verdict_to_bytes(v) << std::flush;
    return 0;
}

} // namespace umbra::coord
