#include "coordinator/coordinator.h"
#include "core/util/log.h"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fcntl.h>
#include <filesystem>
#include <fstream>
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <grpcpp/impl/service_type.h>
#include <httplib.h>
#include <sys/file.h>
#include <sys/socket.h>
#include <unistd.h>

#include "coordinator/http_access.h"
#include "coordinator/http_routes.h"
#include "proto/wire/channel.h"

namespace umbra::coord {

namespace fs = std::filesystem;

struct Coordinator::Http {
    std::unique_ptr<httplib::Server> server; // an SSLServer with --tls-cert
    std::thread thread;
    std::unique_ptr<HttpContext> context; // what the routes read
};

Coordinator::Coordinator(CoordinatorOptions options) : opts_(std::move(options)) {
    const std::string shared_token =
        opts_.token_file.empty() ? "" : wire::read_token_file(opts_.token_file);
    security_.client_token = opts_.client_token_file.empty()
                                 ? shared_token
                                 : wire::read_token_file(opts_.client_token_file);
    security_.worker_token = opts_.worker_token_file.empty()
                                 ? shared_token
                                 : wire::read_token_file(opts_.worker_token_file);
    security_.tls_cert = opts_.tls_cert;
    security_.tls_key = opts_.tls_key;
    security_.tls_client_ca = opts_.tls_client_ca;
    const bool anyone_can_write =
        security_.client_token.empty() ||
        (security_.worker_token.empty() && !security_.workers_need_certificate());
    if (anyone_can_write && !wire::is_loopback_address(opts_.listen) && !opts_.insecure)
        throw std::runtime_error(
            "--listen " + opts_.listen +
            " is reachable from other machines but no token protects it: give --token-file "
            "(or --client-token-file and --worker-token-file), or --insecure to accept that "
            "anyone who can reach the port can submit jobs and results");
    const bool http_needs_token =
        !opts_.http.empty() && (opts_.http_auth || !wire::is_loopback_address(opts_.http));
    if (http_needs_token && security_.client_token.empty() && !opts_.insecure)
        throw std::runtime_error(
            "--http " + opts_.http +
            " would serve the dashboard and every frame's preview to anyone who can reach it, "
            "but no client token protects it: give --token-file (or --client-token-file), or "
            "--insecure to accept that");
    fs::create_directories(opts_.data_dir);
    lock_store();
    validator_ = opts_.validator;
    if (validator_.empty()) {
        std::error_code vec;
        const fs::path self = fs::read_symlink("/proc/self/exe", vec);
        validator_ = (self.parent_path() / "umbra-validate").string();
    }
    if (::access(validator_.c_str(), X_OK) != 0)
        throw std::runtime_error("cannot run the submission validator " + validator_ +
                                 " (umbra-validate, installed beside umbra-coordinator); give "
                                 "--validator PATH");
    fs::create_directories(opts_.data_dir + "/blobs");
    fs::create_directories(spool_dir());
    // An output root that cannot be made is reported per job (submission or merge), with the
    // path, rather than keeping the coordinator from serving what it can.
    std::error_code ec;
    fs::create_directories(opts_.output_root, ec);
    if (ec)
        log_warning(
            strprintf("output root %s: %s", opts_.output_root.c_str(), ec.message().c_str()));
    store_ = std::make_unique<JobStore>(opts_.data_dir + "/store.db",
                                        StorePolicy{opts_.max_attempts, opts_.max_worker_failures});
    merger_ = std::make_unique<FrameMerger>(*store_, blobs(), opts_.output_root);
    // After a restart: frames whose tiles all landed but whose EXR was not written yet.
    merge_ready_frames();
}

void Coordinator::merge_ready_frames() {
    for (const FrameRef& f : store_->views.frames_to_merge()) merger_->enqueue(f.job_id, f.frame);
}

void Coordinator::remove_cancelled_spool() {
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(spool_dir(), ec)) {
        if (!e.is_directory()) continue;
        const auto state = store_->views.job_state(e.path().filename().string());
        if (!state || *state == v1::JOB_CANCELLED) fs::remove_all(e.path(), ec);
    }
}

Coordinator::~Coordinator() {
    shutdown();
    if (store_lock_fd_ >= 0) ::close(store_lock_fd_); // releases the lock
}

