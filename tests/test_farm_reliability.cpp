// The farm's faults with real processes on loopback (docs/reliability.md): a worker SIGKILLed
// mid-tile, the coordinator SIGKILLed mid-job and restarted, a cancel reaching a running worker,
// failing and crash-looping workers, tokens, TLS and mutual TLS. Every finished frame is
// compared bit for bit with `umbra render` of the same frames.
#include <arpa/inet.h>
#include <filesystem>
#include <future>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <map>
#include <netinet/in.h>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sys/socket.h>

#include "proto/wire/channel.h"
#include "tests/farm_processes.h"
#include "tests/test_support.h"
#include "umbra/v1/jobs.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace umbra::test {
namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(UMBRA_SOURCE_DIR) + "/scenes/manhole/scene.json";

// A port nothing listens on right now, for a coordinator that must come back on the same one.
int free_port() {
    const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t n = sizeof a;
    ::getsockname(fd, reinterpret_cast<sockaddr*>(&a), &n);
    ::close(fd);
    return ntohs(a.sin_port);
}

std::string cli(const std::string& args) {
    return std::string(UMBRA_CLI) + " " + args;
}

// Submits without waiting; returns the job id (first line of stdout).
std::string submit(const std::string& target, const std::string& args,
                   const std::string& extra = "") {
    std::string out;
    const int rc = run_command("(" +
                                   cli("submit " + kScene + " --coordinator " + target + " " +
                                       args + " " + extra + " -q") +
                                   " 2>/dev/null)",
                               &out);
    EXPECT_EQ(rc, 0) << out;
    return out.substr(0, out.find('\n'));
}

struct Farm {
    std::string dir, target;
    wire::ClientSecurity security;
    v1::JobStatus status(const std::string& job) {
        auto stub = v1::JobService::NewStub(wire::make_channel(target, security));
        grpc::ClientContext ctx;
        wire::set_deadline(ctx, 5);
        v1::GetJobRequest r;
        r.set_job_id(job);
        v1::JobStatus st;
        stub->GetJob(&ctx, r, &st);
        return st;
    }
    bool ended(const std::string& job) {
        const auto s = status(job).state();
        return s == v1::JOB_DONE || s == v1::JOB_FAILED || s == v1::JOB_CANCELLED;
    }
    std::vector<std::string> coordinator_args(const std::string& listen) const {
        return {UMBRA_COORDINATOR, "--listen",    listen,          "--port-file", dir + "/port",
                "--data",          dir + "/data", "--output-root", dir + "/out"};
    }
    std::vector<std::string> worker_args(const std::string& name, int threads = 1) const {
        return {
            UMBRA_WORKER, "--coordinator",        target,   "--threads", std::to_string(threads),
            "--cache",    dir + "/cache-" + name, "--name", name};
    }
};

std::vector<std::string> operator+(std::vector<std::string> a, const std::vector<std::string>& b) {
    a.insert(a.end(), b.begin(), b.end());
    return a;
}

bool has_note(const v1::JobStatus& st, const std::string& part) {
    for (const std::string& n : st.notes())
        if (n.find(part) != std::string::npos) return true;
    return false;
}

// The local render of the same frames, for bit-for-bit comparison.
void expect_matches_local(const Farm& f, const std::string& args, const std::string& pattern,
                          const std::vector<std::string>& frames) {
    std::string out;
    ASSERT_EQ(run_command(cli("render " + kScene + " " + args + " -o " + f.dir +
                              "/local.####.exr --threads 2 -q --no-preview 2>&1"),
                          &out),
              0)
        << out;
    for (const std::string& fr : frames) {
        std::string name = pattern;
        name.replace(name.find("####"), 4, fr);
        expect_identical_exr(f.dir + "/out/" + name, f.dir + "/local." + fr + ".exr");
    }
}

