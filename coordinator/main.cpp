// umbra-coordinator: job store, task leases, merge of tiles into frame EXRs, gRPC API.
#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <thread>

#include "coordinator/coordinator.h"

namespace {
std::atomic<bool> g_stop{false};
void on_signal(int) {
    g_stop = true;
}
} // namespace

int main(int argc, char** argv) {
    umbra::coord::CoordinatorOptions o;
    CLI::App app{"umbra-coordinator: splits jobs into tile tasks for workers and merges frames"};
    app.add_option("--listen", o.listen, "gRPC address HOST:PORT (port 0: any free port)");
    app.add_option("--http", o.http, "HTTP address HOST:PORT for /healthz and /metrics");
    app.add_option("--data", o.data_dir, "Folder of the store (SQLite), blobs and spool");
    app.add_option("--output-root", o.output_root, "Folder the jobs' output patterns are under");
    app.add_option("--lease-seconds", o.lease_seconds, "Lease length; heartbeats extend it")
        ->check(CLI::Range(1.0, 86400.0));
    app.add_option("--max-attempts", o.max_attempts, "Failures of one task that fail its job")
        ->check(CLI::Range(1, 100));
    app.add_option("--port-file", o.port_file, "Write the bound gRPC port here once listening");
    CLI11_PARSE(app, argc, argv);
    try {
        umbra::coord::Coordinator c(o);
        const int port = c.start();
        std::fprintf(stderr, "umbra-coordinator %s: listening on %s (port %d), data in %s\n",
                     UMBRA_VERSION, o.listen.c_str(), port, o.data_dir.c_str());
        std::signal(SIGTERM, on_signal);
        std::signal(SIGINT, on_signal);
        while (!g_stop) std::this_thread::sleep_for(std::chrono::milliseconds(100));
        std::fprintf(stderr, "umbra-coordinator: shutting down\n");
        c.shutdown();
    } catch (const std::exception& e) {
        std::fprintf(stderr, "umbra-coordinator: error: %s\n", e.what());
        return 1;
    }
    return 0;
}