void Coordinator::lock_store() {
    // Two coordinators on one store would each hand out the same tasks. The lock is the
    // kernel's (flock): a coordinator that died released it with its descriptors, so a stale
    // lock file never blocks a restart.
    const std::string path = opts_.data_dir + "/lock";
    store_lock_fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (store_lock_fd_ < 0) throw std::runtime_error(path + ": " + std::strerror(errno));
    if (::flock(store_lock_fd_, LOCK_EX | LOCK_NB) != 0) {
        char holder[32] = {};
        const ssize_t n = ::pread(store_lock_fd_, holder, sizeof holder - 1, 0);
        ::close(store_lock_fd_);
        store_lock_fd_ = -1;
        std::string pid = n > 0 ? std::string(holder, size_t(n)) : "";
        while (!pid.empty() && (pid.back() == '\n' || pid.back() == ' ')) pid.pop_back();
        throw std::runtime_error("another coordinator" + (pid.empty() ? "" : " (pid " + pid + ")") +
                                 " is using the store in " + opts_.data_dir +
                                 " (--data); stop it, or give this one its own --data folder");
    }
    const std::string me = std::to_string(::getpid()) + "\n";
    if (::ftruncate(store_lock_fd_, 0) == 0) {
        const ssize_t w = ::pwrite(store_lock_fd_, me.data(), me.size(), 0);
        (void)w;
    }
}

std::string Coordinator::blob_path(const std::string& sha256) const {
    return blobs().path(sha256);
}

int Coordinator::start() {
    services_.push_back(make_job_service(*this));
    services_.push_back(make_worker_service(*this));
    services_.push_back(make_asset_service(*this));
    // grpc.health.v1 (probes: Kubernetes, load balancers) and server reflection (grpcurl).
    // Neither carries job data, so neither asks for a token.
    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    wire::configure_server(builder);
    // gRPC sets SO_REUSEPORT by default: a second coordinator could then bind the same port
    // and the kernel would spread clients and workers between the two.
    builder.AddChannelArgument(GRPC_ARG_ALLOW_REUSEPORT, 0);
    int port = 0;
    builder.AddListeningPort(opts_.listen, wire::server_credentials(security_), &port);
    for (auto& s : services_) builder.RegisterService(s.get());
    server_ = builder.BuildAndStart();
    if (!server_ || port == 0)
        throw std::runtime_error("cannot listen on " + opts_.listen +
                                 " (--listen): the port is taken (another coordinator?) or the "
                                 "address is not this machine's");
    sweeper_ = std::thread([this] {
        uint64_t sweeps = 0;
        while (!stopping_) {
            const int n = store_->transitions.expire();
            if (n) log_info(strprintf("%d expired lease%s re-queued", n, n == 1 ? "" : "s"));
            if (++sweeps % 10 == 0) remove_cancelled_spool();
            for (int i = 0; i < 10 && !stopping_; ++i)
                std::this_thread::sleep_for(std::chrono::milliseconds(100));
        }
    });
    if (!opts_.http.empty()) {
        http_ = std::make_unique<Http>();
        // The coordinator's certificate serves HTTPS too.
        const bool tls = !opts_.tls_cert.empty();
        if (tls)
            http_->server =
                std::make_unique<httplib::SSLServer>(opts_.tls_cert.c_str(), opts_.tls_key.c_str());
        else
            http_->server = std::make_unique<httplib::Server>();
        if (!http_->server->is_valid())
            throw std::runtime_error("--http " + opts_.http + ": cannot use the TLS certificate " +
                                     opts_.tls_cert);
        // Without httplib's SO_REUSEPORT, for the same reason as the gRPC port.
        http_->server->set_socket_options([](int sock) {
            const int yes = 1;
            ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
        });
        http_->context.reset(new HttpContext{
            *store_, *merger_, rpc_counters_, counters, opts_.output_root, opts_.data_dir,
            opts_.http_auth || !wire::is_loopback_address(opts_.http), security_.client_token,
            opts_.metrics_open, [this] { return stopping(); },
            [this](const StoreViews::WorkerInfo& w, double now) { return worker_state(w, now); }});
        add_http_access(*http_->server, *http_->context, tls);
        add_http_routes(*http_->server, *http_->context);
        const auto colon = opts_.http.rfind(':');
        if (colon == std::string::npos) throw std::runtime_error("--http: expected HOST:PORT");
        const std::string host = opts_.http.substr(0, colon);
        const int hport = std::stoi(opts_.http.substr(colon + 1));
        if (!http_->server->bind_to_port(host.c_str(), hport))
            throw std::runtime_error("cannot listen on " + opts_.http +
                                     " (--http): the port is taken (another coordinator?)");
        http_->thread = std::thread([this] { http_->server->listen_after_bind(); });
    }
    if (!opts_.port_file.empty()) {
        const std::string tmp = opts_.port_file + ".tmp";
        std::ofstream(tmp) << port << "\n";
        fs::rename(tmp, opts_.port_file);
    }
    return port;
}

void Coordinator::wait() {
    if (server_) server_->Wait();
}

void Coordinator::shutdown() {
    if (stopping_.exchange(true)) return;
    // Probes see NOT_SERVING while the calls in flight finish.
    if (server_ && server_->GetHealthCheckService())
        server_->GetHealthCheckService()->SetServingStatus(false);
    if (server_) server_->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    if (sweeper_.joinable()) sweeper_.join();
    if (http_) {
        http_->server->stop();
        if (http_->thread.joinable()) http_->thread.join();
    }
    merger_.reset(); // finishes the frame in hand
}

} // namespace umbra::coord