TEST(FarmReliability, AWorkerKilledMidTileLosesItsLeaseAndTheFrameIsStillBitIdentical) {
    Farm f;
    f.dir = make_temp_dir("farm_kill_worker");
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--lease-seconds", "2"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    const std::string args = "--frames 1 --resolution 96x54 --spp 512 --tile 32";
    Process doomed(f.worker_args("doomed"), f.dir + "/doomed.log");
    const std::string job = submit(f.target, args, "-o kill.####.exr");
    ASSERT_TRUE(eventually(20, [&] { return f.status(job).tasks_running() > 0; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(150)); // in the middle of its tile
    doomed.kill_hard();
    Process rescuer(f.worker_args("rescuer", 2), f.dir + "/rescuer.log");
    ASSERT_TRUE(eventually(90, [&] { return f.ended(job); })) << f.dir;
    const v1::JobStatus st = f.status(job);
    ASSERT_EQ(st.state(), v1::JOB_DONE) << st.error();
    EXPECT_TRUE(has_note(st, "lease expired on worker doomed")) << f.dir;
    expect_matches_local(f, args, "kill.####.exr", {"0001"});
}

TEST(FarmReliability, ACoordinatorKilledMidJobContinuesAndRendersNoFinishedTileAgain) {
    Farm f;
    f.dir = make_temp_dir("farm_kill_coordinator");
    const std::string listen = "127.0.0.1:" + std::to_string(free_port());
    f.target = listen;
    auto coordinator =
        std::make_unique<Process>(f.coordinator_args(listen), f.dir + "/coordinator-1.log");
    ASSERT_FALSE(wait_for_file(f.dir + "/port", 20).empty());
    const std::string args = "--frames 1-3 --resolution 96x54 --spp 192 --tile 32";
    Process w1(f.worker_args("w1"), f.dir + "/w1.log");
    Process w2(f.worker_args("w2"), f.dir + "/w2.log");
    const std::string job = submit(f.target, args, "-o restart.####.exr");
    ASSERT_TRUE(eventually(60, [&] { return f.status(job).tasks_done() >= 5; }));
    coordinator->kill_hard();
    fs::remove(f.dir + "/port");
    coordinator =
        std::make_unique<Process>(f.coordinator_args(listen), f.dir + "/coordinator-2.log");
    ASSERT_FALSE(wait_for_file(f.dir + "/port", 20).empty());
    ASSERT_TRUE(eventually(120, [&] { return f.ended(job); })) << f.dir;
    ASSERT_EQ(f.status(job).state(), v1::JOB_DONE) << f.status(job).error();
    // Every task was rendered to completion exactly once across both workers' lives.
    std::map<std::string, int> done;
    const std::regex line("task ([0-9]+) done");
    for (const char* log : {"/w1.log", "/w2.log"}) {
        const std::string text = read_text(f.dir + log);
        for (std::sregex_iterator it(text.begin(), text.end(), line), end; it != end; ++it)
            done[(*it)[1]]++;
    }
    EXPECT_EQ(done.size(), 18u) << f.dir;
    for (const auto& [task, n] : done) EXPECT_EQ(n, 1) << "task " << task << " rendered " << n;
    expect_matches_local(f, args, "restart.####.exr", {"0001", "0002", "0003"});
}

TEST(FarmReliability, ACancelReachesTheRunningWorkerWithinAHeartbeat) {
    Farm f;
    f.dir = make_temp_dir("farm_cancel");
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--lease-seconds", "4"},
                        f.dir + "/coordinator.log"); // heartbeats every second
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    Process worker(f.worker_args("w"), f.dir + "/w.log");
    const std::string job =
        submit(f.target, "--frames 1 --resolution 128x64 --spp 8192 --tile 64", "-o c.exr");
    ASSERT_TRUE(eventually(20, [&] { return f.status(job).tasks_running() > 0; }));
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    std::string out;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(run_command(cli("cancel " + job + " --coordinator " + f.target + " 2>&1"), &out), 0)
        << out;
    ASSERT_TRUE(eventually(10, [&] {
        return read_text(f.dir + "/w.log").find("stopped: lease revoked") != std::string::npos;
    })) << read_text(f.dir + "/w.log");
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_LT(seconds, 2.5) << "one heartbeat is 1 s; the worker stops between rows";
    EXPECT_EQ(f.status(job).state(), v1::JOB_CANCELLED);
    EXPECT_FALSE(fs::exists(f.dir + "/data/spool/" + job));
    // The worker is free again, not stuck on the cancelled tile.
    const std::string next = submit(f.target, "--frames 1 --resolution 32x18 --spp 2", "-o n.exr");
    EXPECT_TRUE(eventually(30, [&] { return f.status(next).state() == v1::JOB_DONE; }));
}

int count_notes(const v1::JobStatus& st, const std::string& part) {
    int n = 0;
    for (const std::string& note : st.notes()) n += note.find(part) != std::string::npos;
    return n;
}

TEST(FarmReliability, FailingAndCrashLoopingWorkersAreKeptOffAndCannotFailAJobAlone) {
    Farm f;
    f.dir = make_temp_dir("farm_bad_workers");
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--lease-seconds", "2", "--max-attempts", "3",
                                                     "--max-worker-failures", "2"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    const std::string args = "--frames 1 --resolution 96x54 --spp 4 --tile 32";

    // A worker whose every task fails (a broken disk or driver): kept off after two.
    const std::string failed_on = submit(f.target, args, "-o failing.####.exr");
    ::setenv("UMBRA_WORKER_FAULT", "fail", 1);
    {
        Process failing(f.worker_args("failing"), f.dir + "/failing.log");
        ::unsetenv("UMBRA_WORKER_FAULT");
        ASSERT_TRUE(eventually(30, [&] {
            return has_note(f.status(failed_on), "worker failing is kept off this job");
        })) << f.dir;
    }
    EXPECT_NE(f.status(failed_on).state(), v1::JOB_FAILED) << f.status(failed_on).error();
    // A healthy worker finishes it, bit-identical to a local render.
    const auto run_good_worker = [&](const std::string& job) {
        Process good(f.worker_args("good", 2), f.dir + "/good.log");
        EXPECT_TRUE(eventually(60, [&] { return f.ended(job); }));
        EXPECT_EQ(good.stop(), 0);
        ASSERT_EQ(f.status(job).state(), v1::JOB_DONE) << f.status(job).error();
    };
    run_good_worker(failed_on);
    expect_matches_local(f, args, "failing.####.exr", {"0001"});

    // A worker that dies holding its lease, restarted by its supervisor under the same name.
    // Each death costs one lease expiry; after two it gets no more of the job.
    const std::string crashed_on = submit(f.target, args, "-o crashing.####.exr");
    ::setenv("UMBRA_WORKER_FAULT", "crash", 1);
    for (int life = 1; life <= 2; ++life) {
        Process crashing(f.worker_args("crashing"),
                         f.dir + "/crashing-" + std::to_string(life) + ".log");
        EXPECT_EQ(crashing.wait_exit(20).value_or(-2), -1) << "it kills itself";
        ASSERT_TRUE(eventually(20, [&] {
            return count_notes(f.status(crashed_on), "lease expired on worker crashing") >= life;
        })) << f.dir;
    }
    {
        // Its third life is given nothing of that job, so it cannot crash on it.
        Process crashing(f.worker_args("crashing"), f.dir + "/crashing-3.log");
        EXPECT_FALSE(crashing.wait_exit(3).has_value()) << read_text(f.dir + "/crashing-3.log");
    }
    ::unsetenv("UMBRA_WORKER_FAULT");
    const v1::JobStatus crash_status = f.status(crashed_on);
    EXPECT_TRUE(has_note(crash_status, "worker crashing is kept off this job")) << f.dir;
    EXPECT_NE(crash_status.state(), v1::JOB_FAILED) << crash_status.error();
    run_good_worker(crashed_on);
    expect_matches_local(f, args, "crashing.####.exr", {"0001"});

    // With only failing machines, a task fails K = 3 times and its job fails with their error,
    // which `umbra status` shows.
    const std::string doomed =
        submit(f.target, "--frames 1 --resolution 32x18 --spp 1 --tile 32", "-o doomed.exr");
    ::setenv("UMBRA_WORKER_FAULT", "fail", 1);
    Process failing1(f.worker_args("failing"), f.dir + "/failing-again.log");
    Process failing2(f.worker_args("failing-too"), f.dir + "/failing-too.log");
    ::unsetenv("UMBRA_WORKER_FAULT");
    ASSERT_TRUE(eventually(30, [&] { return f.ended(doomed); })) << f.dir;
    std::string out;
    run_command(cli("status " + doomed + " --coordinator " + f.target + " 2>&1"), &out);
    EXPECT_NE(out.find("failed 3 times"), std::string::npos) << out;
    EXPECT_NE(out.find("injected fault (UMBRA_WORKER_FAULT=fail)"), std::string::npos) << out;
}

TEST(FarmReliability, TokensAreRequiredOfClientsAndWorkers) {
    Farm f;
    f.dir = make_temp_dir("farm_token");
    write_file(f.dir, "client.token", "c-1234567890\n");
    write_file(f.dir, "worker.token", "w-0987654321\n");
    write_file(f.dir, "wrong.token", "nope\n");
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--client-token-file", f.dir + "/client.token",
                                                     "--worker-token-file",
                                                     f.dir + "/worker.token"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    f.security.token = "c-1234567890";
    std::string out;
    // No token, or the wrong one: refused with a message that says so, nothing queued.
    EXPECT_NE(run_command(cli("submit " + kScene + " --coordinator " + f.target +
                              " --frames 1 --resolution 32x18 --spp 1 -o t.exr 2>&1"),
                          &out),
              0);
    EXPECT_NE(out.find("requires a client token"), std::string::npos) << out;
    EXPECT_NE(run_command(cli("status --coordinator " + f.target + " --token-file " + f.dir +
                              "/wrong.token 2>&1"),
                          &out),
              0);
    EXPECT_NE(out.find("wrong client token"), std::string::npos) << out;
    // A worker with the client's token is refused and says why.
    Process impostor(f.worker_args("impostor") +
                         std::vector<std::string>{"--token-file", f.dir + "/client.token"},
                     f.dir + "/impostor.log");
    EXPECT_EQ(impostor.wait_exit(20).value_or(-2), 1);
    EXPECT_NE(read_text(f.dir + "/impostor.log").find("wrong worker token"), std::string::npos)
        << read_text(f.dir + "/impostor.log");
    // The right tokens render.
    Process worker(f.worker_args("w") +
                       std::vector<std::string>{"--token-file", f.dir + "/worker.token"},
                   f.dir + "/w.log");
    ASSERT_EQ(run_command("(" +
                              cli("submit " + kScene + " --coordinator " + f.target +
                                  " --token-file " + f.dir + "/client.token" +
                                  " --frames 1 --resolution 32x18 --spp 1 -o t.exr --wait -q") +
                              " 2>&1)",
                          &out),
              0)
        << out;
    EXPECT_TRUE(fs::exists(f.dir + "/out/t.exr"));
}

// Certificates made with the openssl command: a CA, the coordinator's (for 127.0.0.1) and a
// worker's client certificate.
bool make_certificates(const std::string& d, std::string* log) {
    const std::string cmd =
        "cd " + d +
        " && openssl req -x509 -newkey rsa:2048 -nodes -days 2 -subj /CN=umbra-test-ca "
        "-keyout ca.key -out ca.pem"
        " && openssl req -newkey rsa:2048 -nodes -subj /CN=coordinator -keyout server.key "
        "-out server.csr"
        " && printf 'subjectAltName=IP:127.0.0.1,DNS:localhost\\n' > server.ext"
        " && openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 "
        "-extfile server.ext -out server.pem"
        " && openssl req -newkey rsa:2048 -nodes -subj /CN=worker -keyout worker.key "
        "-out worker.csr"
        " && openssl x509 -req -in worker.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 "
        "-out worker.pem 2>&1";
    return run_command("(" + cmd + ") 2>&1", log) == 0;
}

TEST(FarmReliability, TlsForEveryoneAndClientCertificatesForWorkers) {
    Farm f;
    f.dir = make_temp_dir("farm_tls");
    std::string out;
    ASSERT_TRUE(make_certificates(f.dir, &out)) << out;
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--tls-cert", f.dir + "/server.pem",
                                                     "--tls-key", f.dir + "/server.key",
                                                     "--tls-client-ca", f.dir + "/ca.pem"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    const std::string tls = " --tls-ca " + f.dir + "/ca.pem";
    // A worker without a certificate is refused.
    Process anonymous(f.worker_args("anonymous") +
                          std::vector<std::string>{"--tls-ca", f.dir + "/ca.pem"},
                      f.dir + "/anonymous.log");
    EXPECT_EQ(anonymous.wait_exit(20).value_or(-2), 1);
    EXPECT_NE(read_text(f.dir + "/anonymous.log").find("client certificate"), std::string::npos)
        << read_text(f.dir + "/anonymous.log");
    // A plaintext client cannot talk to it at all.
    EXPECT_NE(run_command(cli("status --coordinator " + f.target + " 2>&1"), &out), 0);
    // A worker with its certificate renders what a TLS client submits.
    Process worker(f.worker_args("w") + std::vector<std::string>{"--tls-ca", f.dir + "/ca.pem",
                                                                 "--tls-cert",
                                                                 f.dir + "/worker.pem", "--tls-key",
                                                                 f.dir + "/worker.key"},
                   f.dir + "/w.log");
    const std::string args = "--frames 2 --resolution 48x27 --spp 2 --tile 32";
    ASSERT_EQ(run_command("(" +
                              cli("submit " + kScene + " --coordinator " + f.target + tls + " " +
                                  args + " -o tls.####.exr --wait -q") +
                              " 2>&1)",
                          &out),
              0)
        << out << read_text(f.dir + "/w.log");
    expect_matches_local(f, args, "tls.####.exr", {"0002"});
}

} // namespace
} // namespace umbra::test

