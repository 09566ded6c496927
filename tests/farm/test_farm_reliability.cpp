// The farm's faults with real processes on loopback (docs/reliability.md): a worker SIGKILLed
// mid-tile, the coordinator SIGKILLed mid-job and restarted, a cancel reaching a running worker,
// failing and crash-looping workers, tokens, TLS and mutual TLS. Every finished frame is
// compared bit for bit with `umbra render` of the same frames.
#include <filesystem>
#include <future>
#include <grpcpp/generic/generic_stub.h>
#include <grpcpp/grpcpp.h>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <sstream>
#include <thread>

#include "proto/wire/channel.h"
#include "tests/farm_processes.h"
#include "tests/test_support.h"
#include "umbra/v1/jobs.grpc.pb.h"
#include "umbra/v1/workers.grpc.pb.h"

namespace umbra::test {
namespace {

namespace fs = std::filesystem;

const std::string kScene = std::string(UMBRA_SOURCE_DIR) + "/scenes/manhole/scene.json";

// An `umbra` command line, bounded: a farm that never finishes fails the test instead of
// holding `submit --wait` forever.
std::string cli(const std::string& args) {
    return "timeout 120 " + std::string(UMBRA_CLI) + " " + args;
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

// A worker's log lines that name a task: one "task N started" per lease it was granted, and
// "task N done" once the coordinator accepted the result.
const std::regex kStarted("task ([0-9]+) started");
const std::regex kDone("task ([0-9]+) done");

// The tasks whose lease expired, from the job's notes ("task N (frame F, tile at X,Y) attempt A
// failed on worker W: its lease expired ...").
std::map<long long, int> expired_leases(const v1::JobStatus& st) {
    std::string notes;
    for (const std::string& n : st.notes())
        if (n.find("lease expired") != std::string::npos) notes += n + "\n";
    return count_task_lines(notes, std::regex("task ([0-9]+) \\(frame"));
}

TEST(FarmReliability, AWorkerKilledMidTileLosesItsLeaseAndTheFrameIsStillBitIdentical) {
    Farm f;
    f.dir = make_temp_dir("farm_kill_worker");
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--lease-seconds", "2"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    const std::string args = "--frames 1 --resolution 96x54 --spp 512 --tile 32";
    const std::string doomed_log = f.dir + "/doomed.log";
    Process doomed(f.worker_args("doomed"), doomed_log);
    const std::string job = submit(f.target, args, "-o kill.####.exr");
    // The kill must land while it holds a lease: its log names a task it started and has not
    // finished, and the coordinator counts a running task.
    const auto task_in_hand = [&]() -> long long {
        const std::string text = read_text(doomed_log);
        const auto started = count_task_lines(text, kStarted);
        const auto done = count_task_lines(text, kDone);
        for (auto it = started.rbegin(); it != started.rend(); ++it)
            if (!done.count(it->first)) return it->first;
        return 0;
    };
    ASSERT_TRUE(eventually(20, [&] { return task_in_hand() != 0; })) << read_text(doomed_log);
    std::this_thread::sleep_for(std::chrono::milliseconds(150)); // in the middle of its tile
    const v1::JobStatus before = f.status(job);
    doomed.kill_hard();
    EXPECT_GT(before.tasks_running(), 0) << "no lease was held just before the kill";
    EXPECT_LT(before.tasks_done(), before.tasks_total());
    // Its log is final now: the task it started last never got home.
    const long long held = task_in_hand();
    ASSERT_NE(held, 0) << "the worker had finished every task it started:\n"
                       << read_text(doomed_log);
    Process rescuer(f.worker_args("rescuer", 2), f.dir + "/rescuer.log");
    ASSERT_TRUE(eventually(40, [&] { return f.ended(job); })) << f.dir;
    const v1::JobStatus st = f.status(job);
    ASSERT_EQ(st.state(), v1::JOB_DONE) << st.error();
    EXPECT_TRUE(has_note(st, "lease expired on worker doomed")) << f.dir;
    // The lease it held when it died expired and its task was rendered again; so did any other
    // it had started and not finished (a result still uploading at the kill), and no other.
    const std::map<long long, int> expired = expired_leases(st);
    EXPECT_EQ(expired.count(held), 1u) << all_notes(st);
    const std::string final_log = read_text(doomed_log);
    const auto started = count_task_lines(final_log, kStarted);
    const auto done = count_task_lines(final_log, kDone);
    const auto rescued = count_task_lines(read_text(f.dir + "/rescuer.log"), kStarted);
    for (const auto& [task, n] : expired) {
        EXPECT_EQ(n, 1) << "task " << task << all_notes(st);
        EXPECT_TRUE(started.count(task) && !done.count(task))
            << "task " << task << "'s lease expired but doomed had not held it";
        EXPECT_EQ(rescued.count(task), 1u) << "task " << task << " was not rendered again";
    }
    expect_matches_local(f, args, "kill.####.exr", {"0001"});
}

// Kills the coordinator mid-job, keeps it down for `down_seconds`, restarts it on the same data
// and checks that the job finishes, bit-identical, with no finished tile rendered again.
void kill_coordinator_mid_job(const std::string& name, double down_seconds) {
    Farm f;
    f.dir = make_temp_dir(name);
    const std::string listen = "127.0.0.1:" + std::to_string(free_port());
    f.target = listen;
    auto coordinator =
        std::make_unique<Process>(f.coordinator_args(listen), f.dir + "/coordinator-1.log");
    ASSERT_FALSE(wait_for_file(f.dir + "/port", 20).empty());
    const std::string args = "--frames 1-2 --resolution 96x54 --spp 192 --tile 32";
    Process w1(f.worker_args("w1"), f.dir + "/w1.log");
    Process w2(f.worker_args("w2"), f.dir + "/w2.log");
    const std::string job = submit(f.target, args, "-o restart.####.exr");
    ASSERT_TRUE(eventually(60, [&] { return f.status(job).tasks_done() >= 4; }));
    // Mid-way, read just before the kill: some tiles finished, others not, leases in flight.
    const v1::JobStatus before = f.status(job);
    coordinator->kill_hard();
    EXPECT_GT(before.tasks_done(), 0);
    EXPECT_LT(before.tasks_done(), before.tasks_total()) << "the job had finished already";
    EXPECT_GT(before.tasks_running(), 0) << "no lease was in flight at the kill";
    fs::remove(f.dir + "/port");
    std::this_thread::sleep_for(std::chrono::milliseconds(int64_t(1000 * down_seconds)));
    coordinator =
        std::make_unique<Process>(f.coordinator_args(listen), f.dir + "/coordinator-2.log");
    ASSERT_FALSE(wait_for_file(f.dir + "/port", 20).empty());
    ASSERT_TRUE(eventually(60, [&] { return f.ended(job); })) << f.dir;
    const v1::JobStatus st = f.status(job);
    ASSERT_EQ(st.state(), v1::JOB_DONE) << st.error();
    // Renders started, not uploads accepted (the store drops duplicate uploads by design): each
    // task was started once across both workers' lives, except a task whose lease expired
    // (none should, with 30 s leases), which may be started once more per expiry.
    std::map<long long, int> started;
    for (const char* log : {"/w1.log", "/w2.log"})
        for (const auto& [task, n] : count_task_lines(read_text(f.dir + log), kStarted))
            started[task] += n;
    const std::map<long long, int> expired = expired_leases(st);
    EXPECT_TRUE(expired.empty()) << "a lease expired across the restart:" << all_notes(st);
    EXPECT_EQ(started.size(), size_t(st.tasks_total())) << f.dir;
    for (const auto& [task, n] : started) {
        const int allowed = 1 + (expired.count(task) ? expired.at(task) : 0);
        EXPECT_EQ(n, allowed) << "task " << task << " was started " << n << " times; see " << f.dir;
    }
    expect_matches_local(f, args, "restart.####.exr", {"0001", "0002"});
}

TEST(FarmReliability, ACoordinatorKilledMidJobContinuesAndRendersNoFinishedTileAgain) {
    kill_coordinator_mid_job("farm_kill_coordinator", 0);
}

// Down for 12 s: the workers finish the tiles they hold meanwhile and keep their uploads until
// the coordinator is back (they once gave up after 7 s; the task was then rendered again once
// its lease ran out, 30 s later).
TEST(FarmReliability, ACoordinatorDownForSecondsLosesNoTileFinishedMeanwhile) {
    kill_coordinator_mid_job("farm_coordinator_down", 12);
}

// The time of the first line of a --log-json log whose message contains `part`, as Unix seconds.
std::optional<double> log_line_time(const std::string& log, const std::string& part) {
    std::istringstream in(read_text(log));
    for (std::string line; std::getline(in, line);) {
        const auto j = nlohmann::json::parse(line, nullptr, false);
        if (j.is_discarded() || j.value("msg", "").find(part) == std::string::npos) continue;
        return log_time_unix(j.value("time", ""));
    }
    return std::nullopt;
}

TEST(FarmReliability, ACancelReachesTheRunningWorkerWithinAHeartbeat) {
    Farm f;
    f.dir = make_temp_dir("farm_cancel");
    // Leases of 4 s: the worker heartbeats every second.
    constexpr double kHeartbeat = 1.0;
    // Beyond the heartbeat: the row being rendered when the answer comes (a 64-pixel row is
    // ~1/64 of a tile of a few seconds), the heartbeat call itself and scheduling on a loaded
    // machine.
    constexpr double kSlack = 0.8;
    Process coordinator(f.coordinator_args("127.0.0.1:0") +
                            std::vector<std::string>{"--lease-seconds", "4"},
                        f.dir + "/coordinator.log");
    f.target = "127.0.0.1:" + wait_for_file(f.dir + "/port", 20);
    const std::string worker_log = f.dir + "/w.log";
    Process worker(f.worker_args("w") + std::vector<std::string>{"--log-json"}, worker_log);
    // Two tiles of a few seconds each: the first finishes and is spooled, the cancel comes
    // while the second renders.
    const std::string job =
        submit(f.target, "--frames 1 --resolution 128x64 --spp 1024 --tile 64", "-o c.exr");
    const std::string spool = f.dir + "/data/spool/" + job;
    ASSERT_TRUE(eventually(30, [&] {
        const v1::JobStatus st = f.status(job);
        return st.tasks_done() == 1 && st.tasks_running() == 1 && count_files(spool) > 0;
    })) << read_text(worker_log);
    ASSERT_GT(count_files(spool), 0) << "the finished tile is in the spool before the cancel";
    std::string out;
    ASSERT_EQ(run_command(cli("cancel " + job + " --coordinator " + f.target + " 2>&1"), &out), 0)
        << out;
    const v1::JobStatus cancelled = f.status(job);
    EXPECT_EQ(cancelled.state(), v1::JOB_CANCELLED);
    // The coordinator's cancel time: the job ends, and its leases are dropped, in one
    // transaction that records it.
    const double cancel_time = cancelled.finished_unix();
    ASSERT_TRUE(eventually(10, [&] {
        return log_line_time(worker_log, "stopped: lease revoked").has_value();
    })) << read_text(worker_log);
    const double stopped = *log_line_time(worker_log, "stopped: lease revoked");
    RecordProperty("seconds_from_cancel_to_stop", std::to_string(stopped - cancel_time));
    // The log's time has millisecond resolution.
    EXPECT_GE(stopped, cancel_time - 0.002) << "stopped before the cancel?";
    EXPECT_LE(stopped - cancel_time, kHeartbeat + kSlack)
        << "the worker stopped " << stopped - cancel_time << " s after the cancel";
    EXPECT_EQ(count_files(spool), 0);
    EXPECT_FALSE(fs::exists(spool)) << "the cancelled job's spool is removed";
    // The worker is free again, not stuck on the cancelled tile.
    const std::string next = submit(f.target, "--frames 1 --resolution 32x18 --spp 2", "-o n.exr");
    EXPECT_TRUE(eventually(30, [&] { return f.status(next).state() == v1::JOB_DONE; }));
}

int count_notes(const v1::JobStatus& st, const std::string& part) {
    int n = 0;
    for (const std::string& note : st.notes()) n += note.find(part) != std::string::npos;
    return n;
}

// Fault injection (docs/reliability.md) in the worker's environment.
const std::map<std::string, std::string> kFail = {{"UMBRA_WORKER_FAULT", "fail"}};
const std::map<std::string, std::string> kCrash = {{"UMBRA_WORKER_FAULT", "crash"}};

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
    {
        Process failing(f.worker_args("failing"), f.dir + "/failing.log", kFail);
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
    for (int life = 1; life <= 2; ++life) {
        Process crashing(f.worker_args("crashing"),
                         f.dir + "/crashing-" + std::to_string(life) + ".log", kCrash);
        EXPECT_EQ(crashing.wait_exit(20).value_or(-2), -1) << "it kills itself";
        ASSERT_TRUE(eventually(20, [&] {
            return count_notes(f.status(crashed_on), "lease expired on worker crashing") >= life;
        })) << f.dir;
    }
    {
        // Its third life is given nothing of that job, so it cannot crash on it.
        Process crashing(f.worker_args("crashing"), f.dir + "/crashing-3.log", kCrash);
        EXPECT_FALSE(crashing.wait_exit(3).has_value()) << read_text(f.dir + "/crashing-3.log");
    }
    const v1::JobStatus crash_status = f.status(crashed_on);
    EXPECT_TRUE(has_note(crash_status, "worker crashing is kept off this job")) << f.dir;
    EXPECT_NE(crash_status.state(), v1::JOB_FAILED) << crash_status.error();
    run_good_worker(crashed_on);
    expect_matches_local(f, args, "crashing.####.exr", {"0001"});

    // With only failing machines, a task fails K = 3 times and its job fails with their error,
    // which `umbra status` shows.
    const std::string doomed =
        submit(f.target, "--frames 1 --resolution 32x18 --spp 1 --tile 32", "-o doomed.exr");
    Process failing1(f.worker_args("failing"), f.dir + "/failing-again.log", kFail);
    Process failing2(f.worker_args("failing-too"), f.dir + "/failing-too.log", kFail);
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