namespace umbra::test {
namespace {

// grpc.health.v1.Health/Check with an empty request, through the generic stub (the health
// proto's C++ stubs are not shipped); SERVING is status 1.
int health_status(const std::string& target) {
    auto ch = wire::make_channel(target);
    grpc::GenericStub stub(ch);
    grpc::ClientContext ctx;
    wire::set_deadline(ctx, 5);
    grpc::ByteBuffer request, response;
    grpc::Slice empty("", 0);
    request = grpc::ByteBuffer(&empty, 1);
    std::promise<grpc::Status> done;
    stub.UnaryCall(&ctx, "/grpc.health.v1.Health/Check", grpc::StubOptions(), &request, &response,
                   [&](grpc::Status s) { done.set_value(s); });
    const grpc::Status s = done.get_future().get();
    if (!s.ok()) return -1;
    std::vector<grpc::Slice> slices;
    response.Dump(&slices);
    std::string bytes;
    for (const auto& sl : slices)
        bytes.append(reinterpret_cast<const char*>(sl.begin()), sl.size());
    // HealthCheckResponse { status = 1 } is 0x08 0x01.
    return bytes.size() == 2 && bytes[0] == 0x08 ? bytes[1] : 0;
}

TEST(FarmOperations, CoordinatorAndWorkerAnswerTheGrpcHealthService) {
    Farm f;
    f.dir = make_temp_dir("farm_health");
    Process coordinator(f.coordinator_args("127.0.0.1:0") + std::vector<std::string>{"--log-json"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    EXPECT_EQ(health_status(f.target), 1) << "coordinator SERVING";
    // --log-json: one JSON object per line (the first is written just after the port file).
    ASSERT_TRUE(eventually(10, [&] {
        return read_text(f.dir + "/coordinator.log").find("listening") != std::string::npos;
    }));
    const std::string first = read_text(f.dir + "/coordinator.log").substr(0, 400);
    const auto line = nlohmann::json::parse(first.substr(0, first.find('\n')), nullptr, false);
    ASSERT_FALSE(line.is_discarded()) << first;
    EXPECT_EQ(line.value("program", ""), "umbra-coordinator");
    EXPECT_EQ(line.value("level", ""), "info");
    EXPECT_NE(line.value("msg", "").find("listening on"), std::string::npos) << first;
    EXPECT_FALSE(line.value("time", "").empty());
    const std::string health = "127.0.0.1:" + std::to_string(free_port());
    Process worker(f.worker_args("probed") + std::vector<std::string>{"--health", health},
                   f.dir + "/w.log");
    EXPECT_TRUE(eventually(20, [&] { return health_status(health) == 1; }))
        << read_text(f.dir + "/w.log");
    auto status = v1::WorkerStatus::NewStub(wire::make_channel(health));
    grpc::ClientContext ctx;
    v1::WorkerStatusResponse st;
    ASSERT_TRUE(status->GetStatus(&ctx, {}, &st).ok());
    EXPECT_EQ(st.name(), "probed");
    EXPECT_EQ(st.worker_id().rfind("w-", 0), 0u) << st.worker_id();
    EXPECT_EQ(worker.stop(), 0);
}

} // namespace
} // namespace umbra::test
